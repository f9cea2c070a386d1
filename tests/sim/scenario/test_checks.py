"""Semantic checks that warn: mu3 below the docs/paper.md §4 bound for the initial closing
speeds, against agents and obstacles (the errors are in test_loading.py's table)."""

from __future__ import annotations

import warnings

import pytest

from sim.scenario import ScenarioWarning, build, loads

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
