"""Dask workers whose processes run at the baseline CPU target: ``rectform worker SCHEDULER``.

numpy fixes its SIMD dispatch and OpenBLAS its thread count when numpy is imported, and a
plain ``dask worker`` imports numpy before it ever runs a rectform task: its runs then
differ from the local pool's in the last bits (controllers/determinism.py). Two ways start
workers that agree with the pool bit for bit:

- ``rectform worker SCHEDULER``: sets the variables of
  :func:`controllers.determinism.apply` and becomes ``dask worker`` (the same process),
  whose processes inherit them;
- ``dask worker --preload-nanny sim.batch.worker SCHEDULER``: the nanny imports this module
  (which sets the variables) before it spawns the worker processes.

Either way every worker process also loads this module as a preload (:func:`dask_setup`),
which logs a warning when its process is not limited all the same.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from importlib.util import find_spec
from typing import Any

from controllers.determinism import state
from sim.batch.errors import BatchError
from sim.core.arguments import check_count
from sim.core.errors import ExitCode

__all__ = ["add_parser", "command", "dask_setup", "main"]

#: This module, as ``dask worker --preload`` and ``--preload-nanny`` name it.
PRELOAD = __name__
_log = logging.getLogger("distributed.worker")


def command(scheduler: str, nworkers: int, nthreads: int) -> list[str]:
    """The ``dask worker`` command ``rectform worker`` becomes."""
    return [sys.executable, "-m", "distributed.cli.dask_worker", scheduler,
            "--nworkers", str(nworkers), "--nthreads", str(nthreads), "--preload", PRELOAD]


def dask_setup(worker: Any) -> None:
    """Dask's preload hook, in every worker process (and the nanny, with
    ``--preload-nanny``): warn in the worker's log when a worker process is not limited
    (the nanny runs no task; importing this module set the variables it passes on)."""
    from distributed import Nanny

    if isinstance(worker, Nanny):
        return
    det = state()
    if not det["limited"]:
        _log.warning("rectform: this process is not held to the baseline CPU target (%s); "
                     "its runs may differ in the last bits from a local pool's. Start it "
                     "with 'rectform worker SCHEDULER' (docs/sweeps.md)", det)


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``rectform worker``'s arguments."""
    w = sub.add_parser("worker", help="start a Dask worker whose processes give the local "
                       "pool's bits (docs/sweeps.md)")
    w.add_argument("scheduler", help="the Dask scheduler's address, e.g. tcp://host:8786")
    w.add_argument("--nworkers", type=int, default=1, help="worker processes (default 1)")
    w.add_argument("--nthreads", type=int, default=1,
                   help="threads per worker process (default 1: runs hold the GIL)")
    w.set_defaults(func=main)


def _check(args: argparse.Namespace) -> None:
    for name in ("nworkers", "nthreads"):
        check_count(f"--{name}", getattr(args, name), BatchError)
    if find_spec("distributed") is None:
        raise BatchError("rectform worker needs dask.distributed: pip install "
                         "'rectform[cluster]'")
    from sim.batch.backends import check_address  # the pool's imports: not for --help
    check_address(args.scheduler, "scheduler")


def main(args: argparse.Namespace) -> int:
    """Check the arguments, then become ``dask worker`` with the baseline CPU target in
    its environment (returns only on invalid input: exit code 2)."""
    from sim.batch.cli import run_command

    def body() -> int:
        _check(args)
        sys.stdout.flush()
        sys.stderr.flush()
        # importing rectform applied the variables to os.environ, which the exec passes on
        cmd = command(args.scheduler, args.nworkers, args.nthreads)
        os.execv(cmd[0], cmd)
        return ExitCode.FAILED  # pragma: no cover - execv does not return

    return run_command(body, interrupted="interrupted")
