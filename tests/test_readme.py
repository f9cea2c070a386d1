"""The README documents every scenario field and every shipped scenario."""

from __future__ import annotations

from pathlib import Path

from sim.scenario.schema_doc import BEGIN, END, markdown

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_field_reference_is_current():
    block = README.split(BEGIN, 1)[1].split(END, 1)[0]
    assert block.strip() == markdown().strip(), "run: python -m sim.scenario.schema_doc"


def test_every_scenario_has_a_results_row_and_a_video():
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        assert f"| {path.stem} |" in README, path.stem
        assert (ROOT / "videos" / f"{path.stem}.mp4").exists(), path.stem
