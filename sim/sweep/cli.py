"""``rectform sweep``: run a sweep from parsed arguments, print its table, give the exit code."""

from __future__ import annotations

import argparse

from sim.batch.cli import run_command, stderr
from sim.sweep.api import sweep

__all__ = ["main"]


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
        130 interrupted (:class:`~sim.core.errors.ExitCode`).
    """
    def body() -> int:
        report = sweep(args.file, args.runs, workers=args.workers, scheduler=args.scheduler,
                       out=args.out, progress=not args.no_progress, log=stderr)
        print(report.table(), flush=True)
        return report.exit_code

    return run_command(body, interrupted="interrupted before any run")
