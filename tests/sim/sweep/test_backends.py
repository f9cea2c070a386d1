"""sim/batch/backends.py: a local pool and a Dask cluster give the rows of sequential runs,
and ``rectform run --seed`` replays any of them."""

from __future__ import annotations

import json
import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from sim.sweep import SweepError, SweepReport, replay_command, row_from_summary, sweep

Rows = list[dict[str, Any]]


def test_pool_rows_match_sequential_runs(pooled: SweepReport, sequential: Rows,
                                         sweep_runs: int, no_wall: Callable[..., Rows],
                                         file_rows: Callable[[Path], Rows]) -> None:
    assert [r["index"] for r in pooled.rows] == list(range(sweep_runs))
    assert no_wall(pooled.rows) == no_wall(sequential)
    on_disk = sorted(file_rows(pooled.out), key=lambda r: r["index"])
    assert on_disk == list(pooled.rows)
    assert len({r["seed"] for r in pooled.rows}) == sweep_runs


def test_cli_run_replays_a_sweep_run(pooled: SweepReport, tmp_path: Path, small: Path,
                                     rectform: Path, no_wall: Callable[..., Rows]) -> None:
    row = pooled.rows[5]
    cmd = [str(rectform), "run", str(small), "--seed", str(row["seed"]), "--no-video",
           "--no-progress", "--out", str(tmp_path)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == (0 if row["passed"] else 1), proc.stderr
    summary = json.loads((tmp_path / "sweep_small" / "summary.json").read_text())
    assert no_wall([row_from_summary(5, row["seed"], summary)]) == no_wall([row])
    assert replay_command(small, row["seed"]) == f"rectform run {small} --seed {row['seed']}"


def test_dask_cluster_rows_match(pooled: SweepReport, tmp_path: Path, small: Path,
                                 sweep_runs: int, no_wall: Callable[..., Rows],
                                 file_rows: Callable[[Path], Rows]) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        report = sweep(small, sweep_runs, scheduler=cluster.scheduler_address, out=tmp_path)
    assert "Dask" in report.data["backend"]
    assert no_wall(report.rows) == no_wall(pooled.rows)
    assert len(file_rows(tmp_path)) == sweep_runs


def test_bad_scheduler_address_is_refused(tmp_path: Path, small: Path) -> None:
    pytest.importorskip("distributed")
    with pytest.raises(SweepError, match="unknown address scheme"):
        sweep(small, 2, scheduler="foo://host:8786", out=tmp_path / "o")
    assert not (tmp_path / "o").exists()
