"""Where the runs of a batch execute: a local process pool or a Dask distributed cluster.

Both backends take :class:`~sim.batch.task.Task` objects and return futures; the task loop
(:mod:`sim.batch.execute`) asks each finished future for its :data:`Outcome`.

The local pool uses :class:`concurrent.futures.ProcessPoolExecutor` with the ``forkserver``
start method where the platform has it, else ``spawn``; never ``fork`` (pymunk and BLAS
threads). Its workers ignore SIGINT (Ctrl-C is the parent's business) and exit by
themselves when the parent process dies. When a worker dies the pool is rebuilt
(:meth:`PoolBackend.restart`). Dask retries killed tasks itself and reports ``KilledWorker``.
"""

from __future__ import annotations

import asyncio
import concurrent.futures as cf
import multiprocessing as mp
import os
import signal
import threading
from collections.abc import Callable, Sequence
from concurrent.futures.process import BrokenProcessPool
from multiprocessing.connection import wait as wait_for
from typing import Any, Protocol

from sim.batch.errors import BatchAborted, BatchError
from sim.batch.rows import failed_row
from sim.batch.task import Task, work

__all__ = ["PRELOAD", "Backend", "DaskBackend", "Outcome", "PoolBackend", "check_address",
           "make_backend"]

#: What the forkserver imports once for every local worker: the seeded run and its models.
PRELOAD = ("sim.batch.task",)
#: What a finished future gave: ("row", row) | ("broken", reason) | ("abort", message) |
#: ("interrupt", None).
Outcome = tuple[str, Any]


class Backend(Protocol):
    """An execution backend: at most ``slots`` tasks in flight."""

    description: str
    slots: int

    def submit(self, task: Task) -> Any | None:
        """A future of ``work(task)``, or None when the pool is broken."""

    def wait(self, futures: Sequence[Any]) -> list[Any]:
        """Block until some of ``futures`` finish; those, in submission order."""

    def wait_all(self, futures: Sequence[Any]) -> None:
        """Block until all of ``futures`` finish."""

    def outcome(self, fut: Any, task: Task) -> Outcome:
        """What the finished ``fut`` of ``task`` gave."""

    def restart(self) -> None:
        """Replace a broken pool."""

    def close(self, kill: bool) -> None:
        """Release the workers; with ``kill``, without waiting for the runs in flight."""


def make_backend(scheduler: str | None, workers: int | None, runs: int,
                 job: Callable[[Task], dict[str, Any]] = work) -> Backend:
    """The Dask backend when a scheduler address is given, else a local pool of ``workers``
    processes (default ``os.cpu_count()``, at most ``runs``); either calls ``job`` with each
    task."""
    if scheduler is not None:
        return DaskBackend(scheduler, workers, runs, job)
    return PoolBackend(min(workers or os.cpu_count() or 1, runs), job)


# --------------------------------------------------------------------------------------
# Local pool
# --------------------------------------------------------------------------------------


def _watch_parent() -> None:
    """Exit the worker as soon as the parent process is gone (even killed with SIGKILL).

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
    """forkserver (preloading this package, so new workers start warm) where available,
    else spawn; fork is never used (pymunk / BLAS threads)."""
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(list(PRELOAD))
        return ctx
    return mp.get_context("spawn")


class PoolBackend:
    """A local ProcessPoolExecutor, rebuilt when a worker dies.

    ``job`` is the function a worker calls with each task (default :func:`~sim.batch.task.work`;
    another must be a module-level function taking a :class:`~sim.batch.task.Task`, or a
    subclass of it, and returning a row).
    """

    def __init__(self, workers: int, job: Callable[[Task], dict[str, Any]] = work) -> None:
        self.slots = workers
        self._job = job
        self.description = f"local pool of {workers} worker process{'es' * (workers > 1)}"
        self._ctx = _mp_context()
        self._pool = self._new()

    def _new(self) -> cf.ProcessPoolExecutor:
        """A new pool, checked with a no-op task: a pool whose workers cannot even start
        (e.g. a script without ``if __name__ == "__main__":``) aborts the batch instead of
        marking every run as crashed."""
        pool = cf.ProcessPoolExecutor(self.slots, mp_context=self._ctx,
                                      initializer=_worker_init)
        try:
            pool.submit(_ping).result()
        except BrokenProcessPool:
            pool.shutdown(wait=True, cancel_futures=True)
            raise BatchAborted("the local worker processes cannot start (see their errors "
                               "above; scripts running batches need "
                               "'if __name__ == \"__main__\":')") from None
        return pool

    def submit(self, task: Task) -> cf.Future[dict[str, Any]] | None:
        try:
            return self._pool.submit(self._job, task)
        except BrokenProcessPool:
            return None

    def wait(self, futures: Sequence[Any]) -> list[Any]:
        done, _ = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return sorted(done, key=futures.index)

    def wait_all(self, futures: Sequence[Any]) -> None:
        cf.wait(futures)

    def outcome(self, fut: Any, task: Task) -> Outcome:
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


# --------------------------------------------------------------------------------------
# Dask
# --------------------------------------------------------------------------------------


def check_address(address: str, option: str) -> None:
    """Refuse, naming ``option``, a scheduler address dask.distributed (installed) cannot
    dial: a scheme it has no backend for, or a TCP or TLS address without a port."""
    from distributed.comm import get_address_host_port, parse_address
    from distributed.comm.registry import get_backend
    try:
        scheme, _ = parse_address(address)
        get_backend(scheme)
        if scheme in ("tcp", "tls"):
            get_address_host_port(address)
    except ValueError as exc:
        raise BatchError(f"{option}: got {address!r}; allowed: an address such as "
                         f"tcp://host:8786 ({exc})") from None


class DaskBackend:
    """A Dask distributed cluster reached through its scheduler (``rectform[cluster]``)."""

    def __init__(self, address: str, workers: int | None, runs: int,
                 job: Callable[[Task], dict[str, Any]] = work) -> None:
        self._job = job
        try:
            from distributed import Client, as_completed
        except ImportError:
            raise BatchError("--scheduler needs dask.distributed: pip install "
                             "'rectform[cluster]'") from None
        check_address(address, "--scheduler")
        try:
            self._client = Client(address, timeout="20s", set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise BatchError(f"cannot connect to the Dask scheduler at {address!r}: "
                             f"{exc}") from None
        self._done = as_completed(loop=self._client.loop)
        self._futures: list[Any] = []
        self.slots = workers if workers is not None else runs
        self.description = f"Dask scheduler {address}" + (
            f" ({workers} runs in flight at most)" if workers is not None else "")

    def submit(self, task: Task) -> Any:
        fut = self._client.submit(self._job, task, pure=False)
        self._futures.append(fut)
        self._done.add(fut)
        return fut

    def wait(self, futures: Sequence[Any]) -> list[Any]:
        return list(self._done.next_batch(block=True))

    def wait_all(self, futures: Sequence[Any]) -> None:  # pragma: no cover - never broken
        pass

    def outcome(self, fut: Any, task: Task) -> Outcome:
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
