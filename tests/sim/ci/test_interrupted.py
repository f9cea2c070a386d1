"""A run stopped by Ctrl-C judges none of its expectations: the summary, the JUnit file,
the report and the GitHub step summary all say "not judged: interrupted at t = ...", and
show what was measured until then as partial."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import sim.pipeline.simulation as simulation
from sim.cli import main

#: The control step at which Ctrl-C arrives (tiny's dt is 0.01 s).
STOP = 40


def _run(tmp: Path, tiny: Path, stop: int | None) -> dict[str, object]:
    """``rectform run tiny`` with every CI output, stopped at step ``stop`` (if given)."""
    with pytest.MonkeyPatch.context() as mp:
        if stop is not None:
            real = simulation.Simulation.step

            def step(self: simulation.Simulation):  # Ctrl-C between two steps
                if self._k == stop:
                    raise KeyboardInterrupt
                return real(self)

            mp.setattr(simulation.Simulation, "step", step)
        summary_md = tmp / "step_summary.md"
        mp.setenv("GITHUB_STEP_SUMMARY", str(summary_md))
        code = main(["run", str(tiny), "--no-video", "--no-progress", "--out",
                     str(tmp / "out"), "--junit", str(tmp / "junit.xml"), "--report"])
    return {"code": code, "junit": tmp / "junit.xml", "md": summary_md.read_text(),
            "summary": json.loads((tmp / "out" / "tiny" / "summary.json").read_text()),
            "page": (tmp / "out" / "index.html").read_text()}


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory, data_dir: Path) -> dict[str, dict]:
    """tiny interrupted at step STOP, and (the negative control) run to its end."""
    return {name: _run(tmp_path_factory.mktemp(name), data_dir / "tiny.yaml", stop)
            for name, stop in (("cut", STOP), ("whole", None))}


def test_the_summary_judges_no_expectation_of_an_interrupted_run(runs):
    cut = runs["cut"]
    assert cut["code"] == 130
    s = cut["summary"]
    assert s["status"] == "interrupted" and s["passed"] is False
    until = s["measured_until"]
    assert 0.3 < until < 0.45
    note = f"interrupted at t = {until:.4g} s"
    assert [(e["name"], e["passed"], e["not_judged"]) for e in s["expectations"]] == [
        ("collision_free", None, note), ("formation_error_below", None, note)]
    # what was measured so far: no contact, hence collision-free so far
    assert s["contact_count"] == 0 and s["expectations"][0]["observed"] is True
    whole = runs["whole"]["summary"]
    assert whole["passed"] is True and "measured_until" not in whole
    assert all(e["passed"] is True and "not_judged" not in e for e in whole["expectations"])


def test_junit_says_not_judged_and_no_failure(runs, counts_add_up):
    import xml.etree.ElementTree as ET

    for name in runs:
        assert counts_add_up(runs[name]["junit"]) == []
    root = ET.parse(runs["cut"]["junit"]).getroot()
    case = root.find("testsuite/testcase")
    assert case.find("failure") is None
    error = case.find("error")
    assert error.get("type") == "interrupted"
    until = runs["cut"]["summary"]["measured_until"]
    assert (f"expectation collision_free not judged: interrupted at t = {until:.4g} s "
            "(expected true, observed true so far)") in error.text
    props = {p.get("name"): p.get("value") for p in root.iter("property")}
    assert props["status"] == "interrupted" and float(props["measured_until"]) == until
    whole = ET.parse(runs["whole"]["junit"]).getroot()
    assert whole.find("testsuite/testcase/error") is None
    assert "measured_until" not in {p.get("name") for p in whole.iter("property")}


def test_the_report_shows_partial_figures_and_unjudged_expectations(runs):
    page = runs["cut"]["page"]
    assert "every figure below is partial and no expectation is judged" in page
    assert page.count('<tr class="unjudged">') == 2
    assert "not judged: interrupted at t = " in page and ">FAIL<" not in page
    assert "observed so far" in page
    whole = runs["whole"]["page"]
    assert "not judged:" not in whole and "every figure below is partial" not in whole
    assert whole.count('<tr class="pass">') >= 2


def test_the_step_summary_says_not_judged(runs):
    md = runs["cut"]["md"]
    assert "not judged: interrupted at t = " in md and "failed" not in md
    assert "INTERRUPTED at " in md  # the table's status cell: measured up to then
    assert "not judged:" not in runs["whole"]["md"]
