"""The reference run: the formation law alone with contacts disabled, and the checks a
draw must pass before it counts (each beside a draw that fails it)."""

from __future__ import annotations

import copy
from typing import Any

import pytest

from sim.benchmark.reference import reference_document, run_reference, scenario_text
from sim.benchmark.suite import episodes, load_suite
from sim.benchmark.validation import validate
from sim.pipeline.simulation import Simulation
from sim.scenario import loads


@pytest.fixture(scope="module")
def swap() -> Any:
    (ep,) = episodes(load_suite(), families=["swap"], tiers=["realistic"],
                     robots=["double_integrator"], quick=True)
    return ep


def _contacts(document: dict[str, Any], contacts: bool) -> int:
    sim = Simulation(loads(scenario_text(document)), contacts=contacts)
    while not sim.done:
        sim.step()
    return sim.result().summary["contact_count"]


def test_the_reference_lets_the_boxes_pass_through_each_other(swap: Any) -> None:
    doc = reference_document(swap)
    assert doc["controller"] == {"kind": "nominal"} and "disturbances" not in doc
    assert doc["gains"]["avoidance"] is False and doc["gains"]["maintenance"] is False
    assert doc["agents"] == swap.document["agents"]
    # the swapped neighbours meet head-on: the law alone collides unless contacts are off
    assert _contacts(doc, contacts=True) > 0
    assert _contacts(doc, contacts=False) == 0
    assert run_reference(swap).settle_time == swap.t_ref


def _verdict(document: dict[str, Any], tolerance: float = 0.05) -> str | None:
    return validate(document, tolerance, 20.0, 0.75).reason


def test_each_check_refuses_the_draw_that_breaks_it(swap: Any) -> None:
    assert _verdict(swap.document) is None
    close = copy.deepcopy(swap.document)
    a, b = close["agents"][0]["pose"], close["agents"][3]["pose"]
    a[2] = 0.0
    b[:3] = [a[0], a[1] + 0.35, 0.0]  # 0.3 m boxes, both axis-aligned: 5 cm apart
    assert "start 0.05 m apart; allowed: more than r_a = 0.1 m" in (_verdict(close) or "")
    near = copy.deepcopy(swap.document)
    x, y, _ = near["agents"][2]["pose"]
    near["obstacles"] = [{"centre": [x, y + 0.15 + 0.05 + 0.25], "size": [0.5, 0.5]}]
    near["agents"][2]["pose"][2] = 0.0  # its top side 5 cm below the obstacle's bottom
    assert "agent 2 starts 0.05 m from obstacle 0" in (_verdict(near) or "")
    assert "initial formation error" in (_verdict(swap.document, tolerance=0.2) or "")
    wide = copy.deepcopy(swap.document)
    wide["gains"]["R_a"] = 1.5  # the hexagon's neighbours end closer than that
    assert "the predicted final formation is not reachable" in (_verdict(wide) or "")
    slow = copy.deepcopy(swap.document)
    slow["gains"]["alpha"] = 6.0  # far above the fastest alpha: the law settles late
    assert "the reference run settles" in (_verdict(slow) or "")
