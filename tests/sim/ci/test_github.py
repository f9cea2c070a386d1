"""On GitHub Actions: ``::error`` annotations on the scenario file's line, and the step
summary table; neither anywhere else."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.ci.github import error_command
from sim.cli import main


def _line_of(path: Path, text: str) -> int:
    return next(k for k, line in enumerate(path.read_text().splitlines(), 1) if text in line)


@pytest.fixture
def gates(tmp_path: Path, data_dir: Path) -> Path:
    """A repository with a passing and a failing scenario under ``gates/``."""
    tiny = (data_dir / "tiny.yaml").read_text()
    (tmp_path / "gates").mkdir()
    (tmp_path / "gates" / "ok.yaml").write_text(tiny.replace("name: tiny", "name: tiny_ok"))
    (tmp_path / "gates" / "broken.yaml").write_text(
        tiny.replace("name: tiny", "name: tiny_broken")
        .replace("collision_free: true", "contacts_at_least: 1"))
    return tmp_path


@pytest.fixture
def actions(gates: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """GitHub Actions' environment, the checkout being ``gates``; returns the summary file."""
    summary = gates / "step_summary.md"
    summary.write_text("earlier step\n")
    monkeypatch.setenv("GITHUB_ACTIONS", "true")
    monkeypatch.setenv("GITHUB_WORKSPACE", str(gates))
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    monkeypatch.chdir(gates)
    return summary


def test_invalid_input_is_annotated_on_its_line(gates, actions, capsys):
    bad = gates / "gates" / "typo.yaml"
    bad.write_text((gates / "gates" / "ok.yaml").read_text().replace("mu3: 5.0", "mu3: -1"))
    assert main(["run", "gates", "--no-video"]) == 2
    out = capsys.readouterr().out
    line = _line_of(bad, "mu3: -1")
    (ann,) = [x for x in out.splitlines() if x.startswith("::error")]
    assert ann.startswith(f"::error file=gates/typo.yaml,line={line},title=invalid scenario::")
    assert "gains.mu3: got -1" in ann
    text = actions.read_text()
    assert text.startswith("earlier step\n")  # appended, not replaced
    assert "| typo | ❌ invalid |" in text and "gains.mu3" in text


def test_failed_expectations_annotated_and_summarised(gates, actions, capsys):
    assert main(["run", "gates", "--no-video", "--no-progress"]) == 1
    out = capsys.readouterr().out
    broken = gates / "gates" / "broken.yaml"
    (ann,) = [x for x in out.splitlines() if x.startswith("::error")]
    line = _line_of(broken, "contacts_at_least")
    assert ann.startswith(f"::error file=gates/broken.yaml,line={line},")
    assert ann.endswith("::tiny_broken: expectation contacts_at_least failed: expected 1, "
                        "observed 0")
    text = actions.read_text()
    assert "### rectform: 1 of 2 scenarios passed" in text
    rows = [x for x in text.splitlines() if x.startswith("| tiny_")]
    assert len(rows) == 2
    assert any(r.startswith("| tiny_ok | ✅ passed |") for r in rows)
    assert any(r.startswith("| tiny_broken | ❌ failed |") for r in rows)
    assert "- expectation contacts_at_least failed: expected 1, observed 0" in text


def test_nothing_for_github_outside_github(gates, monkeypatch, capsys):
    for var in ("GITHUB_ACTIONS", "GITHUB_STEP_SUMMARY", "GITHUB_WORKSPACE"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.chdir(gates)
    assert main(["run", "gates", "--no-video", "--no-progress"]) == 1
    assert "::error" not in capsys.readouterr().out
    assert not (gates / "step_summary.md").exists()


def test_workflow_command_encoding():
    cmd = error_command("100% sure\nsecond line", "a,b:c.yaml", 7, "t: x", env={})
    assert cmd == "::error file=a%2Cb%3Ac.yaml,line=7,title=t%3A x::100%25 sure%0Asecond line"
    assert error_command("plain", env={}) == "::error::plain"
