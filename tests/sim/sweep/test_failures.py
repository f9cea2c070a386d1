"""A run that raises or kills its worker is recorded and the others complete; invalid input
is refused before any run (sim/sweep/api.py, task.py, execute.py)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from sim.cli import main as cli_main
from sim.sweep import SweepError, SweepReport, replay_command, sweep

Rows = list[dict[str, Any]]


def test_failed_runs_are_recorded_and_the_rest_complete(
        pooled: SweepReport, tmp_path: Path, small: Path, inject: Callable[..., None],
        no_wall: Callable[..., Rows], file_rows: Callable[[Path], Rows]) -> None:
    inject({1: "raise", 4: "exit"})
    report = sweep(small, 6, workers=2, out=tmp_path)
    by = {r["index"]: r for r in report.rows}
    assert by[1]["status"] == "error" and "injected fault" in by[1]["reason"]
    assert by[4]["status"] == "crashed" and "died" in by[4]["reason"]
    assert not by[1]["passed"] and not by[4]["passed"]
    ok = [k for k in range(6) if k not in (1, 4)]
    assert no_wall(by[k] for k in ok) == no_wall(pooled.rows[k] for k in ok)
    assert sorted(r["index"] for r in file_rows(tmp_path)) == list(range(6))
    assert report.exit_code == 1
    assert [f["index"] for f in report.failing] == [1, 4]
    assert report.failing[0]["command"] == replay_command(small, by[1]["seed"])
    assert report.rates["passed"]["count"] == sum(pooled.rows[k]["passed"] for k in ok)


@pytest.mark.parametrize("kwargs, match", [
    ({"runs": 0}, "--runs"), ({"runs": -3}, "--runs"), ({"runs": True}, "--runs"),
    ({"runs": 4, "workers": 0}, "--workers"), ({"runs": 4, "scheduler": " "}, "--scheduler"),
])
def test_invalid_options(kwargs: dict, match: str, tmp_path: Path, small: Path) -> None:
    with pytest.raises(SweepError, match=match):
        sweep(small, out=tmp_path / "o", **kwargs)
    assert not (tmp_path / "o").exists()


def test_cli_refuses_before_any_run(tmp_path: Path, small: Path, overlap: Path,
                                    capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "o"
    for argv, message in [
        (["sweep", str(small), "--runs", "0"], "--runs: got 0"),
        (["sweep", str(small), "--runs", "1000000000"],  # planned, it would fill the memory
         "--runs: got 1000000000; allowed: an integer from 1 to 1,000,000"),
        (["sweep", str(small), "--runs", "3", "--workers", "-1"], "--workers: got -1"),
        (["sweep", str(tmp_path / "missing.yaml"), "--runs", "3"], "cannot read"),
        (["sweep", str(overlap), "--runs", "3"], "no valid draw in 5 attempts (overlap: 5)"),
    ]:
        assert cli_main([*argv, "--out", str(out), "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and message in err
        assert not out.exists()
    assert "no run was started" in err
    out.write_text("a file")
    assert cli_main(["sweep", str(small), "--runs", "2", "--out", str(out)]) == 2
    assert "not a folder" in capsys.readouterr().err
