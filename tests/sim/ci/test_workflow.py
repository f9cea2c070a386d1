"""The shipped GitHub workflow and the documented CI snippet: valid YAML, and commands that
rectform's own parser accepts (so the docs cannot drift from the flags)."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
import yaml

from sim.cli import parser


def _snippet(text: str) -> list[dict]:
    """The first ```yaml block of a Markdown text."""
    block = re.search(r"```yaml\n(.*?)```", text, re.DOTALL)
    assert block, "no yaml block"
    return yaml.safe_load(block.group(1))


def test_workflow_runs_ci_on_both_pythons_and_keeps_the_outputs(root: Path):
    wf = yaml.safe_load((root / ".github" / "workflows" / "ci.yml").read_text())
    job = wf["jobs"]["test"]
    assert job["strategy"]["matrix"]["python"] == ["3.11", "3.12"]
    runs = [s.get("run", "") for s in job["steps"]]
    assert any(".ci/run" in r for r in runs)
    (upload,) = [s for s in job["steps"] if str(s.get("uses", "")).startswith(
        "actions/upload-artifact")]
    assert set(upload["with"]["path"].split()) == {"videos/", "out/"}
    assert upload["if"] == "${{ !cancelled() }}"  # kept when a scenario fails too


@pytest.mark.parametrize("doc", ["README.md", "docs/ci.md"])
def test_documented_snippet_is_five_steps_rectform_accepts(root: Path, doc: str):
    steps = _snippet((root / doc).read_text())
    assert len(steps) <= 5
    (cmd,) = [s["run"] for s in steps if str(s.get("run", "")).startswith("rectform ")]
    args = parser().parse_args(shlex.split(cmd)[1:])
    assert args.junit and args.report and args.out
    # The videos sit inside the uploaded folder, so the report's links work from the artifact.
    (upload,) = [s for s in steps if str(s.get("uses", "")).startswith("actions/upload")]
    assert Path(args.video_dir).is_relative_to(upload["with"]["path"])
