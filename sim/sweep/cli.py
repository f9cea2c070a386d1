"""``rectform sweep``: run a sweep from parsed arguments, print its table, give the exit code."""

from __future__ import annotations

import argparse
import sys

from sim.sweep.api import sweep
from sim.sweep.errors import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_INVALID,
    SweepAborted,
    SweepError,
    SweepInterrupted,
)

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
