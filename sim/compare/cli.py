"""``rectform compare``: run a comparison from parsed arguments, print its table, give the
exit code."""

from __future__ import annotations

import argparse
import sys

from sim.compare.api import compare
from sim.compare.errors import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_INVALID, CompareError
from sim.sweep.errors import SweepAborted

__all__ = ["main"]


def main(args: argparse.Namespace) -> int:
    """``rectform compare``: run, print the table and why it fails, return the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        ``file``, ``controllers``, ``runs``, ``workers``, ``out``, ``video_path``,
        ``no_video``, ``size`` (pane size or None), ``camera`` (or None), ``no_progress``.

    Returns
    -------
    int
        0 the comparison holds, 1 it does not (a run did not complete, or the reference
        controller broke the scenario's expectations), 2 invalid input, 130 interrupted.
    """
    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    extra = {"pane": args.size} if args.size is not None else {}
    try:
        report = compare(args.file, args.controllers, runs=args.runs, workers=args.workers,
                         out=args.out, video=not args.no_video, video_path=args.video_path,
                         camera=args.camera, progress=not args.no_progress, log=log, **extra)
    except CompareError as exc:
        log(f"error: {exc}")
        return EXIT_INVALID
    except KeyboardInterrupt:
        log("interrupted: compare.json not written")
        return EXIT_INTERRUPTED
    except SweepAborted as exc:
        log(f"error: {exc}")
        return EXIT_FAILED
    print(report.table(), flush=True)
    for problem in report.problems:
        log(f"{report.data['scenario']}: {problem}")
    print(f"compare: {report.out / 'compare.json'}", flush=True)
    return report.exit_code
