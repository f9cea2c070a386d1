"""The README lists every shipped scenario (the scenario field reference lives in
docs/scenarios.md: tests/sim/scenario/test_schema_doc.py)."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_every_scenario_has_a_results_row_and_a_video():
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        assert f"| {path.stem} |" in README, path.stem
        assert (ROOT / "videos" / f"{path.stem}.mp4").exists(), path.stem
