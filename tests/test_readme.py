"""The README is a front page that stays true: its Python example runs, every shipped
scenario has a results row and a video, and every document it links exists (the scenario
field reference lives in docs/scenarios.md: tests/tools/test_schema_doc.py)."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_every_scenario_has_a_results_row_and_a_video():
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        assert f"| {path.stem} |" in README, path.stem
        assert (ROOT / "videos" / f"{path.stem}.mp4").exists(), path.stem


#: Largest committed MP4: the repository stays cheap to clone (a scenario's ``video.quality``
#: is the lever).
MP4_BYTES = 3_000_000


def test_every_committed_video_stays_small():
    videos = sorted((ROOT / "videos").glob("*.mp4"))
    assert videos
    big = [f"{v.name}: {v.stat().st_size} B" for v in videos if v.stat().st_size > MP4_BYTES]
    assert not big, big


def test_every_linked_file_exists():
    for target in re.findall(r"\]\(([^)#]+)\)", README):
        if "://" not in target:
            assert (ROOT / target).exists(), target


def test_the_readme_stays_a_front_page():
    assert README.count("\n") <= 200


@pytest.mark.slow
def test_the_python_example_runs(monkeypatch):
    block = README.split("## Python API", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    assert "sim.Simulation(" in block and "s.step()" in block
    monkeypatch.chdir(ROOT)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block, "README.md", "exec"), {})  # the README's own code
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("True ")  # theorem1_swap passes
    assert lines[-1] == "stopped"
