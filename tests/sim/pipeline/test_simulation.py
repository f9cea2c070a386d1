"""sim.Simulation: the stepping API a notebook user drives, and that sim.run is built on."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from sim.pipeline.runner import run
from sim.pipeline.simulation import Simulation
from sim.record.summary import without_timings
from sim.scenario import Setup, load

ROOT = Path(__file__).resolve().parents[3]
HEXAGON = ROOT / "tests" / "data" / "hexagon.yaml"
SWAP_NO_AVOIDANCE = ROOT / "scenarios" / "theorem1_swap_no_avoidance.yaml"


def short(path: Path, duration: float) -> Setup:
    return dataclasses.replace(load(path).build(), duration=duration)


def test_stepping_to_the_end_gives_what_run_gives():
    setup = short(HEXAGON, 1.0)
    sim = Simulation(setup)
    times = []
    while not sim.done:
        times.append(sim.step().t)
    stepped = sim.result()
    ran = run(setup)
    assert stepped.status == ran.status == "completed"
    assert times == [k * setup.dt for k in range(round(1.0 / setup.dt) + 1)]
    for key, x in ran.trajectory.items():
        np.testing.assert_array_equal(stepped.trajectory[key], x, err_msg=key)
    assert without_timings(stepped.summary) == without_timings(ran.summary)


def test_step_reports_the_state_read_from_pymunk_and_the_control():
    sim = Simulation(short(HEXAGON, 1.0))
    first = sim.step()
    np.testing.assert_array_equal(first.p, sim.setup.p0)
    np.testing.assert_array_equal(first.v, sim.setup.v0)
    second = sim.step()
    # the world moved under the first control: v(dt) - v(0) = u dt (free double integrator)
    np.testing.assert_allclose(second.v - first.v, first.u * sim.setup.dt, atol=1e-9)
    assert second.t == pytest.approx(sim.setup.dt)
    assert second.u.shape == (sim.setup.n,)
    assert second.observation.near.link_d.shape == (len(sim.setup.links),)
    assert second.report.active.shape == (sim.setup.n,)


def test_contacts_arrive_with_the_step_that_saw_them():
    sim = Simulation(load(SWAP_NO_AVOIDANCE).build())
    seen = []
    while not sim.done and not seen:
        seen = list(sim.step().contacts)
    assert seen, "the no-avoidance swap must collide (negative control)"
    assert sim.result().summary["contact_count"] >= 1
    assert seen[0].t <= sim.t


def test_reset_starts_over_bit_for_bit():
    sim = Simulation(short(HEXAGON, 1.0))
    a = [sim.step().p.copy() for _ in range(20)]
    sim.reset()
    b = [sim.step().p.copy() for _ in range(20)]
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


def test_reset_with_a_seed_redraws_a_randomized_scenario():
    sim = Simulation(ROOT / "tests" / "data" / "randomized.yaml")
    p_default = sim.setup.p0.copy()
    sim.reset(seed=sim.setup.seed + 1)
    p_redrawn = sim.setup.p0.copy()
    assert not np.array_equal(p_redrawn, p_default)
    sim.reset()  # keeps the seed it was last given
    np.testing.assert_array_equal(sim.setup.p0, p_redrawn)


def test_stopping_early_is_reported_as_stopped_not_passed():
    sim = Simulation(short(HEXAGON, 1.0))
    for _ in range(10):
        sim.step()
    res = sim.result()
    assert res.status == "stopped" and not res.passed
    assert "stopped at t = 0.1 s" in res.summary["reason"]
    assert res.summary["steps"] == 10


def test_no_step_after_done_and_none_after_close():
    sim = Simulation(short(HEXAGON, 0.05))
    while not sim.done:
        sim.step()
    with pytest.raises(RuntimeError, match="reset"):
        sim.step()
    sim.close()
    with pytest.raises(RuntimeError, match="closed"):
        sim.step()
    assert sim.result().status == "completed"
