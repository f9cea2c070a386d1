"""The CBF filter on the shipped scenarios: every one that promises no contact under the
paper's law gets none under the filter either (full-length runs)."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.ci.pytest_plugin import full_run_in_ci
from sim.pipeline.runner import run
from sim.scenario import load

SCENARIOS = sorted((Path(__file__).resolve().parents[3] / "scenarios").glob("*.yaml"))
COLLISION_FREE = [f for f in SCENARIOS if full_run_in_ci(f) and load(f).expect.collision_free]


def test_the_list_is_the_shipped_collision_free_scenarios():
    names = {f.stem for f in COLLISION_FREE}
    assert {"theorem1_swap", "theorem1_obstacles", "swarm_100"} <= names
    assert "theorem1_swap_no_avoidance" not in names  # it promises a contact


@pytest.mark.slow
@pytest.mark.parametrize("path", COLLISION_FREE, ids=lambda f: f.stem)
def test_cbf_keeps_every_shipped_collision_free_scenario_collision_free(path):
    summary = run(load(path).with_controller("cbf").build()).summary
    assert summary["controller"]["kind"] == "cbf"
    assert summary["status"] == "completed", summary["reason"]
    assert summary["collision_free"], summary["contacts"][:3]
