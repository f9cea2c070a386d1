"""``rectform compare``: run a comparison from parsed arguments, print its table, give the
exit code."""

from __future__ import annotations

import argparse

from sim.batch.cli import run_command, stderr
from sim.compare.api import compare

__all__ = ["check_main", "main"]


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
        controller broke the scenario's expectations), 2 invalid input, 130 interrupted
        (:class:`~sim.core.errors.ExitCode`).
    """
    extra = {"pane": args.size} if args.size is not None else {}

    def body() -> int:
        report = compare(args.file, args.controllers, runs=args.runs, workers=args.workers,
                         out=args.out, video=not args.no_video, video_path=args.video_path,
                         camera=args.camera, progress=not args.no_progress, log=stderr,
                         **extra)
        print(report.table(), flush=True)
        for problem in report.problems:
            stderr(f"{report.data['scenario']}: {problem}")
        print(f"compare: {report.out / 'compare.json'}", flush=True)
        return report.exit_code

    return run_command(body, interrupted="interrupted: compare.json not written",
                       resumable=False)


def check_main(args: argparse.Namespace) -> int:
    """``rectform check-controller SPEC``: each check of :func:`sim.compare.check.check_controller`
    on a line, ``ok`` or ``FAILED``; 0 all held, 1 one did not, 2 invalid input."""
    from sim.compare.check import check_controller
    from sim.core.errors import ExitCode

    def body() -> int:
        findings = check_controller(args.spec, args.scenario, args.steps)
        for f in findings:
            print(f"{'ok' if f.passed else 'FAILED'}: {f.name}: {f.detail}", flush=True)
        return ExitCode.OK if all(f.passed for f in findings) else ExitCode.FAILED

    return run_command(body, interrupted="interrupted", resumable=False)
