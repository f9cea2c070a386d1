"""The pymunk world: contact audit, independent clearance, zero-order-hold forces."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.composite import Rectangles
from controllers.geometry import signed_distance
from sim.world import AGENT_AGENT, AGENT_OBSTACLE, World


def _world(p, phi, lengths, widths, obstacles=None, v=None):
    n = len(p)
    return World(np.asarray(p, complex), np.asarray(phi, float),
                 np.zeros(n, complex) if v is None else np.asarray(v, complex),
                 np.asarray(lengths, float), np.asarray(widths, float), np.ones(n),
                 obstacles if obstacles is not None else Rectangles())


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


def test_pymunk_clearance_matches_signed_distance():
    rng = np.random.default_rng(4)
    n = 12
    p = 4 * (rng.random(n) + 1j * rng.random(n))
    phi = rng.uniform(-np.pi, np.pi, n)
    L, W = rng.uniform(0.3, 1.0, n), rng.uniform(0.1, 0.5, n)
    obs = Rectangles(np.array([2 + 2j, 6 + 1j]), np.array([0.3, -0.8]),
                     np.array([1.0, 0.4]), np.array([0.3, 1.5]))
    world = _world(p, phi, L, W, obstacles=obs)
    p_w, phi_w, _ = world.state()
    clr = world.clearance(p_w, phi_w, radius=1.5)
    sd, _ = signed_distance(p[clr.i], phi[clr.i], L[clr.i], W[clr.i],
                            p[clr.j], phi[clr.j], L[clr.j], W[clr.j])
    sep = sd > 0
    assert sep.sum() >= 5
    np.testing.assert_allclose(clr.d[sep], sd[sep], atol=1e-9)
    osd, _ = signed_distance(p[clr.oi], phi[clr.oi], L[clr.oi], W[clr.oi], obs.c[clr.ok],
                             obs.phi[clr.ok], obs.l[clr.ok], obs.w[clr.ok])
    assert len(osd) >= 1
    np.testing.assert_allclose(clr.od[osd > 0], osd[osd > 0], atol=1e-9)
    near = world.clearance(p_w, phi_w, radius=1.5, exhaustive=False)
    assert near.d.min() == pytest.approx(clr.d.min(), abs=1e-12)


def test_obstacle_corner_against_agent_side_is_measured():
    # The closest points are an obstacle vertex and the middle of the agent's long side:
    # no agent vertex sees it, only the obstacle-vertex queries do.
    obs = Rectangles(np.array([0 + 1.5j]), np.array([np.pi / 4]), np.array([1.0]),
                     np.array([1.0]))
    world = _world([0j], [0.0], [4.0], [1.0], obstacles=obs)
    p, phi, _ = world.state()
    clr = world.clearance(p, phi, radius=1.0)
    assert clr.od.min() == pytest.approx(1.5 - 0.5 - np.sqrt(0.5), abs=1e-12)


def test_force_is_held_over_substeps():
    world = _world([0], [0], [1], [1])
    a = np.array([1.0 + 0.5j])
    for _ in range(100):
        world.step(a, 0.01, 10)
    p, _, v = world.state()
    assert v[0] == pytest.approx(1.0 + 0.5j, abs=1e-12)
    assert p[0] == pytest.approx(0.5 * (1.0 + 0.5j), rel=2e-3)  # 0.5 a t^2, t = 1
