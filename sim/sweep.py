"""Monte-Carlo sweeps: many seeded runs of one scenario, locally or on a Dask cluster.

``rectform sweep FILE --runs N`` runs the scenario ``N`` times, run ``k`` with its own seed
(:func:`run_seed`)::

    seed_k = int(numpy.random.SeedSequence([scenario_seed, k]).generate_state(1)[0])

an integer in ``[0, 2**32)``. The seed drives everything random in the built scenario (the
``randomize:`` draws, random headings, generator noise, complex weights), so
``rectform run FILE --seed seed_k`` replays run ``k`` exactly.

Execution
---------
By default the runs go to a local pool of worker processes
(:class:`concurrent.futures.ProcessPoolExecutor`, ``forkserver`` start method where the
platform has it, else ``spawn``; never ``fork``). With ``scheduler="tcp://host:8786"`` they
go to a Dask distributed cluster (the optional extra ``rectform[cluster]``); each task is
:func:`run_task` of the scenario *text* and a seed, so the workers need rectform installed but
no shared file system.

Failures never lose other runs: a run that raises is recorded with status ``"error"`` (or
``"invalid"`` for a :class:`~sim.scenario.ScenarioError` of its draw), a diverged run keeps
the runner's ``"diverged"``, and a run whose worker process dies is recorded as
``"crashed"``. When a local worker dies, the pool is rebuilt; the runs that were in flight are
retried one at a time, and the one that kills its worker again when running alone is the one
recorded as crashed (Dask retries killed tasks itself and reports ``KilledWorker``).

Files in ``out`` (default ``sweeps/<scenario name>``)
-----------------------------------------------------
``runs.jsonl``
    One JSON object per finished run, appended, flushed and fsynced as each run finishes
    (keys :data:`ROW_KEYS`; non-finite numbers are ``null``). A rerun with the same ``out``
    reads it, skips the runs already done and runs the rest; a truncated last line (a killed
    sweep) is dropped and its run done again.
``meta.json``
    The scenario's name, seed and a hash of its validated content: a rerun refuses to mix
    rows of a different scenario.
``sweep.json``, ``sweep.png``
    The aggregate report and its histograms (atomic).

Report
------
Rates over all ``N`` runs, each with its Wilson 95% interval: collision-free (pymunk saw no
contact and the run completed), connectivity kept (``links_lost == 0``), formation reached
(final error below the scenario's ``expect.formation_error_below``, else 0.05) and passed
(every expectation of the scenario). A run without a result (error, invalid, crashed)
counts as a failure in every rate. Distributions (min, p5, median, p95, max) of pymunk's
minimum clearance and of the settle time, over the runs that have one. Failing runs, worst
first (no result, then not collision-free, then by minimum clearance), each with the
``rectform run FILE --seed S`` that replays it.

Ctrl-C stops the sweep at once (local workers ignore SIGINT and are terminated; they also
exit by themselves if the sweep process dies); the finished rows stay in ``runs.jsonl``.

Exit codes of :func:`main`: 0 every run passed, 1 some run failed, 2 invalid input (nothing
was run), 130 interrupted (finished rows are kept; rerun to resume).
"""

from __future__ import annotations

import argparse
import asyncio
import concurrent.futures as cf
import hashlib
import json
import math
import multiprocessing as mp
import os
import shlex
import signal
import sys
import threading
import time
import warnings
from collections import Counter, deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing.connection import wait as wait_for
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np

from sim.io import atomic_path
from sim.runner import run
from sim.scenario import Scenario, ScenarioError, ScenarioWarning, Setup, loads

__all__ = [
    "DEFAULT_FORMATION_TOLERANCE",
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_INVALID",
    "EXIT_OK",
    "ROW_KEYS",
    "SweepAborted",
    "SweepError",
    "SweepInterrupted",
    "SweepReport",
    "distribution",
    "failed_row",
    "main",
    "read_rows",
    "replay_command",
    "row_from_summary",
    "run_seed",
    "run_task",
    "sweep",
    "wilson",
]

EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130

#: Keys of a row of ``runs.jsonl``, in order.
ROW_KEYS = ("index", "seed", "passed", "collision_free", "contacts", "min_clearance",
            "links_lost", "settle_time", "final_error", "wall_time", "status", "reason")
#: Formation error below which a run counts as "formation reached" when the scenario's
#: ``expect.formation_error_below`` is not set.
DEFAULT_FORMATION_TOLERANCE = 0.05
#: Run seeds built in the parent before any run; if all are invalid the sweep is refused.
PROBE_RUNS = 5
#: Two-sided 95% normal quantile (Wilson intervals).
Z95 = 1.959963984540054
ROWS_FILE, META_FILE, REPORT_FILE, PLOT_FILE = "runs.jsonl", "meta.json", "sweep.json", "sweep.png"
#: Failing runs printed by :meth:`SweepReport.table` (all are in ``sweep.json``).
TABLE_FAILURES = 20
#: Exit status of a worker killed by the ``"exit"`` fault.
FAULT_EXIT_STATUS = 70

#: Faults :func:`run_task` can be told to inject (tests of the failure handling).
Fault = Literal["raise", "exit"]


class SweepError(ValueError):
    """Invalid sweep input (options, scenario, output folder); nothing was run."""


class SweepAborted(RuntimeError):
    """The execution backend failed (e.g. the Dask scheduler went away); rows are kept."""


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep; the finished rows are kept in ``rows_path``.

    Attributes
    ----------
    rows_path : pathlib.Path
        The ``runs.jsonl`` holding the finished rows.
    done, runs : int
        Rows finished (this sweep and earlier ones) and rows asked for.
    """

    def __init__(self, rows_path: Path, done: int, runs: int) -> None:
        super().__init__(f"interrupted: {done} of {runs} runs kept in {rows_path}")
        self.rows_path, self.done, self.runs = rows_path, done, runs


# --------------------------------------------------------------------------------------
# Seeds and rows
# --------------------------------------------------------------------------------------


def run_seed(base: int, index: int) -> int:
    """The seed of run ``index`` of a sweep of a scenario whose seed is ``base``.

    Parameters
    ----------
    base : int
        The scenario's ``seed`` (``0 <= base < 2**63``).
    index : int
        Run index, ``>= 0``.

    Returns
    -------
    int
        ``int(SeedSequence([base, index]).generate_state(1)[0])``, in ``[0, 2**32)``:
        ``rectform run FILE --seed`` with it replays the run.
    """
    return int(np.random.SeedSequence([int(base), int(index)]).generate_state(1)[0])


def _finite(x: Any) -> float | None:
    """A float, or None for None / NaN / inf / the "inf" strings of summary.json."""
    if x is None or isinstance(x, str):
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _min_clearance(summary: Mapping[str, Any]) -> float | None:
    """pymunk's (independent) minimum clearance over agent pairs and agent-obstacle pairs."""
    clr = summary["min_clearance"]
    vals = [_finite(clr[k]["pymunk"]) for k in ("agents", "obstacles")]
    vals = [v for v in vals if v is not None]
    return min(vals) if vals else None


def row_from_summary(index: int, seed: int, summary: Mapping[str, Any]) -> dict[str, Any]:
    """The ``runs.jsonl`` row of a run from its summary (live or read from summary.json).

    Parameters
    ----------
    index, seed : int
        Run index and seed.
    summary : Mapping
        :attr:`sim.runner.Result.summary` or the parsed ``summary.json``.

    Returns
    -------
    dict
        Keys :data:`ROW_KEYS`. ``min_clearance`` is pymunk's minimum over agent pairs and
        agent-obstacle pairs (None when no pair came within the audit radius);
        ``reason`` is the runner's reason or, for a completed run that failed, its failed
        expectations. Non-finite numbers are None.
    """
    reason = summary.get("reason")
    if reason is None and not summary["passed"]:
        failed = [e for e in summary.get("expectations", []) if not e["passed"]]
        reason = "; ".join(f"expectation {e['name']} failed: expected {e['expected']}, "
                           f"observed {e['observed']}" for e in failed) or None
    return {
        "index": int(index),
        "seed": int(seed),
        "passed": bool(summary["passed"]),
        "collision_free": bool(summary["collision_free"]),
        "contacts": int(summary["contact_count"]),
        "min_clearance": _min_clearance(summary),
        "links_lost": int(summary["links"]["lost"]),
        "settle_time": _finite(summary["formation"]["settle_time"]),
        "final_error": _finite(summary["formation"]["final_error"]),
        "wall_time": float(summary["wall_time"]),
        "status": str(summary["status"]),
        "reason": reason,
    }


def failed_row(index: int, seed: int, status: str, reason: str,
               wall_time: float = 0.0) -> dict[str, Any]:
    """The row of a run that produced no summary (it raised, was invalid or crashed).

    Parameters
    ----------
    index, seed : int
        Run index and seed.
    status : str
        ``"error"``, ``"invalid"`` or ``"crashed"``.
    reason : str
        What happened.
    wall_time : float
        Seconds spent before the failure.

    Returns
    -------
    dict
        Keys :data:`ROW_KEYS`; ``passed`` and ``collision_free`` are False, metrics None.
    """
    return {"index": int(index), "seed": int(seed), "passed": False, "collision_free": False,
            "contacts": None, "min_clearance": None, "links_lost": None, "settle_time": None,
            "final_error": None, "wall_time": float(wall_time), "status": status,
            "reason": reason}


def run_task(text: str, source: str, index: int, seed: int,
             fault: Fault | None = None) -> dict[str, Any]:
    """One run of a sweep, as executed by a worker (local process or Dask).

    Parameters
    ----------
    text : str
        The scenario file's YAML text.
    source : str
        Its path as given (error messages, and the scenario name when it has no ``name:``).
    index, seed : int
        Run index and seed (:func:`run_seed`).
    fault : {"raise", "exit"}, optional
        For tests of the failure handling only: ``"raise"`` raises instead of running,
        ``"exit"`` kills the worker process (``os._exit``).

    Returns
    -------
    dict
        The row (:func:`row_from_summary` or :func:`failed_row`). Every exception of the run
        becomes a failed row; only KeyboardInterrupt propagates (without its payload).
    """
    t0 = time.perf_counter()
    try:
        if fault == "exit":
            os._exit(FAULT_EXIT_STATUS)
        if fault == "raise":
            raise RuntimeError(f"injected fault in run {index}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ScenarioWarning)
            setup = loads(text, source).build(seed=seed)
        result = run(setup)
    except KeyboardInterrupt:
        raise KeyboardInterrupt(f"run {index} interrupted") from None
    except ScenarioError as exc:
        return failed_row(index, seed, "invalid", str(exc), time.perf_counter() - t0)
    except Exception as exc:
        return failed_row(index, seed, "error", f"{type(exc).__name__}: {exc}",
                          time.perf_counter() - t0)
    return row_from_summary(index, seed, result.summary)


# --------------------------------------------------------------------------------------
# runs.jsonl
# --------------------------------------------------------------------------------------


def _valid_row(obj: Any) -> bool:
    return (isinstance(obj, dict) and all(k in obj for k in ROW_KEYS)
            and isinstance(obj["index"], int) and not isinstance(obj["index"], bool)
            and obj["index"] >= 0 and isinstance(obj["seed"], int))


def read_rows(path: str | os.PathLike[str]) -> tuple[dict[int, dict[str, Any]], int]:
    """Read the rows of a ``runs.jsonl``, tolerating a truncated or damaged line.

    Parameters
    ----------
    path : path
        The file (a missing file has no rows).

    Returns
    -------
    rows : dict of int to dict
        Valid rows by index (the first one of an index that appears twice).
    dropped : int
        Lines that were ignored: truncated, not JSON, not a row, or a duplicated index.
    """
    path = Path(path)
    if not path.exists():
        return {}, 0
    rows: dict[int, dict[str, Any]] = {}
    dropped = 0
    lines = path.read_bytes().split(b"\n")
    last = lines.pop()  # b"" when the file ends with a newline, else a truncated line
    dropped += bool(last.strip())
    for line in lines:
        if not line.strip():
            continue
        try:
            obj = json.loads(line)
        except (ValueError, UnicodeDecodeError):
            dropped += 1
            continue
        if not _valid_row(obj) or obj["index"] in rows:
            dropped += 1
            continue
        rows[obj["index"]] = obj
    return rows, dropped


def _rewrite_rows(path: Path, rows: Iterable[Mapping[str, Any]]) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text("".join(_dumps(r) + "\n" for r in rows), encoding="utf-8")


def _dumps(row: Mapping[str, Any]) -> str:
    return json.dumps({k: row[k] for k in ROW_KEYS}, allow_nan=False)


class _RowWriter:
    """Appends rows to ``runs.jsonl``: one line each, flushed and fsynced."""

    def __init__(self, path: Path) -> None:
        self._f = path.open("a", encoding="utf-8")

    def write(self, row: Mapping[str, Any]) -> None:
        self._f.write(_dumps(row) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()


# --------------------------------------------------------------------------------------
# Statistics
# --------------------------------------------------------------------------------------


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a proportion ``k / n``.

    Parameters
    ----------
    k, n : int
        Successes and trials, ``0 <= k <= n``, ``n >= 1``.
    z : float
        Normal quantile (default: 95%).

    Returns
    -------
    (low, high) : tuple of float
        The interval, within [0, 1].
    """
    if n <= 0 or not 0 <= k <= n:
        raise ValueError(f"wilson needs 0 <= k <= n and n >= 1; got k = {k}, n = {n}")
    p, z2 = k / n, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def distribution(values: Iterable[float | None]) -> dict[str, Any]:
    """min, p5, median, p95 and max of the values that are not None.

    Returns
    -------
    dict
        ``n`` (values used), ``missing`` (None values) and the five figures (None when no
        value is there); percentiles interpolate linearly.
    """
    vals = list(values)
    x = np.array([v for v in vals if v is not None], float)
    out: dict[str, Any] = {"n": int(x.size), "missing": len(vals) - int(x.size)}
    if x.size:
        p5, med, p95 = np.percentile(x, [5.0, 50.0, 95.0])
        out.update(min=float(x.min()), p5=float(p5), median=float(med), p95=float(p95),
                   max=float(x.max()))
    else:
        out.update(min=None, p5=None, median=None, p95=None, max=None)
    return out


def replay_command(path: str | os.PathLike[str], seed: int) -> str:
    """The shell command that replays one run of a sweep."""
    return f"rectform run {shlex.quote(str(path))} --seed {int(seed)}"


#: Statuses of runs that simulated (their None metrics mean "beyond the audit radius" or
#: "never settled", not "unknown").
_RAN = ("completed", "diverged")


def _severity(row: Mapping[str, Any]) -> tuple[bool, float, int]:
    """Sort key, worst first: not collision-free before collision-free, then by minimum
    clearance; runs without any result (error, invalid, crashed) first of all."""
    clr = row["min_clearance"]
    if row["status"] not in _RAN:
        key = -math.inf
    else:
        key = math.inf if clr is None else float(clr)
    return (row["collision_free"] is True, key, int(row["index"]))


def _aggregate(rows: Sequence[Mapping[str, Any]], tolerance: float,
               path: str) -> dict[str, Any]:
    n = len(rows)
    tests: dict[str, Callable[[Mapping[str, Any]], bool]] = {
        "collision_free": lambda r: r["collision_free"] is True,
        "connectivity_kept": lambda r: r["links_lost"] == 0,
        "formation_reached": lambda r: r["final_error"] is not None
        and r["final_error"] < tolerance,
        "passed": lambda r: r["passed"] is True,
    }
    rates = {}
    for name, test in tests.items():
        k = sum(1 for r in rows if test(r))
        lo, hi = wilson(k, n)
        rates[name] = {"count": k, "runs": n, "rate": k / n, "ci95": [lo, hi]}
    failing = sorted((r for r in rows if not r["passed"]), key=_severity)
    dists = {}
    for key, none_means in (("min_clearance", "beyond_audit_radius"),
                            ("settle_time", "never_settled")):
        dist = distribution(r[key] for r in rows)
        ran = sum(1 for r in rows if r[key] is None and r["status"] in _RAN)
        dists[key] = {**dist, none_means: ran, "no_result": dist["missing"] - ran}
    return {
        "rates": rates,
        "statuses": dict(Counter(r["status"] for r in rows).most_common()),
        "distributions": dists,
        "failing": [{**{k: r[k] for k in ("index", "seed", "status", "collision_free",
                                          "min_clearance", "contacts", "links_lost",
                                          "final_error", "reason")},
                     "command": replay_command(path, r["seed"])} for r in failing],
    }


# --------------------------------------------------------------------------------------
# The report
# --------------------------------------------------------------------------------------


_RATE_LABELS = {"collision_free": "collision-free", "connectivity_kept": "connectivity kept",
                "formation_reached": "formation reached", "passed": "passed"}


@dataclass(frozen=True)
class SweepReport:
    """What a sweep produced.

    Attributes
    ----------
    data : dict
        The content of ``sweep.json``: scenario, seeds, backend, ``rates`` (count, runs, rate
        and Wilson 95% ``ci95`` of collision_free, connectivity_kept, formation_reached,
        passed), ``statuses``, ``distributions`` (min_clearance, settle_time), ``failing``
        (worst first, each with its replay ``command``).
    rows : tuple of dict
        The ``runs`` rows, by index.
    out : pathlib.Path
        The output folder.
    """

    data: dict[str, Any]
    rows: tuple[dict[str, Any], ...]
    out: Path

    @property
    def passed(self) -> bool:
        """Every run passed."""
        return all(r["passed"] for r in self.rows)

    @property
    def exit_code(self) -> int:
        """0 if every run passed, else 1."""
        return EXIT_OK if self.passed else EXIT_FAILED

    @property
    def rates(self) -> dict[str, dict[str, Any]]:
        """``data["rates"]``: count, runs, rate and ci95 of each rate."""
        return self.data["rates"]

    @property
    def failing(self) -> list[dict[str, Any]]:
        """``data["failing"]``: the failing runs, worst first, with their replay commands."""
        return self.data["failing"]

    def table(self) -> str:
        """The printed report."""
        d = self.data
        lines = [f"sweep {d['scenario']}: {d['runs']} runs ({d['resumed']} resumed), "
                 f"{d['backend']}, {d['wall_time']:.1f} s", ""]
        lines.append(f"{'':<30}{'runs':^9}  {'rate':>7}  95% CI (Wilson)")
        for name, r in d["rates"].items():
            label = _RATE_LABELS[name]
            if name == "formation_reached":
                label += f" (< {d['formation_tolerance']:g})"
            lo, hi = r["ci95"]
            lines.append(f"{label:<30}{r['count']:>4}/{r['runs']:<4}  {100 * r['rate']:6.1f}%  "
                         f"[{100 * lo:.1f}%, {100 * hi:.1f}%]")
        lines.append("")
        heads = ("min", "p5", "median", "p95", "max")
        lines.append(f"{'':<30}" + "".join(f"{h:>10}" for h in heads))
        notes = {"beyond_audit_radius": f"beyond the audit radius {d['audit_radius']:g} m",
                 "never_settled": "never settled", "no_result": "no result"}
        for name, label in (("min_clearance", "min clearance (m, pymunk)"),
                            ("settle_time", "settle time (s)")):
            dist = d["distributions"][name]
            cells = "".join(f"{dist[h]:>10.4g}" if dist[h] is not None else f"{'-':>10}"
                            for h in heads)
            extra = "; ".join(f"{text}: {dist[k]}" for k, text in notes.items()
                              if dist.get(k))
            lines.append(f"{label:<30}{cells}" + (f"  ({extra})" if extra else ""))
        lines.append("")
        fails = d["failing"]
        if not fails:
            lines.append(f"all {d['runs']} runs passed")
        else:
            lines.append(f"{len(fails)} failing run(s), worst first:")
            for f in fails[:TABLE_FAILURES]:
                clr = "-" if f["min_clearance"] is None else f"{f['min_clearance']:.4f}"
                why = f" ({f['reason']})" if f["reason"] else ""
                lines.append(f"  run {f['index']:<5} {f['status']:<9} min clearance {clr:>8}  "
                             f"{f['command']}{why}")
            if len(fails) > TABLE_FAILURES:
                lines.append(f"  ... and {len(fails) - TABLE_FAILURES} more in {REPORT_FILE}")
        lines.append("")
        lines.append(f"rows: {self.out / ROWS_FILE}; report: {self.out / REPORT_FILE}, "
                     f"{self.out / PLOT_FILE}")
        return "\n".join(lines)


def _plot(path: Path, rows: Sequence[Mapping[str, Any]], name: str, r_a: float) -> None:
    """Histograms of minimum clearance and settle time (matplotlib Agg canvas, atomic)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 4.0), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    clr = [r["min_clearance"] for r in rows if r["min_clearance"] is not None]
    settle = [r["settle_time"] for r in rows if r["settle_time"] is not None]
    for ax, vals, label, title in (
        (ax1, clr, "minimum clearance (m, pymunk)", "minimum clearance"),
        (ax2, settle, "settle time (s)", "settle time (runs that settled)"),
    ):
        if vals:
            ax.hist(vals, bins=min(30, max(5, len(vals) // 3)), color="#1f77b4")
        else:
            ax.text(0.5, 0.5, "no value", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        ax.set_title(f"{title}: {len(vals)} of {len(rows)} runs", fontsize=10)
    ax1.axvline(0.0, color="#d62728", lw=1.0, label="contact")
    ax1.axvline(r_a, color="#ff7f0e", lw=1.0, ls="--", label="r_a")
    ax1.legend(fontsize=8)
    fig.suptitle(f"sweep {name}: {len(rows)} runs")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")


# --------------------------------------------------------------------------------------
# Backends
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Task:
    text: str
    source: str
    index: int
    seed: int
    fault: Fault | None


#: What a finished future gave: ("row", row) | ("broken", reason) | ("abort", message) |
#: ("interrupt", None).
_Outcome = tuple[str, Any]


class _Backend(Protocol):
    description: str
    slots: int

    def submit(self, task: _Task) -> Any | None: ...
    def wait(self, futures: Sequence[Any]) -> list[Any]: ...
    def wait_all(self, futures: Sequence[Any]) -> None: ...
    def outcome(self, fut: Any, task: _Task) -> _Outcome: ...
    def restart(self) -> None: ...
    def close(self, kill: bool) -> None: ...


def _watch_parent() -> None:
    """Exit the worker as soon as the sweep process is gone (even killed with SIGKILL).

    ``multiprocessing.parent_process().sentinel`` (spawn and forkserver children) becomes
    ready when the parent's end of the pipe closes, i.e. when the parent dies.
    """
    parent = mp.parent_process()
    if parent is None:  # pragma: no cover - pool workers always have one
        return
    wait_for([parent.sentinel])
    os._exit(1)


def _worker_init() -> None:
    """Pool worker setup: Ctrl-C is the parent's business; die with the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, daemon=True, name="rectform-watch-parent").start()


def _ping() -> None:
    """No-op task: proves a new pool's workers start."""


def _mp_context() -> mp.context.BaseContext:
    """forkserver (preloading this module, so new workers start warm) where available,
    else spawn; fork is never used (pymunk / BLAS threads)."""
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(["sim.sweep"])
        return ctx
    return mp.get_context("spawn")


class _PoolBackend:
    """A local ProcessPoolExecutor, rebuilt when a worker dies."""

    def __init__(self, workers: int) -> None:
        self.slots = workers
        self.description = f"local pool of {workers} worker process{'es' * (workers > 1)}"
        self._ctx = _mp_context()
        self._pool = self._new()

    def _new(self) -> cf.ProcessPoolExecutor:
        """A new pool, checked with a no-op task: a pool whose workers cannot even start
        (e.g. a script without ``if __name__ == "__main__":``) aborts the sweep instead of
        marking every run as crashed."""
        pool = cf.ProcessPoolExecutor(self.slots, mp_context=self._ctx,
                                      initializer=_worker_init)
        try:
            pool.submit(_ping).result()
        except BrokenProcessPool:
            pool.shutdown(wait=True, cancel_futures=True)
            raise SweepAborted("the local worker processes cannot start (see their errors "
                               "above; scripts using sim.sweep need "
                               "'if __name__ == \"__main__\":')") from None
        return pool

    def submit(self, task: _Task) -> cf.Future[dict[str, Any]] | None:
        try:
            return self._pool.submit(run_task, task.text, task.source, task.index, task.seed,
                                     task.fault)
        except BrokenProcessPool:
            return None

    def wait(self, futures: Sequence[Any]) -> list[Any]:
        done, _ = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return sorted(done, key=futures.index)

    def wait_all(self, futures: Sequence[Any]) -> None:
        cf.wait(futures)

    def outcome(self, fut: Any, task: _Task) -> _Outcome:
        try:
            return "row", fut.result()
        except BrokenProcessPool:
            return "broken", "its worker process died (BrokenProcessPool), also when run alone"
        except KeyboardInterrupt:
            return "interrupt", None
        except Exception as exc:  # e.g. an unpicklable result: the run's own fault
            return "row", failed_row(task.index, task.seed, "error",
                                     f"{type(exc).__name__}: {exc}")

    def restart(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = self._new()

    def close(self, kill: bool) -> None:
        if kill:  # do not wait for the runs in flight (they are redone on resume)
            procs = getattr(self._pool, "_processes", None) or {}
            for proc in list(procs.values()):
                proc.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)


class _DaskBackend:
    """A Dask distributed cluster reached through its scheduler."""

    def __init__(self, address: str, workers: int | None, runs: int) -> None:
        try:
            from distributed import Client, as_completed
            from distributed.comm import parse_address
            from distributed.comm.registry import get_backend
        except ImportError:
            raise SweepError("--scheduler needs dask.distributed: pip install "
                             "'rectform[cluster]'") from None
        try:
            get_backend(parse_address(address)[0])
        except ValueError as exc:
            raise SweepError(f"--scheduler: got {address!r}; allowed: an address such as "
                             f"tcp://host:8786 ({exc})") from None
        try:
            self._client = Client(address, timeout="20s", set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(f"cannot connect to the Dask scheduler at {address!r}: "
                             f"{exc}") from None
        self._done = as_completed(loop=self._client.loop)
        self._futures: list[Any] = []
        self.slots = workers if workers is not None else runs
        self.description = f"Dask scheduler {address}" + (
            f" ({workers} runs in flight at most)" if workers is not None else "")

    def submit(self, task: _Task) -> Any:
        fut = self._client.submit(run_task, task.text, task.source, task.index, task.seed,
                                  task.fault, pure=False)
        self._futures.append(fut)
        self._done.add(fut)
        return fut

    def wait(self, futures: Sequence[Any]) -> list[Any]:
        return list(self._done.next_batch(block=True))

    def wait_all(self, futures: Sequence[Any]) -> None:  # pragma: no cover - never broken
        pass

    def outcome(self, fut: Any, task: _Task) -> _Outcome:
        from distributed import KilledWorker
        try:
            return "row", fut.result()
        except KilledWorker as exc:
            return "row", failed_row(task.index, task.seed, "crashed",
                                     f"its Dask worker died running it (KilledWorker: {exc})")
        except (cf.CancelledError, asyncio.CancelledError, OSError, TimeoutError) as exc:
            return "abort", (f"the Dask cluster lost run {task.index} "
                             f"({type(exc).__name__}: {exc})")
        except KeyboardInterrupt:
            return "interrupt", None
        except Exception as exc:
            return "row", failed_row(task.index, task.seed, "error",
                                     f"{type(exc).__name__}: {exc}")

    def restart(self) -> None:  # pragma: no cover - Dask replaces dead workers itself
        pass

    def close(self, kill: bool) -> None:
        try:
            if kill and self._futures:
                self._client.cancel(self._futures)
        finally:
            self._client.close()


def _execute(backend: _Backend, tasks: Sequence[_Task],
             on_row: Callable[[dict[str, Any]], None]) -> None:
    """Run ``tasks`` on ``backend``, calling ``on_row`` with each row as it finishes.

    At most ``backend.slots`` tasks are in flight. When the pool breaks, every task in flight
    is settled, the pool is rebuilt, and the tasks that broke are retried alone: one that
    breaks the pool again while alone is recorded as crashed.
    """
    pending: deque[_Task] = deque(tasks)
    suspects: deque[_Task] = deque()
    inflight: dict[Any, tuple[_Task, bool]] = {}

    def settle(fut: Any) -> bool:
        task, alone = inflight.pop(fut)
        kind, value = backend.outcome(fut, task)
        if kind == "row":
            on_row(value)
        elif kind == "broken":
            if alone:
                on_row(failed_row(task.index, task.seed, "crashed", value))
            else:
                suspects.append(task)
            return True
        elif kind == "interrupt":
            raise KeyboardInterrupt
        else:
            raise SweepAborted(value)
        return False

    while pending or suspects or inflight:
        broken = False
        if suspects:
            if not inflight:
                task = suspects.popleft()
                fut = backend.submit(task)
                if fut is None:
                    suspects.appendleft(task)
                    broken = True
                else:
                    inflight[fut] = (task, True)
        else:
            while pending and len(inflight) < backend.slots:
                task = pending.popleft()
                fut = backend.submit(task)
                if fut is None:
                    pending.appendleft(task)
                    broken = True
                    break
                inflight[fut] = (task, False)
        if inflight:
            for fut in backend.wait(list(inflight)):
                broken |= settle(fut)
        if broken:
            rest = list(inflight)
            backend.wait_all(rest)
            for fut in rest:
                settle(fut)
            backend.restart()


# --------------------------------------------------------------------------------------
# The sweep
# --------------------------------------------------------------------------------------


def _check_int(name: str, value: Any, *, optional: bool = False) -> None:
    if value is None and optional:
        return
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise SweepError(f"{name}: got {value!r}; allowed: an integer >= 1")


def _digest(scenario: Scenario) -> str:
    text = json.dumps(scenario.model_dump(mode="json", warnings=False), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _probe(scenario: Scenario, base: int, runs: int,
           log: Callable[[str], None]) -> Setup:
    """Build the first run seeds in the parent; refuse a scenario none of them can build."""
    errors: list[ScenarioError] = []
    first: Setup | None = None
    seen: set[str] = set()
    for k in range(min(runs, PROBE_RUNS)):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ScenarioWarning)
            try:
                setup = scenario.build(seed=run_seed(base, k))
            except ScenarioError as exc:
                errors.append(exc)
                continue
        for w in caught:
            if issubclass(w.category, ScenarioWarning) and str(w.message) not in seen:
                seen.add(str(w.message))
                log(f"warning: {scenario.source}: {w.message} (run {k})")
        if first is None:
            first = setup
    if first is None:
        raise SweepError(f"{errors[0]}\n(none of the first {len(errors)} runs gives a valid "
                         "scenario; no run was started)")
    if errors:
        log(f"warning: {len(errors)} of the first {min(runs, PROBE_RUNS)} runs give invalid "
            f"scenarios (they are recorded as failed), e.g. {errors[0].issues[0]}")
    return first


def _existing_rows(out: Path, meta: Mapping[str, Any],
                   base: int) -> tuple[dict[int, dict[str, Any]], int]:
    """Check (reading only) that ``out`` can hold this sweep; the rows already done there
    and the number of damaged lines of its ``runs.jsonl``."""
    if out.exists() and not out.is_dir():
        raise SweepError(f"--out {out}: exists and is not a folder")
    meta_path, rows_path = out / META_FILE, out / ROWS_FILE
    if meta_path.exists():
        try:
            old = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise SweepError(f"{meta_path}: unreadable ({exc}); remove it or use another "
                             "--out") from None
        if old.get("scenario_sha256") != meta["scenario_sha256"]:
            raise SweepError(
                f"{out} holds runs of a different scenario ({old.get('source')!r}, seed "
                f"{old.get('seed')}; the content differs from {meta['source']!r}); use "
                "another --out or remove the folder")
    try:
        rows, dropped = read_rows(rows_path)
    except OSError as exc:
        raise SweepError(f"{rows_path}: unreadable ({exc})") from None
    for k, r in rows.items():
        if r["seed"] != run_seed(base, k):
            raise SweepError(
                f"{rows_path}: run {k} has seed {r['seed']}, but this sweep gives it "
                f"{run_seed(base, k)} (another scenario seed?); use another --out")
    return rows, dropped


def _commit_out(out: Path, meta: Mapping[str, Any], rows: Mapping[int, Mapping[str, Any]],
                dropped: int, log: Callable[[str], None]) -> None:
    """Write ``meta.json`` (first time) and drop the damaged lines of ``runs.jsonl``."""
    rows_path = out / ROWS_FILE
    if dropped:
        log(f"note: {rows_path}: ignored {dropped} truncated or damaged line(s); those runs "
            "are done again")
        _rewrite_rows(rows_path, sorted(rows.values(), key=lambda r: r["index"]))
    if not (out / META_FILE).exists():
        with atomic_path(out / META_FILE) as tmp:
            tmp.write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")


def sweep(path: str | os.PathLike[str], runs: int, *, workers: int | None = None,
          scheduler: str | None = None, out: str | os.PathLike[str] | None = None,
          progress: bool = False, log: Callable[[str], None] | None = None,
          faults: Mapping[int, Fault] | None = None) -> SweepReport:
    """Run a scenario ``runs`` times with seeds :func:`run_seed` and report.

    Parameters
    ----------
    path : path
        The scenario file (usually with a ``randomize:`` block).
    runs : int
        Number of runs, >= 1 (runs 0 .. runs - 1).
    workers : int, optional
        Local pool size (default ``os.cpu_count()``); with ``scheduler``, the most runs in
        flight at once (default: all).
    scheduler : str, optional
        Dask scheduler address (``tcp://host:8786``): run on that cluster instead.
    out : path, optional
        Output folder (default ``sweeps/<scenario name>``); rows already in its
        ``runs.jsonl`` are reused (resume).
    progress : bool
        Show a progress bar (only when stdout is a terminal and tqdm is installed).
    log : callable, optional
        Receives warnings and notes (one line each); default: discarded.
    faults : mapping of int to {"raise", "exit"}, optional
        For tests only: run index -> fault passed explicitly to :func:`run_task`.

    Returns
    -------
    SweepReport
        Also written to ``out/sweep.json`` and ``out/sweep.png``.

    Raises
    ------
    SweepError
        Invalid options, unreadable or invalid scenario, a ``randomize:`` block none of the
        first runs can draw, or an ``out`` holding another sweep; raised before any run.
    SweepInterrupted
        Ctrl-C; the finished rows are kept.
    SweepAborted
        The Dask cluster lost runs, or local workers cannot start; the finished rows are
        kept.

    Notes
    -----
    The local pool starts worker processes (forkserver or spawn): a script calling
    :func:`sweep` needs the usual ``if __name__ == "__main__":`` guard.
    """
    wall0 = time.perf_counter()
    say = log or (lambda _msg: None)
    _check_int("--runs", runs)
    _check_int("--workers", workers, optional=True)
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
        raise SweepError(f"--scheduler: got {scheduler!r}; allowed: an address such as "
                         "tcp://host:8786")
    faults = dict(faults or {})
    for k, f in faults.items():
        if f not in ("raise", "exit"):
            raise SweepError(f"faults[{k}]: got {f!r}; allowed: 'raise' or 'exit'")
    runs = int(runs)
    src = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
        scenario = loads(text, src)
    except OSError as exc:
        raise SweepError(f"{src}: cannot read the file: {exc}") from None
    except ScenarioError as exc:
        raise SweepError(str(exc)) from None
    base = scenario.seed
    first = _probe(scenario, base, runs, say)
    if scenario.randomize is None:
        say(f"note: {src} has no randomize: block; runs differ only through their seeds")
    tolerance = scenario.expect.formation_error_below or DEFAULT_FORMATION_TOLERANCE
    out_dir = Path(out) if out is not None else Path("sweeps") / first.name
    meta = {"scenario": first.name, "source": src, "seed": base,
            "scenario_sha256": _digest(scenario)}
    rows, dropped = _existing_rows(out_dir, meta, base)
    extra = sum(1 for k in rows if k >= runs)
    resumed = sum(1 for k in rows if k < runs)
    todo = [_Task(text, src, k, run_seed(base, k), faults.get(k))
            for k in range(runs) if k not in rows]
    backend: _Backend | None = None
    if todo:  # the last check of the input: the cluster must answer
        if scheduler is not None:
            backend = _DaskBackend(scheduler, workers, len(todo))
        else:
            backend = _PoolBackend(min(workers or os.cpu_count() or 1, len(todo)))
    description = backend.description if backend is not None else "nothing to run"
    clean = False
    writer: _RowWriter | None = None
    bar = None
    try:
        _commit_out(out_dir, meta, rows, dropped, say)
        if extra:
            say(f"note: {out_dir / ROWS_FILE} has {extra} row(s) of runs >= {runs}; they stay "
                "there but are not in this report")
        if resumed:
            say(f"note: resuming: {resumed} of {runs} runs already done in "
                f"{out_dir / ROWS_FILE}")
        writer = _RowWriter(out_dir / ROWS_FILE)
        bar = _bar(progress, runs, resumed, first.name)
        failures = sum(1 for k, r in rows.items() if k < runs and not r["passed"])

        def on_row(row: dict[str, Any]) -> None:
            nonlocal failures
            assert writer is not None
            writer.write(row)
            rows[row["index"]] = row
            failures += not row["passed"]
            if bar is not None:
                bar.set_postfix(failed=failures, refresh=False)
                bar.update(1)

        if backend is not None:
            _execute(backend, todo, on_row)
        clean = True
    except KeyboardInterrupt:
        done = sum(1 for k in rows if k < runs)
        raise SweepInterrupted(out_dir / ROWS_FILE, done, runs) from None
    finally:
        if writer is not None:
            writer.close()
        if bar is not None:
            bar.close()
        if backend is not None:
            backend.close(kill=not clean)

    final = tuple(rows[k] for k in range(runs))
    data = {
        "scenario": first.name,
        "source": src,
        "seed": base,
        "seed_rule": "int(numpy.random.SeedSequence([seed, index]).generate_state(1)[0])",
        "runs": runs,
        "resumed": resumed,
        "backend": description,
        "formation_tolerance": tolerance,
        "audit_radius": first.clearance_radius,
        **_aggregate(final, tolerance, src),
        "wall_time": time.perf_counter() - wall0,
        "files": {"rows": ROWS_FILE, "histogram": PLOT_FILE},
    }
    _plot(out_dir / PLOT_FILE, final, first.name, first.gains.r_a)
    with atomic_path(out_dir / REPORT_FILE) as tmp:
        tmp.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return SweepReport(data=data, rows=final, out=out_dir)


def _bar(progress: bool, total: int, initial: int, name: str) -> Any:
    if not progress or not sys.stdout.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, initial=initial, desc=name, unit="run")


def main(args: argparse.Namespace) -> int:
    """``rectform sweep``: run, print the table, return the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        ``file``, ``runs``, ``workers``, ``scheduler``, ``out``, ``no_progress``.

    Returns
    -------
    int
        0 every run passed, 1 some failed (or the cluster lost runs), 2 invalid input,
        130 interrupted.
    """
    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    try:
        report = sweep(args.file, args.runs, workers=args.workers, scheduler=args.scheduler,
                       out=args.out, progress=not args.no_progress, log=log)
    except SweepError as exc:
        log(f"error: {exc}")
        return EXIT_INVALID
    except SweepInterrupted as exc:
        log(f"{exc}; rerun the same command to resume")
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        log("interrupted before any run")
        return EXIT_INTERRUPTED
    except SweepAborted as exc:
        log(f"error: {exc}; the finished runs are kept, rerun the same command to resume")
        return EXIT_FAILED
    print(report.table(), flush=True)
    return report.exit_code
