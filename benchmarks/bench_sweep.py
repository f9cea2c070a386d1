"""Sweep throughput: runs per minute of a 10-agent scenario on a local pool of 1 and of 2
worker processes, and on a 2-worker Dask LocalCluster; prints the 1 -> 2 worker speed-up.

    .venv/bin/python benchmarks/bench_sweep.py [--file F] [--runs N] [--repeat R]

Each figure is the wall time (best of ``--repeat``) of the whole ``sweep()`` call (pool
start, probe, runs, report), as a user sees it; the LocalCluster is started before the
clock (a cluster is started once, not per sweep) and its start-up is printed apart. The
load average is printed before and after: the machine may be shared. "mean run" is the
wall time of one run inside its worker (it grows when the cores are shared with other
work), "runs in flight" the sum of the runs' wall times over the sweep's (how well the pool
is kept busy, start-up and report included). After the one-worker sweep, its serial chain
is timed stage by stage, each apart: a worker's start (a fresh interpreter importing
``sim.sweep``, what the pool's forkserver preloads), the runs (their summaries' wall times;
the first holds numba's start-up, timed alone by ``numba_floor.py``), and ``sweep.png``
drawn again from the sweep's rows.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from numba_floor import start_up

from sim.batch.backends import PRELOAD
from sim.scenario import load
from sim.sweep import SweepReport, sweep
from sim.sweep.plot import plot

ROOT = Path(__file__).resolve().parents[1]


def _timed(label: str, runs: int, repeat: int,
           **kwargs: Any) -> tuple[float, list[dict[str, Any]], SweepReport]:
    """Best of ``repeat`` sweeps (each into a fresh folder): runs per minute, the rows (but
    their wall times) and the report."""
    file = kwargs.pop("file")
    best = None
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            report = sweep(file, runs, out=out, **kwargs)
            wall = time.perf_counter() - t0
        per_run = sum(r["wall_time"] for r in report.rows) / runs
        if best is None or wall < best[0]:
            best = (wall, per_run, report)
    assert best is not None
    wall, per_run, report = best
    rpm = runs / wall * 60.0
    busy = per_run * runs / wall  # runs in flight on average, over the whole sweep
    print(f"{label:<28}{runs:>5} runs {wall:8.2f} s {rpm:10.1f} runs/min   "
          f"mean run {per_run:.3f} s   runs in flight {busy:.2f}", flush=True)
    rows = [{k: v for k, v in r.items() if k != "wall_time"} for r in report.rows]
    return rpm, rows, report


def _stages(file: str, report: SweepReport, wall: float) -> None:
    """The one-worker sweep's serial chain, each stage timed apart (module docstring);
    ``wall`` is the sweep's."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", f"import {', '.join(PRELOAD)}"], check=True,
                   cwd=ROOT)
    start = time.perf_counter() - t0
    numba = start_up()
    walls = [r["wall_time"] for r in report.rows]
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        plot(Path(out) / "sweep.png", report.rows, report.data["scenario"],
             load(file).build().gains.r_a, report.data["by_parameter"])
        figure = time.perf_counter() - t0
    total = start + sum(walls) + figure
    print(f"  one worker, stage by stage: a worker's start (import {', '.join(PRELOAD)}) "
          f"{start:.2f} s; "
          f"the runs {sum(walls):.2f} s (the first {walls[0]:.2f} s, numba's start-up alone "
          f"{numba:.2f} s; median {sorted(walls)[len(walls) // 2]:.3f} s); sweep.png "
          f"{figure:.2f} s: {total:.2f} s of the sweep's {wall:.2f} s", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file", default=str(ROOT / "tests" / "data" / "sweep_small.yaml"))
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--repeat", type=int, default=1, help="best of this many sweeps each")
    args = ap.parse_args()
    print(f"scenario {args.file}, {os.cpu_count()} cores, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
    rpm1, rows1, report1 = _timed("local pool, 1 worker", args.runs, args.repeat,
                                  file=args.file, workers=1)
    _stages(args.file, report1, args.runs / rpm1 * 60.0)
    rpm2, rows2, _ = _timed("local pool, 2 workers", args.runs, args.repeat, file=args.file,
                            workers=2)
    rows3 = None
    try:
        from distributed import LocalCluster
    except ImportError:
        print("Dask LocalCluster: dask.distributed not installed (rectform[cluster])")
    else:
        t0 = time.perf_counter()
        with LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                          dashboard_address=None) as cluster:
            print(f"(LocalCluster start-up {time.perf_counter() - t0:.2f} s)", flush=True)
            _, rows3, _ = _timed("Dask LocalCluster, 2 workers", args.runs, args.repeat,
                              file=args.file, scheduler=cluster.scheduler_address)
    print(f"speed-up 1 -> 2 workers (local pool): {rpm2 / rpm1:.2f}x")
    same = rows1 == rows2 and (rows3 is None or rows3 == rows1)
    print(f"rows identical across the configurations: {'yes' if same else 'NO'}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
