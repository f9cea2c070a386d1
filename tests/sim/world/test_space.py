"""The pymunk world: contact audit, independent clearance, zero-order-hold forces."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.composite import Rectangles
from controllers.geometry import signed_distance
from sim.world.space import AGENT_AGENT, AGENT_OBSTACLE, World


def _world(p, phi, lengths, widths, obstacles=None, v=None, radius=0.6):
    n = len(p)
    return World(np.asarray(p, complex), np.asarray(phi, float),
                 np.zeros(n, complex) if v is None else np.asarray(v, complex),
                 np.asarray(lengths, float), np.asarray(widths, float), np.ones(n),
                 obstacles if obstacles is not None else Rectangles(),
                 clearance_radius=radius)


def test_head_on_pair_registers_exactly_one_agent_contact():
    world = _world([0, 3], [0, 0], [2, 2], [1, 1], v=[1, -1])
    for _ in range(100):
        world.step(np.zeros(2, complex), 0.01, 5)
    assert len(world.contacts) == 1
    c = world.contacts[0]
    assert (c.kind, c.i, c.j) == (AGENT_AGENT, 0, 1)
    assert 0.45 < c.t < 0.55  # gap 1, closing speed 2


def test_agent_hitting_obstacle_is_an_agent_obstacle_contact():
    obs = Rectangles(np.array([5 + 0j]), np.zeros(1), np.array([1.0]), np.array([4.0]))
    world = _world([0, 0 + 10j], [0, 0], [1, 1], [1, 1], obstacles=obs, v=[2, 0])
    for _ in range(300):
        world.step(np.zeros(2, complex), 0.01, 5)
    assert [(c.kind, c.i, c.j) for c in world.contacts] == [(AGENT_OBSTACLE, 0, 0)]


def test_separated_boxes_register_no_contact():
    world = _world([0, 3], [0, 0], [2, 2], [1, 1], v=[0.2, -0.2])
    for _ in range(200):  # closes 0.8 of the unit gap
        world.step(np.zeros(2, complex), 0.01, 5)
    assert world.contacts == []


def _random_boxes(seed: int, n: int = 12):
    rng = np.random.default_rng(seed)
    p = 4 * (rng.random(n) + 1j * rng.random(n))
    phi = rng.uniform(-np.pi, np.pi, n)
    return p, phi, rng.uniform(0.3, 1.0, n), rng.uniform(0.1, 0.5, n)


OBSTACLES = Rectangles(np.array([2 + 2j, 6 + 1j]), np.array([0.3, -0.8]),
                       np.array([1.0, 0.4]), np.array([0.3, 1.5]))


def _all_pairs(p, phi, L, W, obs):
    """Every agent pair and agent-obstacle pair with the controllers' signed distance."""
    i, j = np.triu_indices(len(p), 1)
    sd, _ = signed_distance(p[i], phi[i], L[i], W[i], p[j], phi[j], L[j], W[j])
    oi, ok = (x.ravel() for x in np.meshgrid(np.arange(len(p)), np.arange(len(obs)),
                                              indexing="ij"))
    osd, _ = signed_distance(p[oi], phi[oi], L[oi], W[oi], obs.c[ok], obs.phi[ok],
                             obs.l[ok], obs.w[ok])
    return (i, j, sd), (oi, ok, osd)


@pytest.mark.parametrize("seed", range(8))
def test_pymunk_clearance_reports_exactly_the_close_pairs_and_their_distance(seed):
    # pymunk's pair set is {signed distance < radius}, overlapping pairs included, and its
    # distance is the controllers' signed distance (docs/paper.md §2:
    # minus the depth when overlapping).
    p, phi, L, W = _random_boxes(seed)
    radius = 1.0
    world = _world(p, phi, L, W, obstacles=OBSTACLES, radius=radius)
    clr = world.clearance(*world.state()[:2])
    (i, j, sd), (oi, ok, osd) = _all_pairs(p, phi, L, W, OBSTACLES)
    near, onear = sd < radius, osd < radius
    assert (near.sum(), onear.sum()) == (len(clr.d), len(clr.od))
    np.testing.assert_array_equal(np.c_[clr.i, clr.j], np.c_[i[near], j[near]])
    np.testing.assert_array_equal(np.c_[clr.oi, clr.ok], np.c_[oi[onear], ok[onear]])
    np.testing.assert_allclose(clr.d, sd[near], atol=1e-9)
    np.testing.assert_allclose(clr.od, osd[onear], atol=1e-9)


def test_pymunk_clearance_agrees_with_pymunk_point_queries():
    # A second oracle inside pymunk: the distance of two disjoint convex polygons is the
    # smallest distance from a vertex of one to the other (shape.point_query).
    p, phi, L, W = _random_boxes(3)
    world = _world(p, phi, L, W, radius=1.5)
    clr = world.clearance(*world.state()[:2])
    shapes = [next(iter(b.shapes)) for b in world.bodies]
    sep = clr.d > 0
    assert sep.sum() >= 5
    for a, b, d in zip(clr.i[sep], clr.j[sep], clr.d[sep], strict=True):
        q = min(min(shapes[y].point_query(shapes[x].body.local_to_world(v)).distance
                    for v in shapes[x].get_vertices()) for x, y in ((a, b), (b, a)))
        assert d == pytest.approx(q, abs=1e-9)


def test_clearance_follows_the_poses_and_drops_pairs_that_moved_apart():
    world = _world([0, 3], [0, 0], [2, 2], [1, 1], radius=0.6)
    assert len(world.clearance(np.array([0, 2.5 + 0j]), np.zeros(2)).d) == 1  # gap 0.5
    assert len(world.clearance(np.array([0, 3.5 + 0j]), np.zeros(2)).d) == 0  # gap 1.5
    clr = world.clearance(np.array([0, 2.2 + 0j]), np.zeros(2))
    assert clr.d == pytest.approx([0.2], abs=1e-12)
    # The probe never moves the real bodies.
    np.testing.assert_array_equal(world.state()[0], [0, 3])


def test_obstacle_corner_against_agent_side_is_measured():
    # The closest points are an obstacle vertex and the middle of the agent's long side.
    obs = Rectangles(np.array([0 + 1.5j]), np.array([np.pi / 4]), np.array([1.0]),
                     np.array([1.0]))
    world = _world([0j], [0.0], [4.0], [1.0], obstacles=obs, radius=1.0)
    clr = world.clearance(*world.state()[:2])
    assert clr.od == pytest.approx([1.5 - 0.5 - np.sqrt(0.5)], abs=1e-12)


def test_clearance_radius_must_be_positive():
    with pytest.raises(ValueError, match="clearance radius must be > 0"):
        _world([0], [0], [1], [1], radius=0.0)


def test_force_is_held_over_substeps():
    world = _world([0], [0], [1], [1])
    a = np.array([1.0 + 0.5j])
    for _ in range(100):
        world.step(a, 0.01, 10)
    p, _, v, _ = world.state()
    assert v[0] == pytest.approx(1.0 + 0.5j, abs=1e-12)
    assert p[0] == pytest.approx(0.5 * (1.0 + 0.5j), rel=2e-3)  # 0.5 a t^2, t = 1


def test_take_motion_copies_poses_and_velocities_and_the_copy_moves_alike():
    # rectform bench times a bare pymunk step of the bodies in the closed loop's motion.
    obs = Rectangles(np.array([0 - 5j]), np.zeros(1), np.array([1.0]), np.array([1.0]))
    src = _world([0, 3], [0.1, -0.2], [1, 2], [0.5, 1], obstacles=obs, v=[1 + 1j, -0.5])
    src.bodies[1].angular_velocity = 0.7
    dst = _world([10, 20], [0, 0], [1, 2], [0.5, 1], obstacles=obs)
    for _ in range(3):
        src.step(np.array([0.2j, -0.1]), 0.01, 4)
    dst.take_motion(src)
    for a, b in zip(src.state(), dst.state(), strict=True):
        np.testing.assert_array_equal(a, b)
    assert dst.bodies[1].angular_velocity == src.bodies[1].angular_velocity == 0.7
    for w in (src, dst):
        w.step(np.zeros(2, complex), 0.5, 5)
    for a, b in zip(src.state(), dst.state(), strict=True):
        np.testing.assert_array_equal(a, b)
    (static,) = [b for b in dst.space.bodies if b.body_type == b.STATIC]
    assert static.position == (0, -5)  # the obstacle's row is left as it was
