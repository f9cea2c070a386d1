"""The pytest plugin, through pytest's own pytester: scenario files with an ``expect:`` block
are tests that pass, fail with the broken expectation, select with ``-k``, stop with ``-x``,
run per seed, report to ``--junitxml`` and run under pytest-xdist; a bad file is a collection
error naming the field."""

from __future__ import annotations

import importlib.util
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib.figure
import pytest
import xmlschema

import sim.pipeline.runner
import sim.sweep
from sim.video import canvas

pytest_plugins = ["pytester"]
# pytester's in-process runs forget the modules first imported during them, and numpy cannot
# be imported twice in one process: what the runs import is imported here first (pygame too:
# a pygame forgotten after a run is not the one the renderer holds, and later tests that
# patch pygame.draw would patch another module).
PRELOADED = (matplotlib.figure, sim.pipeline.runner, sim.sweep, canvas.pygame())

BROKEN = "expectation contacts_at_least failed: expected 1, observed 0"


@pytest.fixture
def gates(pytester: pytest.Pytester, data_dir: Path) -> pytest.Pytester:
    """A project with a passing and a failing scenario (videos, if asked for, at 160x112)."""
    tiny = (data_dir / "tiny.yaml").read_text() + "video: {size: [160, 112], fps: 10}\n"
    pytester.makefile(".yaml", ok=tiny.replace("name: tiny", "name: tiny_ok"),
                      broken=tiny.replace("name: tiny", "name: tiny_broken")
                      .replace("collision_free: true", "contacts_at_least: 1"))
    pytester.makefile(".yml", settings="# not a scenario: no expect block\nretries: 3\n")
    return pytester


def test_pass_and_fail_with_the_expectation(gates, data_dir):
    result = gates.runpytest("-p", "no:cacheprovider", "--junitxml", "junit.xml")
    result.assert_outcomes(passed=1, failed=1)  # and no error: settings.yml is no test
    result.stdout.fnmatch_lines([f"*{BROKEN}*", "*replay: rectform run broken.yaml --seed 3*",
                                 "FAILED broken.yaml::tiny_broken - expectation contacts_at_*"])
    # --junitxml: valid against the common schema, the failure on the failing scenario only.
    xmlschema.XMLSchema(data_dir / "junit.xsd").validate(gates.path / "junit.xml")
    cases = {tc.get("name"): tc for tc in ET.parse(gates.path / "junit.xml").iter("testcase")}
    assert set(cases) == {"tiny_ok", "tiny_broken"}
    assert cases["tiny_broken"].find("failure").get("message").startswith(BROKEN)
    assert cases["tiny_ok"].find("failure") is None


def test_k_selects_by_scenario_name_and_no_video_by_default(gates):
    result = gates.runpytest("-p", "no:cacheprovider", "-k", "tiny_ok")
    result.assert_outcomes(passed=1, deselected=1)
    assert not list(gates.path.rglob("*.mp4"))


def test_x_stops_at_the_first_failure(gates):
    (gates.path / "ok.yaml").write_text((gates.path / "broken.yaml").read_text()
                                        .replace("name: tiny_broken", "name: tiny_also"))
    result = gates.runpytest("-p", "no:cacheprovider", "-x")
    result.assert_outcomes(failed=1)


def test_a_bad_file_is_a_collection_error_naming_the_field(gates):
    bad = gates.path / "typo.yaml"
    bad.write_text((gates.path / "ok.yaml").read_text().replace("mu3: 5.0", "mu3: -1"))
    line = next(k for k, x in enumerate(bad.read_text().splitlines(), 1) if "mu3" in x)
    result = gates.runpytest("-p", "no:cacheprovider")
    result.assert_outcomes(errors=1)
    result.stdout.fnmatch_lines(["*ERROR collecting typo.yaml*",
                                 f"*typo.yaml:{line}: gains.mu3: got -1*"])
    assert "Traceback" not in result.stdout.str()


def test_seeds_listed_or_counted(gates):
    from sim.sweep import run_seed
    listed = gates.runpytest("-p", "no:cacheprovider", "--collect-only", "-q",
                             "--rectform-seeds", "0,1", "-k", "tiny_ok")
    listed.stdout.fnmatch_lines(["ok.yaml::tiny_ok[[]seed=0[]]", "ok.yaml::tiny_ok[[]seed=1[]]"])
    counted = gates.runpytest("-p", "no:cacheprovider", "--collect-only", "-q",
                              "--rectform-seeds", "2", "-k", "tiny_ok")
    counted.stdout.fnmatch_lines([f"ok.yaml::tiny_ok[[]seed={run_seed(3, k)}[]]"
                                  for k in range(2)])
    bad = gates.runpytest("-p", "no:cacheprovider", "--rectform-seeds", "one")
    assert bad.ret == pytest.ExitCode.USAGE_ERROR
    bad.stderr.fnmatch_lines(["*--rectform-seeds: got 'one'; allowed: *"])


def test_video_and_results_on_request(gates):
    result = gates.runpytest("-p", "no:cacheprovider", "-k", "tiny_ok",
                             "--rectform-video", "videos", "--rectform-out", "out")
    result.assert_outcomes(passed=1, deselected=1)
    assert (gates.path / "videos" / "tiny_ok.mp4").is_file()
    assert (gates.path / "videos" / "tiny_ok.poster.png").is_file()
    assert (gates.path / "out" / "tiny_ok" / "summary.json").is_file()
    assert not (gates.path / "videos" / "tiny_broken.mp4").exists()


def test_github_summary_and_annotations(gates, monkeypatch):
    summary = gates.path / "summary.md"
    monkeypatch.setenv("GITHUB_ACTIONS", "true")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    monkeypatch.setenv("GITHUB_WORKSPACE", str(gates.path))
    result = gates.runpytest("-p", "no:cacheprovider")
    result.stdout.fnmatch_lines([f"::error file=broken.yaml,line=*::tiny_broken: {BROKEN}"])
    text = summary.read_text()
    assert "| tiny_ok | ✅ passed |" in text and "| tiny_broken | ❌ failed |" in text


@pytest.mark.skipif(importlib.util.find_spec("xdist") is None,
                    reason="pytest-xdist is not installed")
def test_runs_under_xdist(gates, monkeypatch):
    # The workers run the scenarios; the controller writes the step summary from their reports.
    summary = gates.path / "summary.md"
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    result = gates.runpytest_subprocess("-p", "no:cacheprovider", "-n", "2")
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines([f"*{BROKEN}*"])
    text = summary.read_text()
    assert "| tiny_ok | ✅ passed |" in text and "| tiny_broken | ❌ failed |" in text


def test_a_scenario_marked_no_full_run_is_built_and_skipped(gates):
    marked = "# rectform: no-full-run-in-ci\n" + (gates.path / "ok.yaml").read_text()
    gates.makefile(".yaml", long=marked.replace("name: tiny_ok", "name: tiny_long"))
    result = gates.runpytest("-p", "no:cacheprovider", "-rs", "-k", "tiny_ok or tiny_long")
    result.assert_outcomes(passed=1, skipped=1, deselected=1)
    result.stdout.fnmatch_lines(["*no-full-run-in-ci*--rectform-full-runs*"])
    ran = gates.runpytest("-p", "no:cacheprovider", "--rectform-full-runs", "-k", "tiny_long")
    ran.assert_outcomes(passed=1, deselected=2)
