"""``rectform run --junit``: one testcase per scenario, one failure per failed scenario
listing every broken promise (counts that add up in junitparser, as a CI page counts),
errors for invalid input and diverged runs, valid against the common JUnit schema."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import junitparser
import pytest
import xmlschema

from sim.ci.case import Case
from sim.ci.junit import document, write_junit
from sim.cli import main


@pytest.fixture(scope="module")
def schema(data_dir: Path) -> xmlschema.XMLSchema:
    return xmlschema.XMLSchema(data_dir / "junit.xsd")


def _scenarios(folder: Path, tiny: str, twice: bool = False) -> dict[str, Path]:
    """A passing and a failing scenario in ``folder`` (and, if ``twice``, a scenario that
    breaks two promises and one more that passes)."""
    folder.mkdir(parents=True, exist_ok=True)
    ok = folder / "ok.yaml"
    ok.write_text(tiny.replace("name: tiny", "name: tiny_ok"))
    bad = folder / "broken.yaml"
    bad.write_text(tiny.replace("name: tiny", "name: tiny_broken")
                   .replace("collision_free: true", "contacts_at_least: 1"))
    files = {"ok": ok, "broken": bad}
    if twice:
        files["twice"] = folder / "twice.yaml"
        files["twice"].write_text(
            tiny.replace("name: tiny", "name: tiny_twice")
            .replace("collision_free: true", "contacts_at_least: 1\n  links_lost_at_least: 1"))
        files["ok2"] = folder / "ok2.yaml"
        files["ok2"].write_text(tiny.replace("name: tiny", "name: tiny_ok2"))
    return files



@pytest.fixture(scope="module")
def ran(tmp_path_factory: pytest.TempPathFactory, data_dir: Path) -> dict[str, object]:
    """One ``rectform run --junit`` over a passing and a failing scenario (no video)."""
    tmp = tmp_path_factory.mktemp("junit")
    files = _scenarios(tmp / "gates", (data_dir / "tiny.yaml").read_text(), twice=True)
    junit = tmp / "reports" / "junit.xml"
    code = main(["run", str(tmp / "gates"), "--no-video", "--no-progress",
                 "--out", str(tmp / "out"), "--junit", str(junit)])
    return {"code": code, "junit": junit, "files": files, "tmp": tmp}


def _cases(path: Path) -> dict[str, ET.Element]:
    root = ET.parse(path).getroot()
    return {tc.get("name"): tc for tc in root.iter("testcase")}


def test_one_testcase_per_scenario_failures_where_expectations_failed(ran):
    assert ran["code"] == 1
    cases = _cases(ran["junit"])
    assert set(cases) == {"tiny_ok", "tiny_ok2", "tiny_broken", "tiny_twice"}
    assert {tc.get("classname") for tc in cases.values()} == {"gates"}
    assert cases["tiny_ok"].find("failure") is None and cases["tiny_ok"].find("error") is None
    (failure,) = cases["tiny_broken"].findall("failure")
    assert failure.get("message") == "contacts_at_least: expected 1, observed 0"
    assert "expected: 1" in failure.text and "observed: 0" in failure.text
    root = ET.parse(ran["junit"]).getroot()
    assert (root.get("tests"), root.get("failures"), root.get("errors")) == ("4", "2", "0")


def test_two_broken_promises_are_one_failure_listing_both(ran):
    (failure,) = _cases(ran["junit"])["tiny_twice"].findall("failure")
    assert failure.get("type") == "expectation"
    assert failure.get("message") == (
        "2 promises broken: contacts_at_least: expected 1, observed 0; "
        "links_lost_at_least: expected 1, observed 0")
    assert "expectation contacts_at_least" in failure.text
    assert "expectation links_lost_at_least" in failure.text


def test_the_counts_add_up_in_junitparser(ran, counts_add_up):
    assert counts_add_up(ran["junit"]) == []
    xml = junitparser.JUnitXml.fromfile(str(ran["junit"]))
    passed = [c.name for s in xml for c in s if c.is_passed]
    assert sorted(passed) == ["tiny_ok", "tiny_ok2"]  # 2 of 4, as pytest counts them


def test_the_count_check_fires_on_two_failures_in_one_testcase(ran, tmp_path, counts_add_up):
    # Negative control: the layout that read as 3 failures of 4 scenarios (two of which
    # failed), a second failure element in the testcase of a two-promise scenario.
    text = ran["junit"].read_text()
    start = text.index('<testcase classname="gates" name="tiny_twice"')
    at = text.index("<failure", start)
    two = tmp_path / "two.xml"
    two.write_text(text[:at] + '<failure type="expectation" message="x">x</failure>'
                   + text[at:])
    found = counts_add_up(two)
    assert "testcase tiny_twice has 2 results" in found
    assert any(f.startswith("testsuites says (4, 2, 0), holds (4, 3, 0)") for f in found)


def test_key_metrics_and_paths(ran):
    root = ET.parse(ran["junit"]).getroot()
    suite = next(s for s in root.iter("testsuite") if s.find("testcase").get("name") == "tiny_ok")
    props = {p.get("name"): p.get("value") for p in suite.iter("property")}
    assert {"contacts", "least_clearance", "links_lost", "final_formation_error",
            "wall_time", "peak_speed", "mu3_needed", "mu3_set", "stalls"} <= set(props)
    assert props["contacts"] == "0" and props["links_lost"] == "0"
    assert float(props["peak_speed"]) > 0 and props["stalls"] == "0"
    assert float(props["mu3_needed"]) < float(props["mu3_set"])
    assert float(props["wall_time"]) > 0
    out = suite.find("testcase").find("system-out").text
    summary = ran["tmp"] / "out" / "tiny_ok" / "summary.json"
    assert f"summary: {summary}" in out and f"scenario: {ran['files']['ok']}" in out


def test_valid_against_the_junit_schema(ran, schema):
    schema.validate(ran["junit"])


def test_the_schema_rejects_what_gitlab_and_jenkins_would_not_read(ran, schema, tmp_path):
    # Negative controls: properties inside a testcase, a testsuite without its counts.
    text = ran["junit"].read_text()
    inside = tmp_path / "inside.xml"
    inside.write_text(text.replace("<system-out>", '<properties><property name="a" value="1"'
                                   " /></properties><system-out>", 1))
    assert not schema.is_valid(inside)
    counts = tmp_path / "counts.xml"
    counts.write_text(text.replace(' tests="1"', "", 1))
    assert not schema.is_valid(counts)


def test_invalid_input_is_an_error_testcase(tmp_path, data_dir, schema, capsys):
    files = _scenarios(tmp_path / "gates", (data_dir / "tiny.yaml").read_text())
    bad = tmp_path / "gates" / "typo.yaml"
    bad.write_text(files["ok"].read_text().replace("mu3: 5.0", "mu3: -1"))
    junit = tmp_path / "junit.xml"
    code = main(["run", str(tmp_path / "gates"), "--no-video", "--junit", str(junit)])
    assert code == 2
    assert "gains.mu3" in capsys.readouterr().err
    schema.validate(junit)
    cases = _cases(junit)
    (error,) = cases["typo"].findall("error")
    assert error.get("type") == "invalid" and "gains.mu3" in error.text
    assert f"{bad}:" in error.text  # file:line of the field
    # The valid files were not run: skipped, not passed.
    assert cases["tiny_ok"].find("skipped") is not None
    assert cases["tiny_broken"].find("skipped") is not None


def test_a_diverged_run_is_an_error(ran, schema, tmp_path):
    import json
    summary = json.loads((ran["tmp"] / "out" / "tiny_ok" / "summary.json").read_text())
    summary.update(status="diverged", reason="non-finite state at t = 0.5 s", passed=False)
    case = Case(ran["files"]["ok"], "tiny_ok", summary=summary)
    path = tmp_path / "j.xml"
    write_junit(path, [case])
    schema.validate(path)
    (error,) = document([case]).iter("error")
    assert error.get("type") == "diverged"
    assert error.get("message") == "run diverged: non-finite state at t = 0.5 s"
    assert not list(document([case]).iter("failure"))


def test_unwritable_junit_file_is_reported_not_a_traceback(tmp_path, data_dir, capsys):
    tiny = tmp_path / "tiny.yaml"
    tiny.write_text((data_dir / "tiny.yaml").read_text())
    (tmp_path / "dir.xml").mkdir()
    code = main(["run", str(tiny), "--no-video", "--junit", str(tmp_path / "dir.xml")])
    assert code == 2
    assert "cannot write the JUnit file" in capsys.readouterr().err


def test_ctrl_c_keeps_what_ran_in_the_junit_file(tmp_path, data_dir, schema, monkeypatch):
    import sim.pipeline.runner
    real = sim.pipeline.runner.simulate

    def interrupted(*args, **kwargs):
        # What the runner raises on Ctrl-C: the partial result as the exception's argument.
        res, _ = real(*args, **kwargs)
        res.summary.update(status="interrupted", reason="interrupted by the user (Ctrl-C)",
                           passed=False)
        raise KeyboardInterrupt(res)

    monkeypatch.setattr(sim.pipeline.runner, "simulate", interrupted)
    _scenarios(tmp_path / "gates", (data_dir / "tiny.yaml").read_text())
    junit = tmp_path / "junit.xml"
    assert main(["run", str(tmp_path / "gates"), "--no-video", "--junit", str(junit)]) == 130
    schema.validate(junit)
    cases = _cases(junit)  # broken.yaml runs first (sorted), ok.yaml never starts
    assert cases["tiny_broken"].find("error").get("type") == "interrupted"
    assert cases["tiny_ok"].find("skipped").get("message") == "not run: interrupted (Ctrl-C)"


def test_a_crashed_run_still_writes_the_junit_file(tmp_path, data_dir, monkeypatch, schema):
    # The run raises (a bug): the JUnit file holds an error case with the traceback, the
    # files after it are skipped, and the exception still reaches the caller.
    import sim.pipeline.runner

    files = _scenarios(tmp_path / "gates", (data_dir / "tiny.yaml").read_text())

    def boom(*args, **kwargs):
        raise RuntimeError("injected crash")

    monkeypatch.setattr(sim.pipeline.runner, "simulate", boom)
    junit = tmp_path / "junit.xml"
    with pytest.raises(RuntimeError, match="injected crash"):
        main(["run", str(files["broken"]), str(files["ok"]), "--no-video", "--no-progress",
              "--junit", str(junit)])
    schema.validate(str(junit))
    cases = _cases(junit)
    error = cases["tiny_broken"].find("error")
    assert error.get("type") == "crash"
    assert error.get("message") == "the run crashed: RuntimeError: injected crash"
    assert "Traceback" in error.text and "boom" in error.text
    assert cases["tiny_ok"].find("skipped").get("message") == (
        "not run: the run of tiny_broken crashed")
