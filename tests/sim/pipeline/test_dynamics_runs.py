"""Runs with a ``dynamics:`` block: a unicycle fleet is deterministic, disturbances act on
it, summary.json says what its wheels did; the double integrator's ``max_speed`` holds the
speed and is counted when it acts."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from sim.pipeline.runner import run
from sim.record.results import Result
from sim.scenario import ScenarioWarning, loads

HEXAGON = Path(__file__).resolve().parents[2] / "data" / "hexagon.yaml"
UNICYCLE = {"model": "unicycle", "projection": 0.15, "wheel_radius": 0.05, "wheel_base": 0.3,
            "max_wheel_speed": 12.0}


def _run(dynamics: object = None, duration: float = 3.0, **extra: object) -> Result:
    doc = yaml.safe_load(HEXAGON.read_text())
    doc["timing"]["duration"] = duration
    doc.pop("expect", None)
    if dynamics is not None:
        doc["dynamics"] = dynamics
    doc.update(extra)
    with warnings.catch_warnings():  # the hexagon settles in longer than these runs
        warnings.simplefilter("ignore", ScenarioWarning)
        return run(loads(yaml.safe_dump(doc)).build())


def test_unicycle_runs_are_deterministic_and_report_their_wheels() -> None:
    first, again = _run(UNICYCLE), _run(UNICYCLE)
    assert first.summary["trajectory_sha256"] == again.summary["trajectory_sha256"]
    block = first.summary["dynamics"]
    assert block["model"] == "unicycle"
    assert block["max_lateral_slip"] < 1e-9  # no contact in these three seconds
    assert block["max_wheel_speed_reached"] <= 12.0 * (1 + 1e-12)
    omega = first.trajectory["omega"]
    assert omega.shape == first.trajectory["phi"].shape and np.abs(omega).max() > 0.1
    plain = _run()
    assert "dynamics" not in plain.summary and "omega" not in plain.trajectory
    assert plain.summary["trajectory_sha256"] != first.summary["trajectory_sha256"]


def test_a_tight_wheel_limit_saturates_and_is_counted() -> None:
    tight = _run({**UNICYCLE, "max_wheel_speed": 2.0})
    block = tight.summary["dynamics"]
    assert block["wheel_saturated"]["agent_substeps"] > 0
    assert block["max_wheel_speed_reached"] <= 2.0 * (1 + 1e-12)


@pytest.mark.parametrize("disturbance", [
    {"actuation": {"noise": 0.5}},
    {"actuation": {"max_accel": 0.2}},
    {"sensing": {"heading_noise": 0.2}},
])
def test_disturbances_act_on_the_unicycle(disturbance: dict[str, object]) -> None:
    calm = _run(UNICYCLE, duration=1.0)
    shaken = _run(UNICYCLE, duration=1.0, disturbances=disturbance)
    assert shaken.summary["trajectory_sha256"] != calm.summary["trajectory_sha256"]
    assert shaken.summary["dynamics"]["max_lateral_slip"] < 1e-9


def test_double_integrator_speed_limit_holds_and_is_counted() -> None:
    free = _run(duration=2.0)
    assert np.abs(free.trajectory["v"]).max() > 0.5  # negative control: faster unlimited
    capped = _run({"model": "double_integrator", "max_speed": 0.5}, duration=2.0)
    assert np.abs(capped.trajectory["v"]).max() <= 0.5 * (1 + 1e-9)
    limited = capped.summary["dynamics"]["speed_limited"]
    assert limited["steps"] > 0 and limited["agent_steps"] >= limited["steps"]
