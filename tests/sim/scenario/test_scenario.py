"""Scenario files: loading, errors (file:line: path: value; allowed), building, randomize,
trajectories, and fuzzing of the loader."""

from __future__ import annotations

import copy
import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sim.scenario as scenario_module
from controllers.composite import SafetyGains
from controllers.formation import FormationLaw
from controllers.geometry import signed_distance
from sim.scenario import (
    Expect,
    Scenario,
    ScenarioError,
    ScenarioWarning,
    Setup,
    Video,
    json_schema,
    load,
    loads,
)
from sim.trajectory import Linear, Waypoints

DATA = Path(__file__).resolve().parents[2] / "data"
HEX = (DATA / "hexagon.yaml").read_text()
LEAD = (DATA / "leaders.yaml").read_text()
RAND = (DATA / "randomized.yaml").read_text()


def line_of(text: str, needle: str, after: str | None = None) -> int:
    """1-based line of the first line containing ``needle`` (after the line with ``after``)."""
    lines = text.splitlines()
    start = 0
    if after is not None:
        start = next(k for k, s in enumerate(lines) if after in s) + 1
    return next(k for k in range(start, len(lines)) if needle in lines[k]) + 1


def edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def mutate(text: str, f) -> str:
    doc = yaml.safe_load(text)
    f(doc)
    return yaml.safe_dump(doc, sort_keys=False)


def build_quiet(text: str, source: str = "bad.yaml", seed: int | None = None) -> Setup:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScenarioWarning)
        return loads(text, source=source).build(seed)


def error_of(text: str, seed: int | None = None) -> str:
    with pytest.raises(ScenarioError) as info:
        build_quiet(text, seed=seed)
    return str(info.value)


# --------------------------------------------------------------------------------------
# Valid files
# --------------------------------------------------------------------------------------


def test_hexagon_file_builds():
    s = load(DATA / "hexagon.yaml")
    assert isinstance(s, Scenario) and s.path == DATA / "hexagon.yaml"
    setup = s.build()
    assert setup.name == "hexagon_swap" and setup.seed == 7 and setup.n == 6
    assert setup.source == DATA / "hexagon.yaml" and setup.scenario is s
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


def test_video_benchmark_scenario_is_the_issues_run():
    # benchmarks/bench_render.py times this run with and without video (issue 4: "a 20 s,
    # 10-agent scenario"); it must stay valid and overlap-free as the schema evolves.
    path = Path(__file__).resolve().parents[3] / "benchmarks" / "formation_10.yaml"
    with warnings.catch_warnings():
        warnings.simplefilter("error", ScenarioWarning)
        setup = load(path).build()
    assert setup.n == 10 and setup.duration == 20.0


def test_with_video_replaces_fields_checked_like_the_file():
    sc = load(DATA / "hexagon.yaml")
    small = sc.with_video(size=(640, 480), fps=24)
    assert small.video.size == (640, 480) and small.video.fps == 24
    assert sc.video.size == (1280, 720)  # the loaded scenario is unchanged
    assert small.source == sc.source and small.build().video.fps == 24
    with pytest.raises(ScenarioError) as e:
        sc.with_video(size=(640, 470), fps=0)
    assert str(e.value).splitlines() == [
        "command line: video.fps: got 0; allowed: greater than or equal to 1",
        "command line: video.size[1]: got 470; allowed: a multiple of 16"]
    with pytest.raises(ScenarioError, match=r"unknown key 'colour'; allowed keys: fps, size"):
        sc.with_video(colour="red")


def test_leaders_file_builds():
    setup = load(DATA / "leaders.yaml").build()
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


def test_generators_ring_grid_random():
    ring = build_quiet(RAND)
    k = np.arange(8)
    nominal = (1 + 1j) + 3.0 * np.exp(2j * np.pi * k / 8)
    assert np.all(np.abs(ring.p0 - nominal) < 0.3 + 5 * 0.05 * 2)  # clip + noise
    grid = mutate(HEX, lambda d: d.update(agents={
        "generator": "grid", "count": 6, "cols": 3, "spacing": [1.0, 0.75], "origin": [1, 1],
        "size": [0.6, 0.3]}))
    g = build_quiet(grid)
    np.testing.assert_allclose(g.p0, [1 + 1j, 2 + 1j, 3 + 1j, 1 + 1.75j, 2 + 1.75j, 3 + 1.75j])
    rnd = mutate(HEX, lambda d: d.update(agents={
        "generator": "random", "count": 6, "region": [0, 0, 3, 3], "min_gap": 0.3,
        "size": [0.6, 0.3], "heading": "random"}))
    r = build_quiet(rnd)
    assert np.all((r.p0.real >= 0) & (r.p0.real <= 3) & (r.p0.imag >= 0) & (r.p0.imag <= 3))
    i, j = np.triu_indices(6, 1)
    sd, _ = signed_distance(r.p0[i], r.phi0[i], r.lengths[i], r.widths[i],
                            r.p0[j], r.phi0[j], r.lengths[j], r.widths[j])
    assert sd.min() >= 0.3
    assert np.all(np.abs(r.phi0) <= np.pi) and np.unique(r.phi0).size == 6
    # formation grid beta
    fg = build_quiet(edit(HEX, "  polygon: {radius: 1.0}",
                          "  grid: {cols: 2, spacing: [0.5, 0.6]}"))
    np.testing.assert_allclose(fg.law.beta, [0, 0.5, 0.6j, 0.5 + 0.6j, 1.2j, 0.5 + 1.2j])


def test_random_generator_that_cannot_place_is_a_clear_error():
    text = mutate(HEX, lambda d: d.update(agents={
        "generator": "random", "count": 6, "region": [0, 0, 0.1, 0.1], "size": [0.6, 0.3]}))
    msg = error_of(text)
    assert "agents.region" in msg and "could not place agent 1 of 6" in msg
    assert "[0.0, 0.0, 0.1, 0.1]" in msg


# --------------------------------------------------------------------------------------
# Bad input: field path, value and what is allowed (and the line where known)
# --------------------------------------------------------------------------------------

LEADER_1 = "leaders:\n  - {agent: 0, trajectory: {kind: linear, velocity: [1, 0]}}\n"
LEADERS_BAD_AGENT = LEADER_1 + "  - {agent: 9, trajectory: {kind: linear, velocity: [1, 0]}}\n"
HEADINGS = HEX.splitlines()[line_of(HEX, "heading:") - 1]

# (id, text, substrings, (needle for the expected line, or None))
BAD = [
    ("mu1 out of range", edit(HEX, "  mu1: 4.0392", "  mu1: 5.2"),
     ["gains.mu1", "got 5.2", "0 < mu1 < 4.48799", "pi / (2 (R_a^2 - r_a^2))"], "mu1:"),
    ("mu2 out of range", edit(HEX, "  mu2: 0.099633", "  mu2: 0.5"),
     ["gains.mu2", "got 0.5", "0 < mu2 < 0.0997331"], "mu2:"),
    ("unknown key in gains", edit(HEX, "  eps: 0.2", "  eps: 0.2\n  foo: 1"),
     ["gains.foo", "unknown key 'foo'", "allowed keys: alpha, mu1, mu2, mu3"], "foo:"),
    ("unknown top-level key", HEX + "agentz: 3\n",
     ["agentz", "unknown key 'agentz'", "allowed keys: name, description, seed, agents"],
     "agentz:"),
    ("unknown key in a generator", edit(HEX, "  scale: 2.5", "  scale: 2.5\n  radius: 3"),
     ["agents.radius", "unknown key 'radius'", "allowed keys: count, size", "scale, rotation"],
     "radius:"),
    ("missing duration", edit(HEX, "  duration: 60.0\n", ""),
     ["timing.duration", "missing required key 'duration'"], "timing:"),
    ("unknown generator", edit(HEX, "generator: formation", "generator: hex"),
     ["agents.generator", "got 'hex'", "'ring', 'grid', 'random', 'formation'"], "generator:"),
    ("size not a list", edit(HEX, "  size: [0.6, 0.3]", "  size: big"),
     ["agents.size", "got 'big'", "a list of 2 items"], "size:"),
    ("size of 3", edit(HEX, "  size: [0.6, 0.3]", "  size: [0.6, 0.3, 1]"),
     ["agents.size", "got [0.6, 0.3, 1]", "a list of 2 items"], "size:"),
    ("negative size", edit(HEX, "  size: [0.6, 0.3]", "  size: [-0.6, 0.3]"),
     ["agents.size[0]", "got -0.6", "greater than 0"], "size:"),
    ("nan gain", edit(HEX, "  mu3: 5.0", "  mu3: .nan"),
     ["gains.mu3", "got nan", "finite number"], "mu3:"),
    ("bool gain", edit(HEX, "  mu3: 5.0", "  mu3: true"),
     ["gains.mu3", "got true", "a valid number"], "mu3:"),
    ("alpha word", edit(HEX, "  alpha: auto", "  alpha: fast"),
     ["gains.alpha", "got 'fast'", "a number > 0 or 'auto'"], "alpha:"),
    ("alpha below the bound", edit(HEX, "  alpha: auto", "  alpha: 0.5"),
     ["gains.alpha", "got 0.5", "alpha > 0.862973", "stability bound"], "alpha:"),
    ("R_a >= r_m", edit(HEX, "  R_a: 0.6", "  R_a: 5.0"),
     ["gains.R_a", "got 5.0", "R_a < r_m (r_m = 4.5)"], "R_a:"),
    ("r_a >= R_a", edit(HEX, "  r_a: 0.1", "  r_a: 0.7"),
     ["gains.r_a", "got 0.7", "r_a < R_a (R_a = 0.6)"], "r_a:"),
    ("r_m >= R_m", edit(HEX, "  R_m: 6.0", "  R_m: 4.0"),
     ["gains.r_m", "got 4.5", "r_m < R_m (R_m = 4.0)"], "r_m:"),
    ("delta too large", edit(HEX, "  eps: 0.2", "  eps: 0.2\n  delta: 0.6"),
     ["gains.delta", "got 0.6", "0 < delta < min(R_a - r_a, R_m - r_m) = 0.5"], "delta:"),
    ("formation count mismatch",
     edit(HEX, "  polygon: {radius: 1.0}", "  points: [[0, 0], [1, 0]]"),
     ["formation.points", "got 2 points", "one point per agent (6"], "points:"),
    ("two formation forms",
     edit(HEX, "  polygon: {radius: 1.0}",
          "  polygon: {radius: 1.0}\n  grid: {cols: 2, spacing: [1, 1]}"),
     ["formation", "exactly one of points, polygon, grid"], "formation:"),
    ("in_neighbours count mismatch", edit(HEX, "  circulant: [1, 2]", "  in_neighbours: [[1, 2]]"),
     ["sensing.in_neighbours", "got 1 lists", "one list per agent (6"], "in_neighbours:"),
    ("not 2-rooted", edit(HEX, "  circulant: [1, 2]",
                          "  in_neighbours: [[], [], [0, 1], [2, 4], [2, 3], [3, 4]]"),
     ["sensing", "not 2-rooted", "node 2", "allowed: a 2-rooted"], "sensing:"),
    ("one in-neighbour", edit(HEX, "  circulant: [1, 2]", "  circulant: [1]"),
     ["sensing", "exactly one sensing in-neighbour", "node 0"], "sensing:"),
    ("circulant offset repeated mod n", edit(HEX, "  circulant: [1, 2]", "  circulant: [1, 7]"),
     ["sensing.circulant[1]", "got 7", "distinct and nonzero mod n"], "circulant:"),
    ("duplicate sensing edge", edit(HEX, "  circulant: [1, 2]", "  edges: [[0, 1], [0, 1]]"),
     ["sensing.edges[1]", "got [0, 1]", "the same edge as sensing.edges[0]", "each edge once"],
     "edges:"),
    ("sensing index out of range", edit(HEX, "  circulant: [1, 2]", "  edges: [[0, 1], [0, 6]]"),
     ["sensing.edges[1][1]", "got 6", "an agent index 0..5"], "edges:"),
    ("initial overlap", edit(HEX, "  scale: 2.5", "  scale: 0.2"),
     ["agents", "agents[0] and agents[1] overlap at t=0 (signed distance -0.",
      "signed distance > 0"],
     "agents:"),
    ("link beyond R_m", edit(HEX, "  scale: 2.5", "  scale: 10.0"),
     ["agents", "maintained link agents[0]-agents[1] is at distance 9.452", "R_m = 6.0"],
     "agents:"),
    ("obstacle on an agent", edit(HEX, "centre: [20.0, 0.0]", "centre: [1.55, 0.44]"),
     ["obstacles[0]", "obstacles[0] overlaps agents[0] at t=0 (signed distance -", "> 0"],
     "centre: [1.55"),
    ("one leader", HEX + LEADER_1,
     ["leaders", "got a list of 1", "exactly 2 leaders"], "leaders:"),
    ("leader index out of range", HEX + LEADERS_BAD_AGENT,
     ["leaders[1].agent", "got 9", "an agent index 0..5"], "agent: 9"),
    ("trajectory kind", HEX + LEADER_1.replace("kind: linear", "kind: circle"),
     ["leaders[0].trajectory.kind", "got 'circle'", "'linear', 'waypoints'"], "kind: circle"),
    ("waypoint times", edit(LEAD, "[10.0, 7.0, 0.0]", "[0.0, 7.0, 0.0]"),
     ["leaders[1].trajectory.points[1][0]", "got 0.0", "a time > 0.0 (strictly increasing)"],
     None),
    ("heading list length", edit(HEX, HEADINGS, "  heading: [0.0, 0.5]"),
     ["agents.heading", "got [0.0, 0.5]", "one heading per agent (6 numbers)"], "heading:"),
    ("swap index", edit(HEX, "swap: [[0, 1]]", "swap: [[0, 6]]"),
     ["agents.swap[0][1]", "got 6", "an agent index 0..5"], "swap:"),
    ("video size", HEX + "video: {size: [1000, 720]}\n",
     ["video.size[0]", "got 1000", "a multiple of 16"], "video:"),
    ("colour", edit(LEAD, 'colour: "#ff0000"', "colour: red"),
     ["agents[0].colour", "got 'red'", "'#rrggbb'"], "lead_a"),
    ("rgb colour", edit(LEAD, "colour: [0, 255, 0]", "colour: [0, 256, 0]"),
     ["agents[1].colour[1]", "got 256", "less than or equal to 255"], "lead_b"),
    ("communication weights", edit(LEAD, "[1.0, 2.0, 1.0, 0.5, 1.0]", "[1.0, 2.0]"),
     ["communication.weights", "got [1.0, 2.0]", "one weight per edge (5 numbers)"], "weights:"),
    ("per-agent v_tilde length", edit(LEAD, "[[0, 0], [0, 0], [0.1, 0.2], [0.3, 0.4]]", "[[0, 0]]"),
     ["initial.v_tilde", "got 1 vectors", "one per agent (4)"], "v_tilde:"),
    ("duplicate name", edit(LEAD, "name: lead_b", "name: lead_a"),
     ["agents[1].name", "got 'lead_a'", "agents[0]", "a unique name"], "colour: [0, 255"),
    ("randomize gain name", HEX + "randomize:\n  gains:\n    foo: {dist: normal, sigma: 1}\n",
     ["randomize.gains.foo", "got 'foo'", "'alpha', 'mu1'"], "foo:"),
    ("randomize distribution", HEX + "randomize:\n  position: {dist: cauchy, sigma: 1}\n",
     ["randomize.position.dist", "got 'cauchy'", "'normal', 'uniform'"], "position:"),
    ("randomize size factor", HEX + "randomize:\n  size: {dist: normal, sigma: 0.1}\n",
     ["randomize.size.mean", "got 0.0", "mean > 0"], "size: {dist"),
    ("duplicate key", edit(HEX, "  mu4: 1.0", "  mu4: 1.0\n  mu4: 2.0"),
     ["gains.mu4", "duplicate key 'mu4' (first at line", "each key once"], "mu4: 2.0"),
    ("agents not a list or generator", mutate(HEX, lambda d: d.update(agents=5)),
     ["agents", "got 5", "a list of agents", "or a generator block"], None),
    ("gains not a mapping", mutate(HEX, lambda d: d.update(gains=[1, 2])),
     ["gains", "got [1, 2]", "a mapping with the keys alpha, mu1"], None),
    ("empty document", "# nothing\n",
     ["got null", "a mapping with the keys name, description"], None),
]


@pytest.mark.parametrize(("text", "parts", "needle"), [b[1:] for b in BAD],
                         ids=[b[0] for b in BAD])
def test_bad_input_names_field_value_and_allowed(text, parts, needle):
    msg = error_of(text)
    for part in parts:
        assert part in msg, f"{part!r} not in {msg!r}"
    assert msg.startswith("bad.yaml"), msg
    if needle is not None:
        line = line_of(text, needle)
        assert msg.startswith(f"bad.yaml:{line}: "), (line, msg)


def test_at_least_15_distinct_bad_inputs():
    assert len({b[0] for b in BAD}) >= 15


def test_every_schema_error_is_reported_one_per_line():
    text = edit(edit(HEX, "  mu3: 5.0", "  mu3: -1"), "  dt: 0.01", "  dt: zero")
    msg = error_of(text)
    lines = msg.splitlines()
    assert len(lines) == 2
    assert lines[0].startswith(f"bad.yaml:{line_of(text, 'mu3:')}: gains.mu3: got -1")
    assert lines[1].startswith(f"bad.yaml:{line_of(text, 'dt:')}: timing.dt: got 'zero'")
    with pytest.raises(ScenarioError) as info:
        loads(text, source="bad.yaml")
    assert [i.path for i in info.value.issues] == ["gains.mu3", "timing.dt"]


def test_yaml_syntax_error_has_file_and_line():
    text = edit(HEX, "  mu3: 5.0", "  mu3: [5.0\n  mu4: {")
    msg = error_of(text)
    assert msg.startswith("bad.yaml:") and "YAML syntax error" in msg
    line = int(msg.split(":")[1])
    assert line_of(text, "mu3:") <= line <= line_of(text, "mu3:") + 3


def test_unreadable_file(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read the file"):
        load(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text(edit(HEX, "  mu1: 4.0392", "  mu1: 5.2"))
    with pytest.raises(ScenarioError) as info:
        load(bad).build()
    assert str(info.value).startswith(f"{bad}:{line_of(HEX, 'mu1:')}: gains.mu1: got 5.2")


def test_seed_argument_is_validated():
    with pytest.raises(ScenarioError, match=r"seed: got -1 \(seed argument\)"):
        loads(HEX).build(seed=-1)


def test_a_python_built_model_builds_without_lines():
    doc = yaml.safe_load(HEX)
    doc["gains"]["mu1"] = 5.2
    s = Scenario.model_validate(doc)
    with pytest.raises(ScenarioError) as info:
        s.build()
    assert str(info.value).startswith("<scenario>: gains.mu1: got 5.2")


# --------------------------------------------------------------------------------------
# Warnings
# --------------------------------------------------------------------------------------

HEAD_ON = """
agents:
  - {pose: [0, 0, 0], size: [1, 1], velocity: [1, 0]}
  - {pose: [3, 0, 0], size: [1, 1], velocity: [-0.99, 0]}
  - {pose: [0, 2, 0], size: [1, 1]}
  - {pose: [3, 2, 0], size: [1, 1]}
formation: {points: [[0, 0], [1, 0], [1, 1], [0, 1]]}
sensing: {in_neighbours: [[], [], [0, 1], [1, 2]]}
gains: {mu3: MU3, mu4: 1, r_a: 0.1, R_a: 0.6, r_m: 4.5, R_m: 6}
timing: {duration: 5}
"""


def test_mu3_below_the_safety_bound_warns():
    # docs/paper.md §6/§7: closing speed 1.99, bound v_n^2 / (4 (R_a - r_a)) = 1.98005
    with pytest.warns(ScenarioWarning) as record:
        loads(HEAD_ON.replace("MU3", "1"), source="w.yaml").build()
    msg = str(record[0].message)
    assert "gains.mu3: got 1" in msg and "1.98005" in msg and "v_n = 1.99" in msg
    assert "agents[0] and agents[1]" in msg
    assert msg.startswith(f"w.yaml:{line_of(HEAD_ON, 'gains:')}: ")
    with warnings.catch_warnings():
        warnings.simplefilter("error", ScenarioWarning)
        loads(HEAD_ON.replace("MU3", "5")).build()
    # avoidance off: nothing to warn about
    with warnings.catch_warnings():
        warnings.simplefilter("error", ScenarioWarning)
        loads(HEAD_ON.replace("MU3", "1").replace("R_m: 6}", "R_m: 6, avoidance: false}")).build()


def test_mu3_warning_against_obstacles():
    text = (HEAD_ON.replace("MU3", "1").replace("velocity: [1, 0]", "velocity: [0, 0]")
            .replace("velocity: [-0.99, 0]", "velocity: [0, -2]")
            + "obstacles: [{centre: [3, -3], size: [2, 1]}]\n")
    with pytest.warns(ScenarioWarning, match=r"agents\[1\] and obstacles\[0\]"):
        loads(text).build()


# --------------------------------------------------------------------------------------
# Seeds and randomize
# --------------------------------------------------------------------------------------

ARRAYS = ("p0", "phi0", "v0", "lengths", "widths", "masses", "colours", "links", "p_tilde0",
          "v_tilde0")


def _fingerprint(setup: Setup) -> dict[str, bytes]:
    out = {name: getattr(setup, name).tobytes() for name in ARRAYS}
    out["s"] = setup.law.s.tobytes()
    out["alpha"] = np.float64(setup.law.alpha).tobytes()
    out["gains"] = repr(setup.gains).encode()
    return out


def test_same_seed_is_bit_identical_and_seeds_differ():
    s = loads(RAND)
    a, b = s.build(), loads(RAND).build()
    assert _fingerprint(a) == _fingerprint(b)
    assert a.seed == 11
    c = s.build(seed=12)
    fa, fc = _fingerprint(a), _fingerprint(c)
    for name in ("p0", "phi0", "v0", "lengths", "widths", "s", "alpha", "gains"):
        assert fa[name] != fc[name], name
    assert c.seed == 12
    assert _fingerprint(s.build(seed=12)) == fc
    # the draws are within their bounds
    assert 4.0 <= c.gains.mu3 <= 6.0 and 1.5 <= c.law.alpha <= 2.5
    assert np.all((c.lengths >= 0.45) & (c.lengths <= 0.55))


def test_the_seed_governs_generators_and_complex_weights_without_randomize():
    text = RAND.split("randomize:")[0]
    a, b = build_quiet(text, seed=1), build_quiet(text, seed=2)
    assert not np.array_equal(a.phi0, b.phi0)  # heading: random
    assert not np.array_equal(a.law.s, b.law.s)  # 3 in-neighbours: seeded null-space weights
    assert _fingerprint(build_quiet(text, seed=1)) == _fingerprint(a)


def test_invalid_draws_are_redrawn(monkeypatch):
    calls = []
    real = scenario_module.draw

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(scenario_module, "draw", counting)
    text = HEX + "randomize:\n  position: {dist: normal, sigma: 0.9}\n"
    s = loads(text)
    attempts = []
    for seed in range(12):
        calls.clear()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ScenarioWarning)
            setup = s.build(seed=seed)
        attempts.append(len(calls))
        p, phi, ln, w = setup.p0, setup.phi0, setup.lengths, setup.widths
        i, j = np.triu_indices(6, 1)
        assert signed_distance(p[i], phi[i], ln[i], w[i], p[j], phi[j], ln[j], w[j])[0].min() > 0
    assert max(attempts) > 1  # some seeds needed a redraw


def test_randomize_that_overlaps_at_every_draw_is_a_clear_error():
    text = HEX + "randomize:\n  size: {dist: uniform, low: 5, high: 6}\n  max_attempts: 7\n"
    msg = error_of(text)
    assert msg.startswith(f"bad.yaml:{line_of(text, 'randomize:')}: randomize: ")
    assert "no valid draw in 7 attempts (overlap: 7)" in msg
    assert "allowed: a randomize block that can produce a valid scenario" in msg
    assert "overlap at t=0" in msg


def test_errors_that_no_draw_can_fix_are_not_wrapped():
    text = (edit(HEX, "  mu1: 4.0392", "  mu1: 5.2")
            + "randomize:\n  position: {dist: normal, sigma: 0.1}\n")
    msg = error_of(text)
    assert "randomize" not in msg and "gains.mu1: got 5.2" in msg


def test_drawn_gain_out_of_range_names_the_draw():
    text = (HEX + "randomize:\n  gains:\n    mu1: {dist: uniform, low: 5, high: 6}\n"
            "  max_attempts: 2\n")
    msg = error_of(text)
    assert "no valid draw in 2 attempts (gains: 2)" in msg
    assert "randomize.gains.mu1: got 5." in msg and "(drawn by randomize.gains)" in msg


# --------------------------------------------------------------------------------------
# Schema
# --------------------------------------------------------------------------------------


def test_json_schema_documents_every_field():
    schema = json_schema()
    assert schema["title"] == "rectform scenario" and "$schema" in schema
    assert set(schema["properties"]) == set(Scenario.model_fields)
    assert set(schema["required"]) == {"agents", "formation", "sensing", "gains", "timing"}
    blocks = [schema, *schema["$defs"].values()]
    for block in blocks:
        assert block.get("additionalProperties") is False, block.get("title")
        for name, prop in block.get("properties", {}).items():
            assert prop.get("description"), (block.get("title"), name)


# --------------------------------------------------------------------------------------
# Trajectories
# --------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------
# Fuzzing: mutated valid documents give a Setup or a ScenarioError, nothing else
# --------------------------------------------------------------------------------------

BASES = [yaml.safe_load(t) for t in (HEX, LEAD, RAND)]

SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-3, 12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e9, 1e12, 2**40, 1e-300, "auto", "random", "ring", "grid",
                     "formation", "linear", "waypoints", "normal", "uniform", "#00ff00", ""]),
    st.text(max_size=8),
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner,
                                                                max_size=3),
    max_leaves=8,
)
KEYS = st.one_of(st.text(max_size=8), st.sampled_from(sorted(
    {k for b in BASES for k in b} | {"generator", "points", "radius", "edges", "circulant"})))


def _paths(node, path=()):
    yield path
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*path, i))


def _get(node, path):
    for el in path:
        node = node[el]
    return node


@st.composite
def mutated_documents(draw):
    doc = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(list(_paths(doc))))
        op = draw(st.sampled_from(["delete", "replace", "insert"]))
        if not path:
            if op == "replace" and draw(st.booleans()):
                doc = draw(VALUES)
            continue
        parent = _get(doc, path[:-1])
        if op == "delete":
            del parent[path[-1]]
        elif op == "replace":
            parent[path[-1]] = draw(VALUES)
        else:
            target = _get(doc, path)
            if isinstance(target, dict):
                target[draw(KEYS)] = draw(VALUES)
            elif isinstance(target, list):
                target.insert(draw(st.integers(0, len(target))), draw(VALUES))
            else:
                parent[path[-1]] = draw(VALUES)
        if not isinstance(doc, dict | list):
            break
    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_documents())
def test_fuzzed_documents_give_a_setup_or_a_scenario_error(text):
    try:
        setup = build_quiet(text, source="fuzz.yaml")
    except ScenarioError as e:
        assert str(e).startswith("fuzz.yaml")
        assert all(i.message for i in e.issues)
    else:
        assert isinstance(setup, Setup) and setup.p0.size == setup.law.n


def test_errors_scenarios_and_setups_pickle():
    """Sweeps send them between processes."""
    import pickle

    s = load(DATA / "leaders.yaml")
    setup = s.build()
    s2 = pickle.loads(pickle.dumps(s))
    assert s2 == s and s2.line("gains", "mu3") == s.line("gains", "mu3") == line_of(LEAD, "mu3:")
    setup2 = pickle.loads(pickle.dumps(setup))
    assert _fingerprint(setup2) == _fingerprint(setup)
    with pytest.raises(ScenarioError) as info:
        loads(edit(HEX, "  mu1: 4.0392", "  mu1: 5.2"), source="bad.yaml").build()
    e2 = pickle.loads(pickle.dumps(info.value))
    assert str(e2) == str(info.value) and e2.issues == info.value.issues
