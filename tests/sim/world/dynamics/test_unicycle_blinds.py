"""scenarios/unicycle_blinds_contact.yaml fails the way only a turning robot fails: its
``turning_contact`` certificate discriminates (``rectform run --controls``: on the perturbed
starts the unicycles' turn strikes a neighbour, while double integrators with the same
speed limit slide apart untouched), and the contact shows as lateral slip in summary.json."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from sim.certificates.runs import certify, claimed, controls
from sim.certificates.verdict import TURNING_CONTACT
from sim.pipeline.runner import run
from sim.scenario import ScenarioWarning, load

FILE = Path(__file__).resolve().parents[4] / "scenarios" / "unicycle_blinds_contact.yaml"


def test_a_unicycle_fleet_expecting_a_contact_claims_the_turning_contact() -> None:
    sc = load(FILE)
    assert claimed(sc) == [TURNING_CONTACT]
    (control,) = controls(sc, TURNING_CONTACT)
    assert control.dynamics == {"model": "double_integrator",
                                "max_speed": pytest.approx(0.6, rel=1e-12)}  # 12 x 0.05
    # negative control: the same expectation on double integrators claims nothing
    assert claimed(sc.with_dynamics({"model": "double_integrator"})) == []


@pytest.mark.slow
def test_the_turn_causes_the_contact_and_sliding_boxes_have_none() -> None:
    sc = load(FILE)
    found = certify(FILE.read_text(encoding="utf-8"), str(FILE), sc, workers=1)
    cert = found["certificates"][TURNING_CONTACT]
    assert cert["scenario"]["held"] == cert["scenario"]["runs"]  # every turn strikes
    assert cert["controls"][0]["broke"] == cert["controls"][0]["runs"]  # no slide does
    assert cert["discriminates"]


@pytest.mark.slow
def test_the_contact_pushes_a_box_sideways_and_the_slip_is_recorded() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScenarioWarning)
        summary = run(load(FILE).build()).summary
    assert summary["contact_count"] >= 1
    assert summary["dynamics"]["max_lateral_slip"] > 1e-3  # m/s, from the contact's impulse
