"""sim/batch/rows.py and execute.py: a rerun resumes after a truncated file and after Ctrl-C,
and refuses an output folder of another sweep."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from sim.sweep import SweepError, SweepReport, sweep

Rows = list[dict[str, Any]]


def test_resume_after_a_truncated_last_line(pooled: SweepReport, tmp_path: Path, small: Path,
                                            no_wall: Callable[..., Rows],
                                            file_rows: Callable[[Path], Rows]) -> None:
    lines = [json.dumps(r) for r in pooled.rows[:5]]
    (tmp_path / "runs.jsonl").write_text("\n".join(lines) + "\n" + lines[-1][:25])
    notes: list[str] = []
    report = sweep(small, 8, workers=2, out=tmp_path, log=notes.append)
    assert report.data["resumed"] == 5
    assert any("truncated" in n for n in notes)
    rows = file_rows(tmp_path)
    assert sorted(r["index"] for r in rows) == list(range(8))  # exactly N, none twice
    assert rows[:5] == list(pooled.rows[:5])  # kept as they were
    assert no_wall(report.rows) == no_wall(pooled.rows[:8])
    again = sweep(small, 8, out=tmp_path)  # nothing left to do
    assert again.data["resumed"] == 8 and again.data["backend"] == "nothing to run"
    assert len(file_rows(tmp_path)) == 8


def test_interrupted_cli_sweep_resumes(tmp_path: Path, small: Path, rectform: Path,
                                       file_rows: Callable[[Path], Rows],
                                       interruptible: Callable[..., subprocess.Popen[str]]
                                       ) -> None:
    rows_path = tmp_path / "runs.jsonl"
    cmd = [str(rectform), "sweep", str(small), "--runs", "40", "--workers", "2", "--out",
           str(tmp_path), "--no-progress"]
    proc = interruptible(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    try:
        deadline = time.monotonic() + 90
        while not (rows_path.exists() and rows_path.read_text().count("\n") >= 2):
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert "rerun the same command to resume" in err
    for _ in range(100):  # the workers (and the forkserver) are gone too
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        pytest.fail("worker processes left behind after Ctrl-C")
    done = len(file_rows(tmp_path))
    assert 2 <= done < 40
    n = done + 1
    rerun = subprocess.run([*cmd[:3], "--runs", str(n), *cmd[5:]], capture_output=True,
                           text=True, timeout=120)
    rows = file_rows(tmp_path)
    assert sorted(r["index"] for r in rows) == list(range(n))
    assert rerun.returncode == (0 if all(r["passed"] for r in rows) else 1), rerun.stderr
    assert f"{n} runs ({done} resumed)" in rerun.stdout


def test_out_of_another_sweep_is_refused(pooled: SweepReport, tmp_path: Path,
                                         small: Path) -> None:
    (tmp_path / "meta.json").write_text((pooled.out / "meta.json").read_text())
    other = tmp_path / "other.yaml"
    other.write_text(small.read_text().replace("duration: 2.0", "duration: 2.5"))
    with pytest.raises(SweepError, match="different scenario"):
        sweep(other, 4, out=tmp_path)
    stale = tmp_path / "stale"
    stale.mkdir()
    (stale / "runs.jsonl").write_text(json.dumps({**pooled.rows[0], "seed": 1}) + "\n")
    with pytest.raises(SweepError, match="has seed 1"):
        sweep(small, 4, out=stale)
