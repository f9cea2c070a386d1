"""``rectform robustness FILE --vary KEY=START:STOP:COUNT ... --runs N --controllers ...``."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["PLOT_FILE", "add_parser", "main"]

PLOT_FILE = "robustness.png"


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``rectform robustness``'s arguments."""
    r = sub.add_parser("robustness", help="outcome rates against disturbance levels, "
                       "per controller (docs/robustness.md)")
    r.add_argument("file")
    r.add_argument("--vary", action="append", default=[], metavar="KEY=START:STOP:COUNT",
                   help="a key of the file (comms.latency = disturbances.comms.latency) and "
                        "its levels; several allowed, each its own sweep")
    r.add_argument("--runs", type=int, default=20, help="seeded runs per level and controller")
    r.add_argument("--controllers", default="paper,cbf",
                   help="comma-separated, as for compare (default paper,cbf)")
    r.add_argument("--workers", type=int, help="worker processes (default: the CPUs); with "
                   "--scheduler, the most runs in flight")
    r.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
    r.add_argument("--out", help="folder (default robustness/<file stem>); resumable")
    r.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    """Plan, run what is missing, write robustness.json and robustness.png; the exit code
    (:class:`~sim.core.errors.ExitCode`: 0 written, 1 the cluster lost runs, 2 invalid
    input, 130 interrupted)."""
    # imported here: ``rectform --help`` builds this parser and must stay light
    from sim.batch.cli import run_command
    from sim.core.errors import ExitCode
    from sim.robustness.curves import RESULT_FILE, plan, run_plan
    from sim.robustness.grid import parse_vary
    from sim.robustness.plot import plot
    out = Path(args.out) if args.out else Path("robustness") / Path(args.file).stem

    def body() -> int:
        p = plan(args.file, [parse_vary(v) for v in args.vary], args.controllers, args.runs)
        data = run_plan(p, out, args.workers, args.scheduler)
        plot(out / PLOT_FILE, data)
        print(f"wrote {out / RESULT_FILE} and {out / PLOT_FILE} ({len(p.jobs)} runs)")
        return ExitCode.OK

    return run_command(body, interrupted=f"interrupted: the finished runs are kept in {out}; "
                       "run again to resume")
