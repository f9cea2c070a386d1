"""An episode's metrics from a real run: success needs formed, no contact and no lost link;
the healthy agents alone count; a run that gave nothing is an error with its reason."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from sim.benchmark.metrics import METRIC_KEYS, episode_metrics, error_metrics, solver_failures
from sim.pipeline.runner import run
from sim.record.results import Result
from sim.scenario import load

SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"


@pytest.fixture(scope="module")
def swap() -> Result:
    """theorem1_swap: six boxes form without touching."""
    return run(load(SCENARIOS / "theorem1_swap.yaml").build())


@pytest.fixture(scope="module")
def crash() -> Result:
    """Its negative control without avoidance: agents 0 and 1 touch at t = 1.35 s."""
    return run(load(SCENARIOS / "theorem1_swap_no_avoidance.yaml").build())


def _metrics(res: Result, **kw: Any) -> dict[str, Any]:
    return episode_metrics(res.summary, res.trajectory, **{"tolerance": 0.05,
                                                            "time_limit": 30.0, **kw})


def test_a_run_that_forms_without_contact_succeeds(swap: Result) -> None:
    m = _metrics(swap)
    assert list(m) == list(METRIC_KEYS)
    assert m["success"] is True and m["formed"] is True and m["contacts"] == 0
    assert m["time_to_form"] == swap.summary["formation"]["settle_time"]
    assert m["final_error"] < 0.05 and m["first_contact_cause"] is None
    assert m["path_ratio"] >= 1.0 and m["max_jerk"] > 0 and m["control_effort"] > 0
    assert m["solver_failures"] == 0


def test_the_time_limit_and_the_tolerance_decide_formed(swap: Result) -> None:
    settle = swap.summary["formation"]["settle_time"]
    late = _metrics(swap, time_limit=settle - 1.0)
    assert late["formed"] is False and late["success"] is False
    assert _metrics(swap, tolerance=1e-9)["time_to_form"] is None


def test_judging_after_a_time_never_forms_earlier_than_it(swap: Result) -> None:
    m = _metrics(swap, judge_after=20.0)
    assert m["time_to_form"] == pytest.approx(20.0, abs=0.05)


def test_a_contact_fails_the_episode_and_names_its_cause(crash: Result) -> None:
    m = _metrics(crash)
    assert m["contacts"] >= 1 and m["success"] is False
    assert m["first_contact_cause"] == "avoidance_off"


def test_a_contact_between_unhealthy_agents_does_not_count(crash: Result) -> None:
    pairs = {(int(i), int(j)) for i, j in zip(crash.trajectory["contact_i"],
                                              crash.trajectory["contact_j"], strict=True)}
    touched = {a for p in pairs for a in p}
    healthy = [k for k in range(6) if k not in touched]
    m = _metrics(crash, healthy=healthy)
    assert m["contacts"] == 0 and m["first_contact_cause"] is None
    # the formation error is then that of the healthy agents alone
    assert m["final_error"] != _metrics(crash)["final_error"]


def test_solver_failures_count_qp_solves_without_an_optimal_point() -> None:
    counts = {"qp_infeasible": 2, "qp_cycle": 1, "qp_solved": 90, "qp_active": 40,
              "qp_filtered": 7, "qp_braked": 2, "avoid_violations": 3}
    assert solver_failures(counts) == 3
    assert solver_failures({}) == 0


def test_an_error_episode_fails_with_its_reason_and_no_measure() -> None:
    m = error_metrics("error", "ValueError: boom", 0.5)
    assert list(m) == list(METRIC_KEYS)
    assert m["success"] is False and m["reason"] == "ValueError: boom"
    assert m["contacts"] is None and m["time_to_form"] is None
