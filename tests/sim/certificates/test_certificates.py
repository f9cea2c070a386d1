"""``rectform run --controls``: each claimed certificate against its negative controls, in
the table, summary.json, JUnit and the HTML report."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from sim.certificates.runs import certify, claimed, controls
from sim.certificates.verdict import BREAKS, RUNS, problems
from sim.cli import main
from sim.scenario import load, loads
from tools.certificate_record import RECORD, check_record

ROOT = Path(__file__).resolve().parents[3]


def test_each_certificate_gets_the_control_that_switches_its_term_off(data_dir):
    swap = load(data_dir / "compare_swap.yaml")
    assert claimed(swap) == ["collision_free", "connectivity_maintained"]
    assert [c.label for c in controls(swap, "collision_free")] == ["gains.avoidance: false"]
    assert [(c.label, c.breaks) for c in controls(swap, "connectivity_maintained")] == [
        ("gains.maintenance: false", "link_lost")]
    obstacles = load(ROOT / "scenarios" / "theorem1_obstacles.yaml")
    assert [(c.label, c.gains, c.breaks) for c in controls(obstacles, "collision_free")] == [
        ("gains.avoidance: false", {"avoidance": False}, "contact"),
        ("gains.obstacle_avoidance: false", {"obstacle_avoidance": False},
         "obstacle_contact")]
    cbf = swap.with_controller("cbf")
    assert [(c.label, c.kind) for c in controls(cbf, "collision_free")] == [
        ("controller.kind: nominal", "nominal")]
    assert controls(swap.with_controller("nominal"), "collision_free") == []
    negative = loads((data_dir / "compare_swap.yaml").read_text().replace(
        "collision_free: true", "contacts_at_least: 1"), "x.yaml")
    assert claimed(negative) == ["connectivity_maintained"]  # only true claims certify


def test_a_certificate_without_a_control_or_a_breaking_control_does_not_discriminate():
    certs = {
        "collision_free": {"discriminates": False, "scenario": {"held": RUNS, "runs": RUNS},
                           "controls": []},
        "connectivity_maintained": {
            "discriminates": False, "scenario": {"held": RUNS - 1, "runs": RUNS},
            "controls": [{"control": "gains.maintenance: false", "broke": BREAKS - 1,
                          "runs": RUNS, "discriminates": False}]},
    }
    assert problems(certs) == [
        "certificate collision_free does not discriminate: no control: this controller "
        "has no term to switch off",
        "certificate connectivity_maintained does not discriminate: the scenario itself "
        f"kept it in only {RUNS - 1} of {RUNS} perturbed starts; with "
        f"gains.maintenance: false it still held in {RUNS - BREAKS + 1} of {RUNS} (a "
        f"control must break it in {BREAKS})"]
    certs["collision_free"]["discriminates"] = True
    assert len(problems(certs)) == 1


@pytest.mark.slow
def test_controls_report_in_every_output(tmp_path, data_dir, capsys):
    # compare_swap (2 s): without avoidance agents 0 and 1 touch at 1.35 s, so
    # collision_free discriminates; no link comes near R_m in 2 s, so
    # connectivity_maintained does not, and the run fails.
    junit = tmp_path / "junit.xml"
    code = main(["run", str(data_dir / "compare_swap.yaml"), "--no-video", "--no-progress",
                 "--controls", "--workers", "2", "--out", str(tmp_path / "out"),
                 "--junit", str(junit), "--report"])
    out = capsys.readouterr().out
    assert code == 1
    assert ("compare_swap: certificate collision_free discriminates (scenario kept it 5/5; "
            "gains.avoidance: false broke it 4/5)") in out
    assert ("compare_swap: certificate connectivity_maintained does not discriminate "
            "(scenario kept it 5/5; gains.maintenance: false broke it 0/5)") in out
    summary = json.loads((tmp_path / "out" / "compare_swap" / "summary.json").read_text())
    free = summary["certificates"]["collision_free"]
    assert free["discriminates"] is True and free["control"] == "gains.avoidance: false"
    assert summary["certificates"]["connectivity_maintained"]["discriminates"] is False
    assert summary["passed"] is False and len(summary["controls"]["seeds"]) == RUNS
    assert all(e["passed"] for e in summary["expectations"])  # the run itself held
    suite = ET.parse(junit).getroot().find("testsuite")
    props = {p.get("name"): p.get("value") for p in suite.iter("property")}
    assert props["certificate.collision_free"].startswith("discriminates (")
    (failure,) = suite.iter("failure")
    assert failure.get("type") == "certificate"
    assert failure.get("message").startswith(
        "certificate connectivity_maintained does not discriminate")
    page = (tmp_path / "out" / "index.html").read_text()
    assert "scenario kept it" in page and "gains.avoidance: false: broke it 4/5" in page


def _shipped() -> list[Path]:
    return sorted((ROOT / "scenarios").glob("*.yaml"))


def test_every_certificate_a_shipped_scenario_claims_discriminates():
    # The record is regenerated by `python -m tools.certificate_record`; a scenario edited
    # since, or a claim that does not discriminate, fails here.
    record = json.loads(RECORD.read_text())
    assert check_record(record, _shipped()) == []
    assert sum(len(e["certificates"]) for e in record["scenarios"].values()) >= 6


def test_the_record_check_fires_on_a_claim_that_does_not_discriminate(tmp_path):
    # Negative controls: a claim the record lacks, a changed file, a failed control.
    record = json.loads(RECORD.read_text())
    swap = ROOT / "scenarios" / "theorem1_swap.yaml"
    claims_more = tmp_path / "theorem1_swap.yaml"
    claims_more.write_text(swap.read_text().replace(
        "  collision_free: true", "  collision_free: true\n  connectivity_maintained: true"))
    found = check_record(record, [claims_more])
    assert any("changed since the record" in f for f in found)
    assert any("claims ['collision_free', 'connectivity_maintained']" in f for f in found)
    broken = json.loads(RECORD.read_text())
    cert = broken["scenarios"]["theorem1_swap"]["certificates"]["collision_free"]
    cert["discriminates"] = False
    cert["controls"][0].update(broke=BREAKS - 1, discriminates=False)
    assert check_record(broken, [swap]) == [
        "theorem1_swap: certificate collision_free does not discriminate: with "
        f"gains.avoidance: false it still held in {RUNS - BREAKS + 1} of {RUNS} (a control "
        f"must break it in {BREAKS})"]


@pytest.mark.slow
def test_the_record_replays():
    # theorem1_swap, the cheapest shipped scenario with a certificate (15 runs of 30 s):
    # the same seeds give the recorded outcome exactly.
    path = ROOT / "scenarios" / "theorem1_swap.yaml"
    found = certify(path.read_text(), str(path), load(path), workers=2)
    record = json.loads(RECORD.read_text())
    assert found["certificates"] == record["scenarios"]["theorem1_swap"]["certificates"]
