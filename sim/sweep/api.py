"""``sweep()``: check the input, plan the runs (resuming an earlier sweep), execute, report."""

from __future__ import annotations

import functools
import os
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sim.batch.backends import Backend, make_backend
from sim.batch.errors import BatchError
from sim.batch.execute import collect, progress_bar
from sim.batch.rows import (
    ROWS_FILE,
    commit_out,
    digest,
    existing_rows,
    run_seed,
    unlimited_warning,
)
from sim.batch.task import Task, add_draw, make_tasks
from sim.core.arguments import MOST_RUNS, check_count
from sim.core.provenance import provenance
from sim.scenario import Scenario, ScenarioError, ScenarioWarning, Setup, loads
from sim.sweep.plot import plot, preload
from sim.sweep.report import (
    DEFAULT_FORMATION_TOLERANCE,
    PLOT_FILE,
    REPORT_FILE,
    SweepReport,
    aggregate,
    write_report,
)

__all__ = ["PROBE_RUNS", "sweep"]

#: Run seeds built in the parent before any run; if all are invalid the sweep is refused.
PROBE_RUNS = 5
_SEED_RULE = "int(numpy.random.SeedSequence([seed, index]).generate_state(1)[0])"


@dataclass(frozen=True)
class _Plan:
    """A checked sweep, before any run: the scenario, its first valid draw, the output
    folder with the rows it already holds (``rows`` is then completed in place as the runs
    finish; ``resumed`` counts those of runs ``< runs`` found there), and the tasks to do."""

    text: str
    source: str
    scenario: Scenario
    first: Setup
    runs: int
    out: Path
    meta: dict[str, Any]
    rows: dict[int, dict[str, Any]]
    dropped: int
    resumed: int
    todo: list[Task]


def sweep(path: str | os.PathLike[str], runs: int, *, workers: int | None = None,
          scheduler: str | None = None, out: str | os.PathLike[str] | None = None,
          progress: bool = False, log: Callable[[str], None] | None = None) -> SweepReport:
    """Run a scenario ``runs`` times with seeds :func:`~sim.batch.rows.run_seed` and report.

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

    Returns
    -------
    SweepReport
        Also written to ``out/sweep.json`` and ``out/sweep.png``.

    Raises
    ------
    BatchError
        Invalid options, unreadable or invalid scenario, a ``randomize:`` block none of the
        first runs can draw, or an ``out`` holding another sweep; raised before any run.
    BatchInterrupted
        Ctrl-C; the finished rows are kept.
    BatchAborted
        The Dask cluster lost runs, or local workers cannot start; the finished rows are
        kept.

    Notes
    -----
    The local pool starts worker processes (forkserver or spawn): a script calling
    :func:`sweep` needs the usual ``if __name__ == "__main__":`` guard.
    """
    wall0 = time.perf_counter()
    say = log or (lambda _msg: None)
    _check_options(runs, workers, scheduler)
    plan = _plan(path, int(runs), out, say)
    matplotlib = preload()
    backend: Backend | None = None
    if plan.todo:  # the last check of the input: the cluster must answer
        backend = make_backend(scheduler, workers, len(plan.todo))
    description = backend.description if backend is not None else "nothing to run"
    _execute(plan, backend, progress, say)
    final = tuple(plan.rows[k] for k in range(plan.runs))
    data = _report_data(plan, final, description)
    data["wall_time"] = time.perf_counter() - wall0
    data["files"] = {"rows": ROWS_FILE, "histogram": PLOT_FILE}
    warning = unlimited_warning(final)
    if warning is not None:
        say(warning)
    matplotlib.join()
    plot(plan.out / PLOT_FILE, final, plan.first.name, plan.first.gains.r_a,
         data["by_parameter"])
    write_report(plan.out / REPORT_FILE, data)
    return SweepReport(data=data, rows=final, out=plan.out)


def _check_options(runs: Any, workers: Any, scheduler: Any) -> None:
    check_count("--runs", runs, BatchError, most=MOST_RUNS)
    check_count("--workers", workers, BatchError, optional=True)
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
        raise BatchError(f"--scheduler: got {scheduler!r}; allowed: an address such as "
                         "tcp://host:8786")


def _load(path: str | os.PathLike[str]) -> tuple[str, Scenario]:
    """The scenario file's text and its validated content."""
    try:
        text = Path(path).read_text(encoding="utf-8")
        return text, loads(text, str(path))
    except OSError as exc:
        raise BatchError(f"{path}: cannot read the file: {exc}") from None
    except ScenarioError as exc:
        raise BatchError(str(exc)) from None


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
        raise BatchError(f"{errors[0]}\n(none of the first {len(errors)} runs gives a valid "
                         "scenario; no run was started)")
    if errors:
        log(f"warning: {len(errors)} of the first {min(runs, PROBE_RUNS)} runs give invalid "
            f"scenarios (they are recorded as failed), e.g. {errors[0].issues[0]}")
    return first


def _plan(path: str | os.PathLike[str], runs: int, out: str | os.PathLike[str] | None,
          log: Callable[[str], None]) -> _Plan:
    """Check the scenario and the output folder (reading only) and list the runs to do."""
    src = str(path)
    text, scenario = _load(path)
    base = scenario.seed
    first = _probe(scenario, base, runs, log)
    if scenario.randomize is None:
        log(f"note: {src} has no randomize: block; runs differ only through their seeds")
    out_dir = Path(out) if out is not None else Path("sweeps") / first.name
    meta = {"scenario": first.name, "source": src, "seed": base,
            "scenario_sha256": digest(scenario)}
    rows, dropped = existing_rows(out_dir, meta, base)
    todo = make_tasks(text, src, base, runs, rows)
    resumed = sum(1 for k in rows if k < runs)
    return _Plan(text, src, scenario, first, runs, out_dir, meta, rows, dropped, resumed, todo)


def _execute(plan: _Plan, backend: Backend | None, progress: bool,
             log: Callable[[str], None]) -> None:
    """Commit the output folder, run the tasks, and release the backend (killing its
    workers unless every task finished)."""
    clean = False
    bar = None
    try:
        commit_out(plan.out, plan.meta, plan.rows, plan.dropped, log)
        extra = sum(1 for k in plan.rows if k >= plan.runs)
        if extra:
            log(f"note: {plan.out / ROWS_FILE} has {extra} row(s) of runs >= {plan.runs}; "
                "they stay there but are not in this report")
        if plan.resumed:
            log(f"note: resuming: {plan.resumed} of {plan.runs} runs already done in "
                f"{plan.out / ROWS_FILE}")
        bar = progress_bar(progress, plan.runs, plan.resumed, plan.first.name)
        collect(backend, plan.todo, plan.rows, plan.runs, plan.out, bar,
                complete=functools.partial(add_draw, plan.scenario))
        clean = True
    finally:
        if bar is not None:
            bar.close()
        if backend is not None:
            backend.close(kill=not clean)


def _report_data(plan: _Plan, rows: Sequence[Mapping[str, Any]],
                 description: str) -> dict[str, Any]:
    """The content of ``sweep.json`` but its ``wall_time`` and ``files``."""
    tolerance = plan.scenario.expect.formation_error_below or DEFAULT_FORMATION_TOLERANCE
    return {
        "scenario": plan.first.name,
        "source": plan.source,
        "seed": plan.scenario.seed,
        "seed_rule": _SEED_RULE,
        "runs": plan.runs,
        "resumed": plan.resumed,
        "backend": description,
        "formation_tolerance": tolerance,
        "audit_radius": plan.first.clearance_radius,
        **aggregate(rows, tolerance, plan.source),
        **provenance(),
    }
