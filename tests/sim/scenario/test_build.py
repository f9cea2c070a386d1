"""Building scenarios: the arrays, the law and the gains of the data files, the four
generators, the seed, and the leaders' trajectories."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from controllers.composite import SafetyGains
from controllers.formation import FormationLaw
from controllers.geometry import signed_distance
from sim.scenario import Expect, Scenario, ScenarioError, ScenarioWarning, Video, load, loads
from sim.scenario.trajectory import Linear, Waypoints


def test_hexagon_file_builds(kit):
    s = load(kit.DATA / "hexagon.yaml")
    assert isinstance(s, Scenario) and s.path == kit.DATA / "hexagon.yaml"
    setup = s.build()
    assert setup.name == "hexagon_swap" and setup.seed == 7 and setup.n == 6
    assert setup.source == kit.DATA / "hexagon.yaml" and setup.scenario is s
    # polygon beta
    k = np.arange(6)
    beta = np.exp(2j * np.pi * k / 6)
    np.testing.assert_allclose(setup.law.beta, beta, atol=1e-15)
    # circulant [1, 2]: rows (i, i+1), (i, i+2), sorted
    edges = sorted((i, (i + o) % 6) for i in range(6) for o in (1, 2))
    assert setup.law.sensing.tolist() == [list(e) for e in edges]
    assert setup.law.sensing.dtype == np.int64
    # formation generator p0 = scale exp(i rotation) beta + offset, then agents 0, 1 swapped
    p = 2.5 * np.exp(0.3j) * beta + (1 - 2j)
    p[[0, 1]] = p[[1, 0]]
    np.testing.assert_allclose(setup.p0, p, atol=1e-12)
    np.testing.assert_allclose(setup.phi0, k * np.pi / 6)
    # default communication: undirected closure, a = 1; links = undirected union
    assert np.all(setup.law.a == 1.0)
    pairs = sorted({(min(i, j), max(i, j)) for i, j in edges})
    assert setup.links.tolist() == [list(q) for q in pairs] and setup.links.dtype == np.int64
    # alpha auto = 1.5x the bound (docs/paper.md §6: 0.862973)
    assert setup.law.alpha_bound == pytest.approx(0.862973, abs=1e-6)
    assert setup.law.alpha == pytest.approx(1.5 * setup.law.alpha_bound)
    assert setup.gains == SafetyGains(r_a=0.1, R_a=0.6, mu1=4.0392, mu3=5.0, r_m=4.5, R_m=6.0,
                                      mu2=0.099633, mu4=1.0, eps=0.2)
    np.testing.assert_array_equal(setup.v_tilde0, np.full(6, 0.2 + 0.1j))
    np.testing.assert_array_equal(setup.p_tilde0, np.zeros(6))
    assert setup.obstacle_names == ("wall",) and len(setup.obstacles) == 1
    assert setup.obstacles.c[0] == 20 and setup.obstacles.l[0] == 1 and setup.obstacles.w[0] == 4
    assert setup.names == tuple(f"a{i}" for i in range(6))
    assert setup.colours.dtype == np.uint8 and setup.colours.shape == (6, 3)
    assert setup.colours[0].tolist() == [0x1F, 0x77, 0xB4]
    assert (setup.duration, setup.dt, setup.substeps, setup.sample_hz) == (60.0, 0.01, 10, 30.0)
    assert setup.clearance_radius == pytest.approx(0.6)  # default R_a
    assert isinstance(setup.expect, Expect) and setup.expect.collision_free is True
    assert setup.expect.formation_error_below == 0.05 and setup.expect.settle_tolerance == 0.05
    assert isinstance(setup.video, Video) and setup.video.size == (1280, 720)
    assert setup.leaders == () and setup.law.leaders.size == 0
    assert isinstance(setup.law, FormationLaw)
    with pytest.raises(ValueError):
        setup.p0[0] = 0  # read-only
    with pytest.raises(dataclasses.FrozenInstanceError):
        setup.dt = 1.0  # type: ignore[misc]


def test_video_benchmark_scenario_stays_valid(root):
    # benchmarks/bench_render.py times this 20 s, 10-agent run with and without video; it
    # must stay valid and overlap-free as the schema evolves.
    path = root / "benchmarks" / "formation_10.yaml"
    with warnings.catch_warnings():
        warnings.simplefilter("error", ScenarioWarning)
        setup = load(path).build()
    assert setup.n == 10 and setup.duration == 20.0


def test_leaders_file_builds(kit):
    setup = load(kit.DATA / "leaders.yaml").build()
    assert setup.name == "leaders"  # the file stem
    assert setup.names == ("lead_a", "lead_b", "a2", "a3")
    assert setup.colours[:2].tolist() == [[255, 0, 0], [0, 255, 0]]
    np.testing.assert_array_equal(setup.masses, [1, 1, 2, 1])
    np.testing.assert_array_equal(setup.v0, [0, 0, 0.1, 0])
    # explicit communication pairs, both directions, weights aligned, sorted
    rows = {tuple(r): a for r, a in zip(setup.law.comm.tolist(), setup.law.a, strict=True)}
    assert rows[(0, 2)] == rows[(2, 0)] == 2.0 and rows[(1, 3)] == rows[(3, 1)] == 0.5
    assert setup.law.comm.tolist() == sorted(setup.law.comm.tolist())
    assert setup.links.tolist() == [[0, 1], [0, 2], [1, 2], [1, 3], [2, 3]]
    # leaders: a Linear from the leader's start, Waypoints as given
    (i0, t0), (i1, t1) = setup.leaders
    assert (i0, i1) == (0, 1) and setup.law.leaders.tolist() == [0, 1]
    assert isinstance(t0, Linear) and t0.p0 == setup.p0[0] and t0.velocity == 0.5
    assert isinstance(t1, Waypoints) and t1.reference(10.0)[0] == 7
    assert setup.leader_kp == 3.0 and setup.leader_kd == 4.0
    # per-agent v~, same p~; leaders get p~ = 0 and v~ = their reference velocity
    np.testing.assert_array_equal(setup.v_tilde0, [0.5, 0, 0.1 + 0.2j, 0.3 + 0.4j])
    np.testing.assert_array_equal(setup.p_tilde0, [0, 0, 1 + 1j, 1 + 1j])
    assert setup.clearance_radius == 2.0 and setup.video.camera == "follow"


def test_generators_ring_grid_random(kit):
    ring = kit.build_quiet(kit.RAND)
    k = np.arange(8)
    nominal = (1 + 1j) + 3.0 * np.exp(2j * np.pi * k / 8)
    assert np.all(np.abs(ring.p0 - nominal) < 0.3 + 5 * 0.05 * 2)  # clip + noise
    grid = kit.mutate(kit.HEX, lambda d: d.update(agents={
        "generator": "grid", "count": 6, "cols": 3, "spacing": [1.0, 0.75], "origin": [1, 1],
        "size": [0.6, 0.3]}))
    g = kit.build_quiet(grid)
    np.testing.assert_allclose(g.p0, [1 + 1j, 2 + 1j, 3 + 1j, 1 + 1.75j, 2 + 1.75j, 3 + 1.75j])
    rnd = kit.mutate(kit.HEX, lambda d: d.update(agents={
        "generator": "random", "count": 6, "region": [0, 0, 3, 3], "min_gap": 0.3,
        "size": [0.6, 0.3], "heading": "random"}))
    r = kit.build_quiet(rnd)
    assert np.all((r.p0.real >= 0) & (r.p0.real <= 3) & (r.p0.imag >= 0) & (r.p0.imag <= 3))
    i, j = np.triu_indices(6, 1)
    sd, _ = signed_distance(r.p0[i], r.phi0[i], r.lengths[i], r.widths[i],
                            r.p0[j], r.phi0[j], r.lengths[j], r.widths[j])
    assert sd.min() >= 0.3
    assert np.all(np.abs(r.phi0) <= np.pi) and np.unique(r.phi0).size == 6
    # formation grid beta
    fg = kit.build_quiet(kit.edit(kit.HEX, "  polygon: {radius: 1.0}",
                          "  grid: {cols: 2, spacing: [0.5, 0.6]}"))
    np.testing.assert_allclose(fg.law.beta, [0, 0.5, 0.6j, 0.5 + 0.6j, 1.2j, 0.5 + 1.2j])


def test_random_generator_that_cannot_place_is_a_clear_error(kit):
    text = kit.mutate(kit.HEX, lambda d: d.update(agents={
        "generator": "random", "count": 6, "region": [0, 0, 0.1, 0.1], "size": [0.6, 0.3]}))
    msg = kit.error_of(text)
    assert "agents.region" in msg and "could not place agent 1 of 6" in msg
    assert "[0.0, 0.0, 0.1, 0.1]" in msg


def test_the_seed_governs_generators_and_complex_weights_without_randomize(kit):
    text = kit.RAND.split("randomize:")[0]
    a, b = kit.build_quiet(text, seed=1), kit.build_quiet(text, seed=2)
    assert not np.array_equal(a.phi0, b.phi0)  # heading: random
    assert not np.array_equal(a.law.s, b.law.s)  # 3 in-neighbours: seeded null-space weights
    assert kit.fingerprint(kit.build_quiet(text, seed=1)) == kit.fingerprint(a)


def test_linear_trajectory():
    tr = Linear(1 + 2j, 0.5 - 1j)
    p, v, a = tr.reference(2.0)
    assert (p, v, a) == (2 + 0j, 0.5 - 1j, 0j)
    p, v, a = tr.reference(np.array([0.0, 1.0]))
    np.testing.assert_array_equal(p, [1 + 2j, 1.5 + 1j])
    with pytest.raises(ValueError):
        Linear(complex("nan"), 0)


def test_waypoints_smoothstep_hold_and_continuity():
    tr = Waypoints([[1.0, 0.0, 0.0], [3.0, 2.0, 0.0], [4.0, 2.0, 1.0]])
    assert tr.reference(0.0) == (0j, 0j, 0j)  # hold before the first
    assert tr.reference(10.0) == (2 + 1j, 0j, 0j)  # and after the last
    p, v, _ = tr.reference(2.0)  # midpoint of the first segment
    assert p == pytest.approx(1.0) and v == pytest.approx(1.5)  # 2 * 6 u (1 - u) / 2
    t = np.linspace(0.0, 5.0, 50001)
    p, v, a = tr.reference(t)
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(p, dt), v, atol=2e-3)  # v is p'
    smooth = np.min(np.abs(t[:, None] - tr.times[None, :]), axis=1) > 2 * dt  # a jumps at t_k
    np.testing.assert_allclose(np.gradient(v, dt)[smooth], a[smooth], atol=1e-3)
    assert np.max(np.abs(np.diff(v))) < 1e-3  # continuous velocity
    with pytest.raises(ValueError, match="strictly increasing"):
        Waypoints([[0, 0, 0], [0, 1, 1]])
    single = Waypoints([[0, 3, 4]])
    assert single.reference(5.0) == (3 + 4j, 0j, 0j)


def test_leaders_and_faults_name_their_agent_by_index_or_name(data_dir):
    # door_swap_four's leaders are agents 0 and 3; by their names the build is the same
    text = (data_dir / "door_swap_four.yaml").read_text()
    named = text.replace("agent: 0", "agent: west_a").replace("agent: 3", "agent: east_b")
    assert named != text
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScenarioWarning)
        a, b = loads(text, "i.yaml").build(), loads(named, "n.yaml").build()
    assert [i for i, _ in a.leaders] == [i for i, _ in b.leaders] == [0, 3]
    # negative control: the same agent twice, once by each
    twice = text.replace("agent: 3", "agent: west_a")
    with pytest.raises(ScenarioError, match=r"leaders\[1\]\.agent: got 'west_a', the same "
                       "agent as leaders\\[0\\]"):
        loads(twice, "t.yaml").build()
