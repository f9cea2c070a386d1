"""Semantic checks that warn: mu3 below the docs/paper.md §4 bound for the initial closing
speeds, against agents and obstacles (the errors are in test_loading.py's table)."""

from __future__ import annotations

import warnings

import pytest

from sim.scenario import ScenarioError, ScenarioWarning, build, loads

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


def test_mu3_below_the_safety_bound_warns(kit):
    # docs/paper.md §6/§7: closing speed 1.99, bound v_n^2 / (4 (R_a - r_a)) = 1.98005
    with pytest.warns(ScenarioWarning) as record:
        loads(HEAD_ON.replace("MU3", "1"), source="w.yaml").build()
    msg = str(record[0].message)
    assert "gains.mu3: got 1" in msg and "1.98005" in msg and "v_n = 1.99" in msg
    assert "agents[0] and agents[1]" in msg
    assert msg.startswith(f"w.yaml:{kit.line_of(HEAD_ON, 'gains:')}: ")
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


def test_warnings_point_at_the_caller_of_build():
    text = HEAD_ON.replace("MU3", "1")
    with pytest.warns(ScenarioWarning) as record:
        loads(text).build()
    with pytest.warns(ScenarioWarning) as direct:
        build(loads(text))
    assert record[0].filename == direct[0].filename == __file__


def _all_pairs_closing_speed(p, v, q, u, same):
    """The reference: every pair's closing speed, the first largest in (i, k) order."""
    import numpy as np
    dp, dv = p[:, None] - q[None, :], v[:, None] - u[None, :]
    dist = np.abs(dp)
    with np.errstate(invalid="ignore", divide="ignore"):
        vn = np.where(dist > 0, -(dv.real * dp.real + dv.imag * dp.imag) / dist, 0.0)
    if same:
        np.fill_diagonal(vn, 0.0)
    flat = int(np.argmax(vn))
    best = float(vn.flat[flat])
    return (best, flat // q.size, flat % q.size) if best > 0 else (0.0, -1, -1)


def test_closing_speed_search_is_the_all_pairs_maximum():
    """The pruned search gives every pair's maximum and the same pair, ties included
    (velocities rounded to a few values tie often; the same pair's two orders always), in
    blocks of any size (one row, a few, all)."""
    import numpy as np

    from sim.scenario.checks import _max_closing_speed
    rng = np.random.default_rng(7)
    for _ in range(200):
        n, m = int(rng.integers(1, 50)), int(rng.integers(1, 20))
        p = np.round(rng.standard_normal(n) + 1j * rng.standard_normal(n), 1)
        v = np.round(rng.standard_normal(n) + 1j * rng.standard_normal(n),
                     int(rng.integers(0, 3)))
        q = rng.standard_normal(m) + 1j * rng.standard_normal(m)
        u = np.zeros(m, complex)
        agents = _all_pairs_closing_speed(p, v, p, v, True)
        obstacles = _all_pairs_closing_speed(p, v, q, u, False)
        for entries in (1, 3 * n, 2**20):
            assert _max_closing_speed(p, v, p, v, True, entries) == agents
            assert _max_closing_speed(p, v, q, u, False, entries) == obstacles
    # all diverging: no pair closes in
    p = np.arange(5.0) + 0j
    assert _max_closing_speed(p, p * 0.1, p, p * 0.1, True) == (0.0, -1, -1)


CARTS = """
agents:
  - {pose: [0, 0, PHI], size: SIZE, name: cart_a}
  - {pose: [3, 0, 0], size: SIZE}
  - {pose: [0, 3, 0], size: SIZE}
formation: {points: [[0, 0], [1, 0], [0, 1]]}
sensing: {in_neighbours: [[], [], [0, 1]]}
gains: {mu3: 5, mu4: 1, r_a: 0.1, R_a: 0.6, r_m: 4.5, R_m: 6}
timing: {duration: 5}
"""


def _cart_warnings(phi: str, size: str) -> list[str]:
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always", ScenarioWarning)
        loads(CARTS.replace("PHI", phi).replace("SIZE", size), source="c.yaml").build()
    return [str(w.message) for w in record if issubclass(w.category, ScenarioWarning)]


def test_a_heading_in_degrees_warns_that_headings_are_radians():
    (msg,) = [m for m in _cart_warnings("180", "[1.2, 0.6]") if "heading" in m]
    assert msg.startswith("c.yaml:3: agents[0].pose: headings outside [-2 pi, 2 pi]: "
                          "agents[0] (cart_a) 180 rad; headings are in radians (180 degrees "
                          "is 3.14159 rad)")
    # negative control: the same heading in radians
    assert not [m for m in _cart_warnings("3.14159", "[1.2, 0.6]") if "heading" in m]


def test_sizes_implausible_for_metres_get_the_unit_hint():
    # a 1.2 x 0.6 m cart given as 0.012 x 0.006 (written in hundreds of metres): tiny boxes
    (msg,) = [m for m in _cart_warnings("0", "[0.012, 0.006]") if "metres" in m]
    assert "sizes or distances implausible for metres (lengths are in metres: the boxes' " \
        "sides run from 0.006 m to 0.012 m" in msg
    # in centimetres the boxes overlap, and the error carries the hint and the unit
    with pytest.raises(ScenarioError) as info:
        loads(CARTS.replace("PHI", "0").replace("SIZE", "[120, 60]"), source="c.yaml").build()
    assert "(signed distance -60 m) (lengths are in metres: the boxes' sides run from 60 m " \
        "to 120 m" in str(info.value)
    assert "agents[0] (cart_a) and agents[1] overlap" in str(info.value)
    # negative control: metres
    assert not [m for m in _cart_warnings("0", "[1.2, 0.6]") if "metres" in m]


def test_cut_lists_say_how_many_more_in_line_order():
    # seven agents in a row 2 m apart, each on its own line, all linked to agent 0 beyond R_m
    rows = "\n".join(f"  - {{pose: [{4 + 4 * k}, 0, 0], size: [1, 0.5]}}" for k in range(7))
    text = ("agents:\n  - {pose: [0, 0, 0], size: [1, 0.5]}\n" + rows + "\n"
            "formation: {polygon: {radius: 1}}\n"
            "sensing: {in_neighbours: [[], [], " + ", ".join(["[0, 1]"] * 6) + "]}\n"
            "gains: {mu3: 5, mu4: 1, r_a: 0.1, R_a: 0.6, r_m: 4.5, R_m: 6}\n"
            "obstacles:\n" + "".join(f"  - {{centre: [{4 + 4 * k}, 0], size: [0.2, 0.2], "
                                     f"name: post{k}}}\n" for k in range(7)) +
            "timing: {duration: 5}\n")
    with pytest.raises(ScenarioError) as info:
        loads(text, source="r.yaml").build()
    lines = str(info.value).splitlines()
    numbers = [int(x.split(":")[1]) for x in lines]
    assert numbers == sorted(numbers)
    assert sum("overlaps" in x for x in lines) == 5
    assert any(x.endswith("obstacles: ... and 2 more obstacles on agents") for x in lines)
    assert any("... and " in x and "more links at or beyond R_m" in x for x in lines)
    assert "obstacles[0] (post0) overlaps agents[1] at t=0" in str(info.value)
    assert "is at distance 5 m at t=0" not in str(info.value)  # the first is 2.5 m beyond


def test_boxes_starting_inside_r_a_name_the_closest_pair_and_count_the_rest():
    text = CARTS.replace("PHI", "0").replace("SIZE", "[1.2, 0.6]")
    close = text.replace("[3, 0, 0]", "[1.25, 0, 0]").replace("[0, 3, 0]", "[2.52, 0, 0]")
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always", ScenarioWarning)
        loads(close, source="c.yaml").build()
    (msg,) = [str(w.message) for w in record if "pole" in str(w.message)]
    assert "agents[0] (cart_a) and agents[1] start at distance 0.05 m <= r_a = 0.1 m" in msg
    assert msg.endswith("(docs/paper.md §4) ... and 1 more pair")
    # negative control: the carts spread out
    assert not [m for m in _cart_warnings("0", "[1.2, 0.6]") if "pole" in m]
