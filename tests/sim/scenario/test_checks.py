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
