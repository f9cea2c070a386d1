"""One run of a batch as a worker executes it (local process or Dask), and the task list.

A task carries the scenario *text*, not its path, so a Dask worker needs rectform installed
but no shared file system.
"""

from __future__ import annotations

import contextlib
import functools
import time
import warnings
from collections.abc import Callable, Container, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from controllers.determinism import state
from sim.batch.rows import drawn_values, failed_row, row_from_summary, run_seed
from sim.pipeline.runner import run
from sim.scenario import INAPPLICABLE, Scenario, ScenarioError, ScenarioWarning, loads

__all__ = ["Task", "add_draw", "guarded_row", "make_tasks", "run_task", "work"]

@dataclass(frozen=True)
class Task:
    """What a worker needs for one run: the scenario text, its source, index and seed."""

    text: str
    source: str
    index: int
    seed: int


def make_tasks(text: str, source: str, base: int, runs: int,
               done: Container[int]) -> list[Task]:
    """The tasks of runs ``0 .. runs - 1`` not in ``done``, with seeds :func:`run_seed`."""
    return [Task(text, source, k, run_seed(base, k)) for k in range(runs) if k not in done]


def run_task(text: str, source: str, index: int, seed: int) -> dict[str, Any]:
    """One run of a sweep.

    Parameters
    ----------
    text : str
        The scenario file's YAML text.
    source : str
        Its path as given (error messages, and the scenario name when it has no ``name:``).
    index, seed : int
        Run index and seed (:func:`~sim.batch.rows.run_seed`).

    Returns
    -------
    dict
        The row (:func:`~sim.batch.rows.row_from_summary` or
        :func:`~sim.batch.rows.failed_row`). Every exception of the run becomes a failed
        row; only KeyboardInterrupt propagates (without its payload).
    """
    drawn: dict[str, float] = {}

    def simulate() -> dict[str, Any]:
        with _quiet():
            setup = _scenario(text, source).build(seed=seed)
            drawn.update(setup.drawn)  # the row of a run that then raises still has its draw
            summary = run(setup).summary
        return row_from_summary(index, seed, summary)

    return guarded_row(index, seed, simulate, drawn)


@functools.lru_cache(maxsize=1)
def _scenario(text: str, source: str) -> Scenario:
    """The validated scenario of a task's text, parsed once per worker process: every task
    of a sweep carries the same text, and its runs can share the model (it is frozen, and
    ``build`` makes each run's setup anew)."""
    return loads(text, source)


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Silence ScenarioWarnings in a run: the parent shows those of the first runs'
    scenarios once, and each row records the run's prediction."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScenarioWarning)
        yield


def guarded_row(index: int, seed: int, body: Callable[[], dict[str, Any]],
             drawn: Mapping[str, float] | None = None) -> dict[str, Any]:
    """``body()``, with every exception but KeyboardInterrupt turned into a failed row
    (carrying ``drawn``, what was drawn before the failure, and this process's CPU target)."""
    t0 = time.perf_counter()
    try:
        return body()
    except KeyboardInterrupt:
        raise KeyboardInterrupt(f"run {index} interrupted") from None
    except ScenarioError as exc:
        status = (INAPPLICABLE if any(i.code == INAPPLICABLE for i in exc.issues)
                  else "invalid")
        return failed_row(index, seed, status, str(exc), time.perf_counter() - t0, drawn,
                          state())
    except Exception as exc:
        return failed_row(index, seed, "error", f"{type(exc).__name__}: {exc}",
                          time.perf_counter() - t0, drawn, state())


def add_draw(scenario: Scenario, row: dict[str, Any]) -> None:
    """Give a crashed run's row its draw, rebuilt in the parent from the seed (the worker
    died with it); other rows already carry theirs."""
    if row["status"] != "crashed" or row["drawn"]:
        return
    try:
        with _quiet():
            row["drawn"] = drawn_values(scenario.build(seed=row["seed"]).drawn)
    except ScenarioError:  # pragma: no cover - a crashed run had a valid draw
        pass


def work(task: Task) -> dict[str, Any]:
    """The function a worker calls: :func:`run_task` of ``task``."""
    return run_task(task.text, task.source, task.index, task.seed)
