"""The task loop of a batch: keep the backend busy, record each row as it finishes, survive
dead workers, and turn Ctrl-C into :class:`~sim.batch.errors.BatchInterrupted`.

At most ``backend.slots`` tasks are in flight. When a local worker dies the pool breaks:
every task in flight is settled, the pool is rebuilt, and the tasks that were in flight are
retried one at a time; one that breaks the pool again while alone is recorded as crashed.
"""

from __future__ import annotations

import sys
from collections import deque
from collections.abc import Callable, MutableMapping, Sequence
from pathlib import Path
from typing import Any

from sim.batch.backends import Backend
from sim.batch.errors import BatchAborted, BatchInterrupted
from sim.batch.rows import ROWS_FILE, RowWriter, failed_row
from sim.batch.task import Task

__all__ = ["collect", "execute", "progress_bar"]


class _Loop:
    """The state of :func:`execute`: tasks not started, suspects of a broken pool (retried
    alone) and futures in flight (each with its task and whether it runs alone)."""

    def __init__(self, backend: Backend, tasks: Sequence[Task],
                 on_row: Callable[[dict[str, Any]], None]) -> None:
        self.backend, self.on_row = backend, on_row
        self.pending: deque[Task] = deque(tasks)
        self.suspects: deque[Task] = deque()
        self.inflight: dict[Any, tuple[Task, bool]] = {}

    def settle(self, fut: Any) -> bool:
        """Record what ``fut`` gave; True when it broke the pool."""
        task, alone = self.inflight.pop(fut)
        kind, value = self.backend.outcome(fut, task)
        if kind == "row":
            self.on_row(value)
        elif kind == "broken":
            if alone:
                self.on_row(failed_row(task.index, task.seed, "crashed", value))
            else:
                self.suspects.append(task)
            return True
        elif kind == "interrupt":
            raise KeyboardInterrupt
        else:
            raise BatchAborted(value)
        return False

    def fill(self) -> bool:
        """Submit what may run now (one suspect alone, else pending tasks up to the slots);
        True when the pool is broken."""
        if self.suspects:
            if not self.inflight:
                task = self.suspects.popleft()
                fut = self.backend.submit(task)
                if fut is None:
                    self.suspects.appendleft(task)
                    return True
                self.inflight[fut] = (task, True)
            return False
        while self.pending and len(self.inflight) < self.backend.slots:
            task = self.pending.popleft()
            fut = self.backend.submit(task)
            if fut is None:
                self.pending.appendleft(task)
                return True
            self.inflight[fut] = (task, False)
        return False

    def recover(self) -> None:
        """After a break: settle every task in flight, then rebuild the pool."""
        rest = list(self.inflight)
        self.backend.wait_all(rest)
        for fut in rest:
            self.settle(fut)
        self.backend.restart()


def execute(backend: Backend, tasks: Sequence[Task],
            on_row: Callable[[dict[str, Any]], None]) -> None:
    """Run ``tasks`` on ``backend``, calling ``on_row`` with each row as it finishes.

    Raises
    ------
    KeyboardInterrupt
        Ctrl-C (also when a worker reports one).
    BatchAborted
        The backend lost runs (the Dask cluster went away).
    """
    loop = _Loop(backend, tasks, on_row)
    while loop.pending or loop.suspects or loop.inflight:
        broken = loop.fill()
        if loop.inflight:
            for fut in backend.wait(list(loop.inflight)):
                broken |= loop.settle(fut)
        if broken:
            loop.recover()


def run_rows(backend: Backend, tasks: Sequence[Task],
             on_row: Callable[[dict[str, Any]], None] | None = None) -> dict[int, dict[str, Any]]:
    """:func:`execute` ``tasks`` on ``backend`` and close it (killing its workers unless every
    task finished); every row by task index, ``on_row`` called with each as it comes."""
    rows: dict[int, dict[str, Any]] = {}

    def keep(row: dict[str, Any]) -> None:
        rows[int(row["index"])] = row
        if on_row is not None:
            on_row(row)

    clean = False
    try:
        execute(backend, tasks, keep)
        clean = True
    finally:
        backend.close(kill=not clean)
    return rows


def progress_bar(progress: bool, total: int, initial: int, name: str) -> Any:
    """A tqdm bar when asked for, stdout is a terminal and tqdm is installed, else None."""
    if not progress or not sys.stdout.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, initial=initial, desc=name, unit="run")


def collect(backend: Backend | None, tasks: Sequence[Task],
            rows: MutableMapping[int, dict[str, Any]], runs: int, out: Path,
            bar: Any = None,
            complete: Callable[[dict[str, Any]], None] | None = None) -> None:
    """Run ``tasks``, appending each finished row to ``out/runs.jsonl`` and to ``rows``.

    Parameters
    ----------
    backend : Backend or None
        Where to run (None: nothing to run).
    tasks : sequence of Task
        The runs still to do.
    rows : mutable mapping of int to dict
        The rows done so far, by index; completed in place.
    runs : int
        Runs asked for (``rows`` may hold indices beyond, from a longer earlier sweep).
    out : pathlib.Path
        The output folder.
    bar : tqdm or None
        Progress bar to advance (the caller closes it).
    complete : callable, optional
        Called with each row before it is recorded (may fill it in).

    Raises
    ------
    BatchInterrupted
        Ctrl-C; every row finished before it is in ``runs.jsonl``.
    BatchAborted
        The backend lost runs.
    """
    writer = RowWriter(out / ROWS_FILE)
    failures = sum(1 for k, r in rows.items() if k < runs and not r["passed"])

    def on_row(row: dict[str, Any]) -> None:
        nonlocal failures
        if complete is not None:
            complete(row)
        writer.write(row)
        rows[row["index"]] = row
        failures += not row["passed"]
        if bar is not None:
            bar.set_postfix(failed=failures, refresh=False)
            bar.update(1)

    try:
        if backend is not None:
            execute(backend, tasks, on_row)
    except KeyboardInterrupt:
        done = sum(1 for k in rows if k < runs)
        raise BatchInterrupted(out / ROWS_FILE, done, runs) from None
    finally:
        writer.close()
