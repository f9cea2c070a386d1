"""sim/sweep.py: run seeds, a local pool and a Dask cluster against sequential runs and the
CLI, resume after a truncated file and after Ctrl-C, failed runs, invalid input, the report.

The sweeps use tests/data/sweep_small.yaml (10 agents, 2 s): well under a second per run.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sim.cli import main as cli_main
from sim.runner import run
from sim.scenario import load
from sim.sweep import (
    ROW_KEYS,
    SweepError,
    SweepReport,
    _aggregate,
    _bar,
    distribution,
    failed_row,
    read_rows,
    replay_command,
    row_from_summary,
    run_seed,
    sweep,
    wilson,
)

DATA = Path(__file__).resolve().parents[2] / "data"
SMALL = DATA / "sweep_small.yaml"
OVERLAP = DATA / "sweep_overlap.yaml"
RUNS = 16
RECTFORM = Path(sys.executable).parent / "rectform"


def _no_wall(rows: Any) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


def _file_rows(out: Path) -> list[dict[str, Any]]:
    lines = (out / "runs.jsonl").read_text().splitlines()
    return [json.loads(line) for line in lines]


@pytest.fixture(scope="module")
def pooled(tmp_path_factory: pytest.TempPathFactory) -> SweepReport:
    """16 runs on a local pool of 2 processes."""
    return sweep(SMALL, RUNS, workers=2, out=tmp_path_factory.mktemp("pool"))


@pytest.fixture(scope="module")
def sequential() -> list[dict[str, Any]]:
    """The same 16 runs, one after the other with sim.runner.run(path, seed=S)."""
    base = load(SMALL).seed
    rows = []
    for k in range(RUNS):
        seed = run_seed(base, k)
        rows.append(row_from_summary(k, seed, run(SMALL, seed=seed).summary))
    return rows


# ------------------------------------------------------------------ seeds and rows ----------


def test_run_seed_rule() -> None:
    base = load(SMALL).seed
    assert run_seed(base, 3) == int(np.random.SeedSequence([base, 3]).generate_state(1)[0])
    seeds = [run_seed(base, k) for k in range(1000)]
    assert seeds == [run_seed(base, k) for k in range(1000)]
    assert len(set(seeds)) == 1000 and all(0 <= s < 2**32 for s in seeds)
    assert run_seed(base + 1, 0) != run_seed(base, 0)


def test_row_from_summary_fields(sequential: list[dict[str, Any]]) -> None:
    seed = run_seed(load(SMALL).seed, 0)
    s = run(SMALL, seed=seed).summary
    row = row_from_summary(0, seed, s)
    assert tuple(row) == ROW_KEYS
    assert _no_wall([row]) == _no_wall(sequential[:1])  # a run is deterministic
    assert row["passed"] is s["passed"] and row["collision_free"] is s["collision_free"]
    assert row["contacts"] == s["contact_count"] and row["links_lost"] == s["links"]["lost"]
    assert row["final_error"] == s["formation"]["final_error"]
    assert row["min_clearance"] == min(s["min_clearance"]["agents"]["pymunk"],
                                       s["min_clearance"]["obstacles"]["pymunk"]
                                       or np.inf)
    bad = failed_row(4, 9, "error", "boom")
    assert tuple(bad) == ROW_KEYS and bad["passed"] is False and bad["contacts"] is None


# ------------------------------------------------------------------ equivalence -------------


def test_pool_rows_match_sequential_runs(pooled: SweepReport,
                                         sequential: list[dict[str, Any]]) -> None:
    assert [r["index"] for r in pooled.rows] == list(range(RUNS))
    assert _no_wall(pooled.rows) == _no_wall(sequential)
    on_disk = sorted(_file_rows(pooled.out), key=lambda r: r["index"])
    assert on_disk == list(pooled.rows)
    assert len({r["seed"] for r in pooled.rows}) == RUNS


def test_cli_run_replays_a_sweep_run(pooled: SweepReport, tmp_path: Path) -> None:
    row = pooled.rows[5]
    cmd = [str(RECTFORM), "run", str(SMALL), "--seed", str(row["seed"]), "--no-video",
           "--no-progress", "--out", str(tmp_path)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == (0 if row["passed"] else 1), proc.stderr
    summary = json.loads((tmp_path / "sweep_small" / "summary.json").read_text())
    assert _no_wall([row_from_summary(5, row["seed"], summary)]) == _no_wall([row])
    assert replay_command(SMALL, row["seed"]) == f"rectform run {SMALL} --seed {row['seed']}"


def test_dask_cluster_rows_match(pooled: SweepReport, tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        report = sweep(SMALL, RUNS, scheduler=cluster.scheduler_address, out=tmp_path)
    assert "Dask" in report.data["backend"]
    assert _no_wall(report.rows) == _no_wall(pooled.rows)
    assert len(_file_rows(tmp_path)) == RUNS


def test_bad_scheduler_address_is_refused(tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    with pytest.raises(SweepError, match="unknown address scheme"):
        sweep(SMALL, 2, scheduler="foo://host:8786", out=tmp_path / "o")
    assert not (tmp_path / "o").exists()


# ------------------------------------------------------------------ resume ------------------


def test_resume_after_a_truncated_last_line(pooled: SweepReport, tmp_path: Path) -> None:
    lines = [json.dumps(r) for r in pooled.rows[:5]]
    (tmp_path / "runs.jsonl").write_text("\n".join(lines) + "\n" + lines[-1][:25])
    notes: list[str] = []
    report = sweep(SMALL, 8, workers=2, out=tmp_path, log=notes.append)
    assert report.data["resumed"] == 5
    assert any("truncated" in n for n in notes)
    rows = _file_rows(tmp_path)
    assert sorted(r["index"] for r in rows) == list(range(8))  # exactly N, none twice
    assert rows[:5] == list(pooled.rows[:5])  # kept as they were
    assert _no_wall(report.rows) == _no_wall(pooled.rows[:8])
    again = sweep(SMALL, 8, out=tmp_path)  # nothing left to do
    assert again.data["resumed"] == 8 and again.data["backend"] == "nothing to run"
    assert len(_file_rows(tmp_path)) == 8


def test_interrupted_cli_sweep_resumes(tmp_path: Path) -> None:
    rows_path = tmp_path / "runs.jsonl"
    cmd = [str(RECTFORM), "sweep", str(SMALL), "--runs", "40", "--workers", "2", "--out",
           str(tmp_path), "--no-progress"]
    # Ctrl-C at a terminal: the sweep must not inherit an ignored SIGINT (as a test run
    # started as a background job, `make test &`, would pass on; Python then installs no
    # KeyboardInterrupt handler). A handled signal is reset to the default across exec.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, start_new_session=True)
    finally:
        signal.signal(signal.SIGINT, previous)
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
    done = len(_file_rows(tmp_path))
    assert 2 <= done < 40
    n = done + 1
    rerun = subprocess.run([*cmd[:3], "--runs", str(n), *cmd[5:]], capture_output=True,
                           text=True, timeout=120)
    rows = _file_rows(tmp_path)
    assert sorted(r["index"] for r in rows) == list(range(n))
    assert rerun.returncode == (0 if all(r["passed"] for r in rows) else 1), rerun.stderr
    assert f"{n} runs ({done} resumed)" in rerun.stdout


# ------------------------------------------------------------------ failures ----------------


def test_failed_runs_are_recorded_and_the_rest_complete(pooled: SweepReport,
                                                        tmp_path: Path) -> None:
    report = sweep(SMALL, 6, workers=2, out=tmp_path, faults={1: "raise", 4: "exit"})
    by = {r["index"]: r for r in report.rows}
    assert by[1]["status"] == "error" and "injected fault" in by[1]["reason"]
    assert by[4]["status"] == "crashed" and "died" in by[4]["reason"]
    assert not by[1]["passed"] and not by[4]["passed"]
    ok = [k for k in range(6) if k not in (1, 4)]
    assert _no_wall(by[k] for k in ok) == _no_wall(pooled.rows[k] for k in ok)
    assert sorted(r["index"] for r in _file_rows(tmp_path)) == list(range(6))
    assert report.exit_code == 1
    assert [f["index"] for f in report.failing] == [1, 4]
    assert report.failing[0]["command"] == replay_command(SMALL, by[1]["seed"])
    assert report.rates["passed"]["count"] == sum(pooled.rows[k]["passed"] for k in ok)


def test_failing_runs_worst_first() -> None:
    def row(k: int, cf: bool, clr: float | None, status: str = "completed") -> dict:
        r = failed_row(k, 100 + k, status, "x")
        r.update(collision_free=cf, min_clearance=clr)
        return r
    rows = [row(0, True, 0.5), row(1, False, -0.01), row(2, False, 0.02),
            row(3, False, None, "crashed"), row(4, True, 0.1), row(5, False, -0.2, "diverged")]
    rows.append({**row(6, True, 0.3), "passed": True})
    agg = _aggregate(rows, 0.05, "f.yaml")
    assert [f["index"] for f in agg["failing"]] == [3, 5, 1, 2, 4, 0]
    assert agg["failing"][0]["command"] == "rectform run f.yaml --seed 103"
    assert agg["rates"]["collision_free"]["count"] == 3
    assert agg["statuses"] == {"completed": 5, "crashed": 1, "diverged": 1}
    clr = agg["distributions"]["min_clearance"]
    assert (clr["n"], clr["no_result"], clr["beyond_audit_radius"]) == (6, 1, 0)


# ------------------------------------------------------------------ invalid input -----------


@pytest.mark.parametrize("kwargs, match", [
    ({"runs": 0}, "--runs"), ({"runs": -3}, "--runs"), ({"runs": True}, "--runs"),
    ({"runs": 4, "workers": 0}, "--workers"), ({"runs": 4, "scheduler": " "}, "--scheduler"),
    ({"runs": 4, "faults": {1: "segfault"}}, "faults"),
])
def test_invalid_options(kwargs: dict, match: str, tmp_path: Path) -> None:
    with pytest.raises(SweepError, match=match):
        sweep(SMALL, out=tmp_path / "o", **kwargs)
    assert not (tmp_path / "o").exists()


def test_cli_refuses_before_any_run(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "o"
    for argv, message in [
        (["sweep", str(SMALL), "--runs", "0"], "--runs: got 0"),
        (["sweep", str(SMALL), "--runs", "3", "--workers", "-1"], "--workers: got -1"),
        (["sweep", str(tmp_path / "missing.yaml"), "--runs", "3"], "cannot read"),
        (["sweep", str(OVERLAP), "--runs", "3"], "no valid draw in 5 attempts (overlap: 5)"),
    ]:
        assert cli_main([*argv, "--out", str(out), "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and message in err
        assert not out.exists()
    assert "no run was started" in err
    out.write_text("a file")
    assert cli_main(["sweep", str(SMALL), "--runs", "2", "--out", str(out)]) == 2
    assert "not a folder" in capsys.readouterr().err


def test_out_of_another_sweep_is_refused(pooled: SweepReport, tmp_path: Path) -> None:
    (tmp_path / "meta.json").write_text((pooled.out / "meta.json").read_text())
    other = tmp_path / "other.yaml"
    other.write_text(SMALL.read_text().replace("duration: 2.0", "duration: 2.5"))
    with pytest.raises(SweepError, match="different scenario"):
        sweep(other, 4, out=tmp_path)
    stale = tmp_path / "stale"
    stale.mkdir()
    (stale / "runs.jsonl").write_text(json.dumps({**pooled.rows[0], "seed": 1}) + "\n")
    with pytest.raises(SweepError, match="has seed 1"):
        sweep(SMALL, 4, out=stale)


def test_read_rows_tolerates_damage(tmp_path: Path) -> None:
    p = tmp_path / "runs.jsonl"
    good = failed_row(0, run_seed(5, 0), "error", "x")
    p.write_text(json.dumps(good) + "\nnot json\n" + json.dumps({"index": 1}) + "\n"
                 + json.dumps(good) + "\n{\"index\": 2, ")
    rows, dropped = read_rows(p)
    assert list(rows) == [0] and dropped == 4
    assert read_rows(tmp_path / "none.jsonl") == ({}, 0)


# ------------------------------------------------------------------ report ------------------


def test_report_files_and_statistics(pooled: SweepReport) -> None:
    data = json.loads((pooled.out / "sweep.json").read_text())
    assert data == pooled.data and data["runs"] == RUNS
    assert (pooled.out / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = pooled.rows
    rates = data["rates"]
    assert rates["collision_free"]["count"] == sum(r["collision_free"] for r in rows)
    assert rates["connectivity_kept"]["count"] == sum(r["links_lost"] == 0 for r in rows)
    assert rates["formation_reached"]["count"] == sum(r["final_error"] < 0.05 for r in rows)
    assert data["formation_tolerance"] == 0.05
    lo, hi = rates["passed"]["ci95"]
    assert (lo, hi) == wilson(rates["passed"]["count"], RUNS) and lo <= rates["passed"]["rate"]
    clr = data["distributions"]["min_clearance"]
    measured = [r["min_clearance"] for r in rows if r["min_clearance"] is not None]
    assert clr["min"] == min(measured) and clr["n"] == len(measured)
    assert clr["beyond_audit_radius"] == RUNS - len(measured) and clr["no_result"] == 0
    text = pooled.table()
    for label in ("collision-free", "connectivity kept", "formation reached (< 0.05)",
                  "passed", "min clearance", "settle time", "Wilson"):
        assert label in text
    assert pooled.exit_code == (0 if all(r["passed"] for r in rows) else 1)


def test_wilson_and_distribution() -> None:
    assert wilson(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-5)
    assert wilson(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    assert wilson(20, 20) == pytest.approx((0.83887, 1.0), abs=1e-5)
    with pytest.raises(ValueError):
        wilson(3, 2)
    d = distribution([3.0, None, 1.0, 2.0])
    assert d["n"] == 3 and d["missing"] == 1 and d["median"] == 2.0 and d["min"] == 1.0
    assert distribution([None])["median"] is None


def test_progress_bar_only_on_a_terminal() -> None:
    assert _bar(True, 10, 0, "x") is None  # pytest's stdout is not a terminal
    assert _bar(False, 10, 0, "x") is None
