"""``rectform benchmark --verify``: a leaderboard that its rows and a rerun give passes; an
edited score, row, digest or toolchain fails it naming what differs (negative controls);
``--against`` scores a new controller beside a committed leaderboard without rerunning it."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sim.benchmark.leaderboard import LEADERBOARD_FILE
from sim.benchmark.runner import ROWS_FILE
from sim.cli import main


def _copy(board: Path, tmp_path: Path) -> Path:
    out = tmp_path / "copy"
    shutil.copytree(board, out)
    return out


def _edit_row(out: Path, k: int, change: Callable[[dict[str, Any]], None]) -> None:
    lines = (out / ROWS_FILE).read_text().splitlines()
    row = json.loads(lines[k])
    change(row)
    lines[k] = json.dumps(row)
    (out / ROWS_FILE).write_text("\n".join(lines) + "\n")


def _verify(out: Path, capsys, sample: int = 2) -> tuple[int, str]:
    capsys.readouterr()
    code = main(["benchmark", "--verify", str(out), "--sample", str(sample)])
    return code, capsys.readouterr().out


def test_the_leaderboard_as_written_verifies(board: Path, capsys) -> None:
    code, said = _verify(board, capsys)
    assert code == 0, said
    assert "2 episode(s) rerun gave the recorded digests and metrics" in said


def test_an_edited_score_fails_naming_its_row(board: Path, tmp_path: Path, capsys) -> None:
    out = _copy(board, tmp_path)
    _edit_row(out, 1, lambda r: r.update(score=0.99))
    code, said = _verify(out, capsys, sample=0)
    assert code == 1
    assert "DIFFERS row nominal swap/ideal/double_integrator/0: score 0.99 recorded" in said
    assert "controllers.nominal.score.mean" in said


def test_an_edited_metric_fails_through_the_rows_digest(board: Path, tmp_path: Path,
                                                        capsys) -> None:
    out = _copy(board, tmp_path)
    _edit_row(out, 0, lambda r: r.update(control_effort=r["control_effort"] / 2))
    code, said = _verify(out, capsys, sample=0)
    assert code == 1 and "controllers.paper.rows_sha256" in said


def test_an_edited_digest_fails_the_rerun_naming_both(board: Path, tmp_path: Path,
                                                      capsys) -> None:
    out = _copy(board, tmp_path)
    _edit_row(out, 0, lambda r: r.update(trajectory_sha256="0" * 64))
    code, said = _verify(out, capsys)
    assert code == 1
    assert (f'row paper swap/ideal/double_integrator/0: trajectory_sha256 "{"0" * 64}" '
            "recorded, the rerun gives") in said


def test_an_edited_success_contradicts_its_own_metrics(board: Path, tmp_path: Path,
                                                       capsys) -> None:
    out = _copy(board, tmp_path)
    _edit_row(out, 1, lambda r: r.update(contacts=3, success=True))
    code, said = _verify(out, capsys, sample=0)
    assert code == 1 and "success True recorded, False from its metrics" in said


def test_another_toolchain_reads_toolchain_differs_and_reruns_nothing(
        board: Path, tmp_path: Path, capsys) -> None:
    out = _copy(board, tmp_path)
    data = json.loads((out / LEADERBOARD_FILE).read_text())
    data["rectform"]["versions"]["numpy"] = "0.0.1"
    (out / LEADERBOARD_FILE).write_text(json.dumps(data))
    code, said = _verify(out, capsys)
    assert code == 1
    assert "toolchain differs" in said and "numpy 0.0.1 recorded" in said
    assert "rerunning" not in said


def test_a_folder_without_a_leaderboard_is_invalid_input(tmp_path: Path, capsys) -> None:
    assert main(["benchmark", "--verify", str(tmp_path)]) == 2
    assert "cannot read leaderboard.json" in capsys.readouterr().err


def test_against_a_committed_leaderboard_runs_only_the_new_controller(
        board: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "against"
    capsys.readouterr()
    code = main(["benchmark", "--against", str(board / LEADERBOARD_FILE), "--controllers",
                 "cbf", "--no-progress", "--workers", "1", "--out", str(out)])
    said = capsys.readouterr().out
    assert code in (0, 1)
    assert "1 of 3 episodes to run (2 done" in said
    old = json.loads((board / LEADERBOARD_FILE).read_text())["controllers"]
    new = json.loads((out / LEADERBOARD_FILE).read_text())["controllers"]
    assert list(new) == ["paper", "nominal", "cbf"]
    assert new["paper"] == old["paper"] and new["nominal"] == old["nominal"]
    assert _verify(out, capsys, sample=0)[0] == 0
