"""Loading scenario files: every problem as file:line: path: got VALUE; allowed: WHAT,
YAML syntax errors, unreadable files, and errors that survive pickling (sweeps)."""

from __future__ import annotations

import pickle

import pytest
import yaml

from sim.scenario import Scenario, ScenarioError, load, loads

# --------------------------------------------------------------------------------------
# Bad input: field path, value and what is allowed (and the line where known)
# --------------------------------------------------------------------------------------

LEADER_1 = "leaders:\n  - {agent: 0, trajectory: {kind: linear, velocity: [1, 0]}}\n"
LEADERS_BAD_AGENT = LEADER_1 + "  - {agent: 9, trajectory: {kind: linear, velocity: [1, 0]}}\n"

# (id, the text made from the kit, substrings, (needle for the expected line, or None))
BAD = [
    ("mu1 out of range", lambda k: k.edit(k.HEX, "  mu1: 4.0392", "  mu1: 5.2"),
     ["gains.mu1", "got 5.2 /m^2;", "0 < mu1 < 4.48799 /m^2", "pi / (2 (R_a^2 - r_a^2))",
      "with r_a = 0.1 m, R_a = 0.6 m"], "mu1:"),
    ("mu2 out of range", lambda k: k.edit(k.HEX, "  mu2: 0.099633", "  mu2: 0.5"),
     ["gains.mu2", "got 0.5", "0 < mu2 < 0.0997331"], "mu2:"),
    ("unknown key in gains", lambda k: k.edit(k.HEX, "  eps: 0.2", "  eps: 0.2\n  foo: 1"),
     ["gains.foo", "unknown key 'foo'", "allowed keys: alpha, mu1, mu2, mu3"], "foo:"),
    ("unknown top-level key", lambda k: k.HEX + "agentz: 3\n",
     ["agentz", "unknown key 'agentz'", "allowed keys: name, description, seed, agents"],
     "agentz:"),
    ("unknown key in a generator",
     lambda k: k.edit(k.HEX, "  scale: 2.5", "  scale: 2.5\n  radius: 3"),
     ["agents.radius", "unknown key 'radius'", "allowed keys: count, size", "scale, rotation"],
     "radius:"),
    ("missing duration", lambda k: k.edit(k.HEX, "  duration: 60.0\n", ""),
     ["timing.duration", "missing required key 'duration'"], "timing:"),
    ("unknown generator", lambda k: k.edit(k.HEX, "generator: formation", "generator: hex"),
     ["agents.generator", "got 'hex'", "'ring', 'grid', 'random', 'formation'"], "generator:"),
    ("size not a list", lambda k: k.edit(k.HEX, "  size: [0.6, 0.3]", "  size: big"),
     ["agents.size", "got 'big'", "a list of 2 items"], "size:"),
    ("size of 3", lambda k: k.edit(k.HEX, "  size: [0.6, 0.3]", "  size: [0.6, 0.3, 1]"),
     ["agents.size", "got [0.6, 0.3, 1]", "a list of 2 items"], "size:"),
    ("negative size", lambda k: k.edit(k.HEX, "  size: [0.6, 0.3]", "  size: [-0.6, 0.3]"),
     ["agents.size[0]", "got -0.6", "greater than 0"], "size:"),
    ("nan gain", lambda k: k.edit(k.HEX, "  mu3: 5.0", "  mu3: .nan"),
     ["gains.mu3", "got nan", "finite number"], "mu3:"),
    ("bool gain", lambda k: k.edit(k.HEX, "  mu3: 5.0", "  mu3: true"),
     ["gains.mu3", "got true", "a valid number"], "mu3:"),
    ("alpha word", lambda k: k.edit(k.HEX, "  alpha: auto", "  alpha: fast"),
     ["gains.alpha", "got 'fast'", "a number > 0 or 'auto'"], "alpha:"),
    ("alpha below the bound", lambda k: k.edit(k.HEX, "  alpha: auto", "  alpha: 0.5"),
     ["gains.alpha", "got 0.5", "alpha > 0.862973", "stability bound"], "alpha:"),
    # in line order: mu1 (line above R_a, out of range for R_a = 5) comes first
    ("R_a >= r_m", lambda k: k.edit(k.HEX, "  R_a: 0.6", "  R_a: 5.0"),
     ["gains.R_a", "got 5.0", "got 5.0 m;", "R_a < r_m (r_m = 4.5 m)"], "mu1:"),
    ("r_a >= R_a", lambda k: k.edit(k.HEX, "  r_a: 0.1", "  r_a: 0.7"),
     ["gains.r_a", "got 0.7", "got 0.7 m;", "r_a < R_a (R_a = 0.6 m)"], "r_a:"),
    ("r_m >= R_m", lambda k: k.edit(k.HEX, "  R_m: 6.0", "  R_m: 4.0"),
     ["gains.r_m", "got 4.5", "got 4.5 m;", "r_m < R_m (R_m = 4.0 m)"], "r_m:"),
    ("delta too large", lambda k: k.edit(k.HEX, "  eps: 0.2", "  eps: 0.2\n  delta: 0.6"),
     ["gains.delta", "got 0.6", "0 < delta < min(R_a - r_a, R_m - r_m) = 0.5 m"], "delta:"),
    ("formation count mismatch",
     lambda k: k.edit(k.HEX, "  polygon: {radius: 1.0}", "  points: [[0, 0], [1, 0]]"),
     ["formation.points", "got 2 points", "one point per agent (6"], "points:"),
    ("two formation forms",
     lambda k: k.edit(k.HEX, "  polygon: {radius: 1.0}",
                      "  polygon: {radius: 1.0}\n  grid: {cols: 2, spacing: [1, 1]}"),
     ["formation", "exactly one of points, polygon, grid"], "formation:"),
    ("in_neighbours count mismatch",
     lambda k: k.edit(k.HEX, "  circulant: [1, 2]", "  in_neighbours: [[1, 2]]"),
     ["sensing.in_neighbours", "got 1 lists", "one list per agent (6"], "in_neighbours:"),
    ("not 2-rooted", lambda k: k.edit(k.HEX, "  circulant: [1, 2]",
                                      "  in_neighbours: [[], [], [0, 1], [2, 4], [2, 3], [3, 4]]"),
     ["sensing", "not 2-rooted", "node 2", "allowed: a 2-rooted"], "sensing:"),
    ("one in-neighbour", lambda k: k.edit(k.HEX, "  circulant: [1, 2]", "  circulant: [1]"),
     ["sensing", "exactly one sensing in-neighbour", "node 0"], "sensing:"),
    ("circulant offset repeated mod n",
     lambda k: k.edit(k.HEX, "  circulant: [1, 2]", "  circulant: [1, 7]"),
     ["sensing.circulant[1]", "got 7", "distinct and nonzero mod n"], "circulant:"),
    ("bisection cols not a divisor",
     lambda k: k.edit(k.HEX, "  circulant: [1, 2]", "  bisection: {cols: 4}"),
     ["sensing.bisection.cols", "got 4 with 6 agents", "a divisor of the agent count"],
     "bisection:"),
    ("bisection of one row",
     lambda k: k.edit(k.HEX, "  circulant: [1, 2]", "  bisection: {cols: 6}"),
     ["sensing.bisection.cols", "got 6 with 6 agents", "at least 2 rows"], "bisection:"),
    ("duplicate sensing edge",
     lambda k: k.edit(k.HEX, "  circulant: [1, 2]", "  edges: [[0, 1], [0, 1]]"),
     ["sensing.edges[1]", "got [0, 1]", "the same edge as sensing.edges[0]", "each edge once"],
     "edges:"),
    ("sensing index out of range",
     lambda k: k.edit(k.HEX, "  circulant: [1, 2]", "  edges: [[0, 1], [0, 6]]"),
     ["sensing.edges[1][1]", "got 6", "an agent index 0..5"], "edges:"),
    ("initial overlap", lambda k: k.edit(k.HEX, "  scale: 2.5", "  scale: 0.2"),
     ["agents", "agents[0] and agents[1] overlap at t=0 (signed distance -0.",
      "signed distance > 0"],
     "agents:"),
    ("link beyond R_m", lambda k: k.edit(k.HEX, "  scale: 2.5", "  scale: 10.0"),
     ["agents", "maintained link agents[0]-agents[1] is at distance 9.452", "R_m = 6.0"],
     "agents:"),
    ("obstacle on an agent", lambda k: k.edit(k.HEX, "centre: [20.0, 0.0]", "centre: [1.55, 0.44]"),
     ["obstacles[0]", "obstacles[0] (wall) overlaps agents[0] at t=0 (signed distance -",
      " m);", "> 0 m"],
     "centre: [1.55"),
    ("one leader", lambda k: k.HEX + LEADER_1,
     ["leaders", "got a list of 1", "exactly 2 leaders"], "leaders:"),
    ("leader index out of range", lambda k: k.HEX + LEADERS_BAD_AGENT,
     ["leaders[1].agent", "got 9", "an agent index 0..5 or an agent's name"], "agent: 9"),
    ("leader name unknown", lambda k: k.HEX + LEADERS_BAD_AGENT.replace("agent: 9",
                                                                       "agent: a00"),
     ["leaders[1].agent", "got 'a00' (did you mean 'a0'?)", "an agent name of this scenario"],
     "agent: a00"),
    ("trajectory kind", lambda k: k.HEX + LEADER_1.replace("kind: linear", "kind: circle"),
     ["leaders[0].trajectory.kind", "got 'circle'", "'linear', 'waypoints'"], "kind: circle"),
    ("waypoint times", lambda k: k.edit(k.LEAD, "[10.0, 7.0, 0.0]", "[0.0, 7.0, 0.0]"),
     ["leaders[1].trajectory.points[1][0]", "got 0.0", "a time > 0.0 (strictly increasing)"],
     None),
    ("heading list length",
     lambda k: k.edit(k.HEX, k.HEX.splitlines()[k.line_of(k.HEX, "heading:") - 1],
                      "  heading: [0.0, 0.5]"),
     ["agents.heading", "got [0.0, 0.5]", "one heading per agent (6 numbers)"], "heading:"),
    ("swap index", lambda k: k.edit(k.HEX, "swap: [[0, 1]]", "swap: [[0, 6]]"),
     ["agents.swap[0][1]", "got 6", "an agent index 0..5"], "swap:"),
    ("video size", lambda k: k.HEX + "video: {size: [1000, 720]}\n",
     ["video.size[0]", "got 1000", "a multiple of 16"], "video:"),
    ("colour", lambda k: k.edit(k.LEAD, 'colour: "#ff0000"', "colour: red"),
     ["agents[0].colour", "got 'red'", "'#rrggbb'"], "lead_a"),
    ("rgb colour", lambda k: k.edit(k.LEAD, "colour: [0, 255, 0]", "colour: [0, 256, 0]"),
     ["agents[1].colour[1]", "got 256", "less than or equal to 255"], "lead_b"),
    ("communication weights", lambda k: k.edit(k.LEAD, "[1.0, 2.0, 1.0, 0.5, 1.0]", "[1.0, 2.0]"),
     ["communication.weights", "got [1.0, 2.0]", "one weight per edge (5 numbers)"], "weights:"),
    ("per-agent v_tilde length",
     lambda k: k.edit(k.LEAD, "[[0, 0], [0, 0], [0.1, 0.2], [0.3, 0.4]]", "[[0, 0]]"),
     ["initial.v_tilde", "got 1 vectors", "one per agent (4)"], "v_tilde:"),
    ("duplicate name", lambda k: k.edit(k.LEAD, "name: lead_b", "name: lead_a"),
     ["agents[1].name", "got 'lead_a'", "agents[0]", "a unique name"], "colour: [0, 255"),
    ("randomize gain name",
     lambda k: k.HEX + "randomize:\n  gains:\n    foo: {dist: normal, sigma: 1}\n",
     ["randomize.gains.foo", "got 'foo'", "'alpha', 'mu1'"], "foo:"),
    ("randomize distribution",
     lambda k: k.HEX + "randomize:\n  position: {dist: cauchy, sigma: 1}\n",
     ["randomize.position.dist", "got 'cauchy'", "'normal', 'uniform'"], "position:"),
    ("randomize size factor", lambda k: k.HEX + "randomize:\n  size: {dist: normal, sigma: 0.1}\n",
     ["randomize.size.mean", "got 0.0", "mean > 0"], "size: {dist"),
    ("duplicate key", lambda k: k.edit(k.HEX, "  mu4: 1.0", "  mu4: 1.0\n  mu4: 2.0"),
     ["gains.mu4", "duplicate key 'mu4' (first at line", "each key once"], "mu4: 2.0"),
    ("agents not a list or generator", lambda k: k.mutate(k.HEX, lambda d: d.update(agents=5)),
     ["agents", "got 5", "a list of agents", "or a generator block"], None),
    ("gains not a mapping", lambda k: k.mutate(k.HEX, lambda d: d.update(gains=[1, 2])),
     ["gains", "got [1, 2]", "a mapping with the keys alpha, mu1"], None),
    ("empty document", lambda k: "# nothing\n",
     ["got null", "a mapping with the keys name, description"], None),
]


@pytest.mark.parametrize(("make", "parts", "needle"), [b[1:] for b in BAD],
                         ids=[b[0] for b in BAD])
def test_bad_input_names_field_value_and_allowed(kit, make, parts, needle):
    text = make(kit)
    msg = kit.error_of(text)
    for part in parts:
        assert part in msg, f"{part!r} not in {msg!r}"
    assert msg.startswith("bad.yaml"), msg
    if needle is not None:
        line = kit.line_of(text, needle)
        assert msg.startswith(f"bad.yaml:{line}: "), (line, msg)


def test_at_least_15_distinct_bad_inputs():
    assert len({b[0] for b in BAD}) >= 15


def test_every_schema_error_is_reported_one_per_line(kit):
    text = kit.edit(kit.edit(kit.HEX, "  mu3: 5.0", "  mu3: -1"), "  dt: 0.01", "  dt: zero")
    msg = kit.error_of(text)
    lines = msg.splitlines()
    assert len(lines) == 2
    assert lines[0].startswith(f"bad.yaml:{kit.line_of(text, 'mu3:')}: gains.mu3: got -1")
    assert lines[1].startswith(f"bad.yaml:{kit.line_of(text, 'dt:')}: timing.dt: got 'zero'")
    with pytest.raises(ScenarioError) as info:
        loads(text, source="bad.yaml")
    assert [i.path for i in info.value.issues] == ["gains.mu3", "timing.dt"]


def test_a_flood_of_schema_errors_is_cut_to_the_first_fifty(kit):
    text = kit.edit(kit.HEX, "  circulant: [1, 2]",
                    "  in_neighbours: [[" + ", ".join(["x"] * 120) + "]]")
    with pytest.raises(ScenarioError) as info:
        loads(text, source="bad.yaml")
    lines = str(info.value).splitlines()
    assert len(lines) == 51
    assert lines[0].endswith("sensing.in_neighbours[0][0]: got 'x'; allowed: a valid integer")
    assert lines[49].endswith("sensing.in_neighbours[0][49]: got 'x'; allowed: a valid integer")
    # the count follows the listed errors, on their line
    assert lines[50] == (f"bad.yaml:{kit.line_of(text, 'in_neighbours:')}: ... and 70 more "
                         "schema errors")
    # negative control: fifty errors are all listed
    text = kit.edit(kit.HEX, "  circulant: [1, 2]",
                    "  in_neighbours: [[" + ", ".join(["x"] * 50) + "]]")
    with pytest.raises(ScenarioError) as info:
        loads(text, source="bad.yaml")
    assert len(info.value.issues) == 50 and "more schema errors" not in str(info.value)


def test_yaml_syntax_error_has_file_and_line(kit):
    text = kit.edit(kit.HEX, "  mu3: 5.0", "  mu3: [5.0\n  mu4: {")
    msg = kit.error_of(text)
    assert msg.startswith("bad.yaml:") and "YAML syntax error" in msg
    line = int(msg.split(":")[1])
    assert kit.line_of(text, "mu3:") <= line <= kit.line_of(text, "mu3:") + 3


def test_unreadable_file(kit, tmp_path):
    with pytest.raises(ScenarioError, match="cannot read the file"):
        load(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text(kit.edit(kit.HEX, "  mu1: 4.0392", "  mu1: 5.2"))
    with pytest.raises(ScenarioError) as info:
        load(bad).build()
    assert str(info.value).startswith(f"{bad}:{kit.line_of(kit.HEX, 'mu1:')}: gains.mu1: got 5.2")


def test_crlf_files_read_like_lf_files(kit, tmp_path):
    crlf, lf = tmp_path / "crlf.yaml", tmp_path / "lf.yaml"
    crlf.write_bytes(kit.HEX.replace("\n", "\r\n").encode())
    lf.write_text(kit.HEX)
    a, b = load(crlf), load(lf)
    assert a.model_dump(warnings=False) == b.model_dump(warnings=False)
    assert a.line("gains", "mu3") == b.line("gains", "mu3")
    assert a.description == "Six agents reach a hexagon; agents 0 and 1 start swapped."


@pytest.mark.parametrize("written", ["6e1", "6.0e1", "6.0e+1", "0.6E2", "600e-1"])
def test_exponents_read_as_yaml_1_2_writes_them(kit, written):
    # PyYAML's YAML 1.1 would make 6e1 and 6.0e1 text, refused by the number field.
    sc = loads(kit.edit(kit.HEX, "duration: 60.0", f"duration: {written}"))
    assert sc.timing.duration == 60.0
    text = kit.edit(kit.HEX, "duration: 60.0", "duration: 6e")  # no exponent: text
    assert "timing.duration: got '6e'" in kit.error_of(text)


def test_seed_argument_is_validated(kit):
    with pytest.raises(ScenarioError, match=r"seed: got -1 \(seed argument\)"):
        loads(kit.HEX).build(seed=-1)


def test_a_python_built_model_builds_without_lines(kit):
    doc = yaml.safe_load(kit.HEX)
    doc["gains"]["mu1"] = 5.2
    s = Scenario.model_validate(doc)
    with pytest.raises(ScenarioError) as info:
        s.build()
    assert str(info.value).startswith("<scenario>: gains.mu1: got 5.2")


def test_errors_scenarios_and_setups_pickle(kit):
    """Sweeps send them between processes."""
    s = load(kit.DATA / "leaders.yaml")
    setup = s.build()
    s2 = pickle.loads(pickle.dumps(s))
    assert s2 == s and s2.line("gains", "mu3") == s.line("gains", "mu3") == kit.line_of(
        kit.LEAD, "mu3:")
    setup2 = pickle.loads(pickle.dumps(setup))
    assert kit.fingerprint(setup2) == kit.fingerprint(setup)
    with pytest.raises(ScenarioError) as info:
        loads(kit.edit(kit.HEX, "  mu1: 4.0392", "  mu1: 5.2"), source="bad.yaml").build()
    e2 = pickle.loads(pickle.dumps(info.value))
    assert str(e2) == str(info.value) and e2.issues == info.value.issues


def test_an_unknown_key_names_the_nearest_known_one_and_no_missing_key_for_it(kit):
    text = kit.edit(kit.HEX, "timing:", "timming:")
    msg = kit.error_of(text)
    assert msg == (f"bad.yaml:{kit.line_of(text, 'timming:')}: timming: unknown key 'timming' "
                   "(did you mean 'timing'?); allowed keys: " + ", ".join(Scenario.model_fields))
    assert "missing required key" not in msg
    # a key spelled like none of the known ones, given in place of the one required key its
    # block lacks, is taken as that key: `rows` where a grid needs `cols`
    msg = kit.error_of(kit.edit(kit.HEX, "  polygon: {radius: 1.0}",
                                "  grid: {rows: 2, spacing: [1.0, 1.0]}"))
    assert msg.endswith("formation.grid.rows: unknown key 'rows' (did you mean 'cols'?); "
                        "allowed keys: cols, spacing")
    assert "missing required key" not in msg
    # negative controls: a key like none of the known ones gets no guess when nothing is
    # missing, nor when two unknown keys could stand for the one missing key
    msg = kit.error_of(kit.edit(kit.HEX, "timing:", "zzz: 1\ntiming:"))
    assert "unknown key 'zzz'; allowed keys:" in msg and "did you mean" not in msg
    msg = kit.error_of(kit.edit(kit.HEX, "timing:", "zzz: 1\nqqq:"))
    assert "unknown key 'zzz'; allowed keys:" in msg and "did you mean" not in msg
    assert "missing required key 'timing'" in msg
