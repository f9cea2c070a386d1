"""The committed leaderboard (docs/records/benchmark/, ``make benchmark``): docs/benchmark.md's
and README's tables are what it gives, its figure and leaderboard.md are what its rows give,
and a seeded sample of its episodes runs again to the same digests and metrics."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from sim.benchmark.leaderboard import leaderboard_markdown
from sim.benchmark.plot import PLOT_FILE, plot
from sim.benchmark.runner import ROWS_FILE, read_episode_rows
from sim.benchmark.verify import verify
from tools.benchmark_doc import BLOCKS, RECORD, main

ROOT = Path(__file__).resolve().parents[2]
BOARD = ROOT / RECORD


def _data() -> dict:
    return json.loads((BOARD / "leaderboard.json").read_text(encoding="utf-8"))


def test_the_tables_are_what_the_leaderboard_gives() -> None:
    assert main(["--check"]) == 0


def test_a_hand_edited_table_is_named(tmp_path: Path, capsys) -> None:
    for doc in {d for d, _ in BLOCKS}:
        (tmp_path / doc).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / doc, tmp_path / doc)
    shutil.copytree(BOARD, tmp_path / RECORD)
    doc = tmp_path / "docs" / "benchmark.md"
    text = doc.read_text()
    doc.write_text(text.replace("| `paper` |", "| `paper (edited)` |", 1))
    assert main(["--check", "--root", str(tmp_path)]) == 1
    assert "docs/benchmark.md: block 'headline'" in capsys.readouterr().err
    assert main(["--root", str(tmp_path)]) == 0 and doc.read_text() == text


def test_the_figure_and_leaderboard_md_are_what_the_rows_give(tmp_path: Path) -> None:
    data = _data()
    rows, dropped = read_episode_rows(BOARD / ROWS_FILE)
    assert dropped == 0
    plot(tmp_path / PLOT_FILE, data, list(rows.values()))
    assert (tmp_path / PLOT_FILE).read_bytes() == (BOARD / PLOT_FILE).read_bytes()
    assert (BOARD / "leaderboard.md").read_text() == leaderboard_markdown(data)


def test_a_seeded_sample_of_the_committed_episodes_verifies() -> None:
    v = verify(BOARD, sample=2, max_wall=10.0, log=lambda _msg: None)
    assert v.ok, v.problems + v.toolchain
    assert len(v.rerun) == 2
