"""``rectform benchmark``: score controllers on a suite, write and verify its leaderboard.

This module imports only the standard library at the top (``rectform --help`` builds its
parser); the suite's modules, whose imports are those of a run, load when it runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from sim.benchmark.contenders import Entrant
    from sim.benchmark.suite import Episode, Suite

__all__ = ["main"]


def _seeds(text: str) -> Any:
    from sim.benchmark.contenders import BenchmarkError
    if text in ("dev", "test"):
        return text
    try:
        seeds = [int(x) for x in text.split(",")]
    except ValueError:
        raise BenchmarkError(f"--seeds: got {text!r}; allowed: dev, test, or integers "
                             "N[,N...]") from None
    return seeds[0] if len(seeds) == 1 else seeds


def _selection(args: argparse.Namespace, suite: Suite) -> dict[str, Any]:
    """The cells and seeds asked for, with every name spelt out."""
    return {"families": list(args.families or suite.families),
            "tiers": list(args.tiers or suite.tiers),
            "robots": list(args.robots or suite.robots),
            "seeds": _seeds(args.seeds), "quick": bool(args.quick)}


def _export(entrants: list[Entrant], eps: list[Episode], folder: Path) -> int:
    import dataclasses

    from sim.benchmark.suite import export
    n = 0
    for who in entrants:
        if who.policy is not None:
            print(f"note: {who.label}: a policy is not a scenario controller; rectform run "
                  "cannot replay it (its episodes are not exported)")
            continue
        root = folder / who.label.replace(":", ".")
        n += len(export([dataclasses.replace(e, document=who.document(e.document))
                         for e in eps], root))
    print(f"wrote {n} scenario files under {folder}")
    return 0


def _against(path: Path, suite: Suite) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The committed leaderboard and its rows (from ``episodes.jsonl`` beside it)."""
    import json

    from sim.benchmark.contenders import BenchmarkError
    from sim.benchmark.runner import ROWS_FILE, read_episode_rows
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        recorded = data["suite"]["manifest_sha256"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise BenchmarkError(f"--against {path}: not a leaderboard.json ({exc})") from None
    if recorded != suite.manifest_sha256:
        raise BenchmarkError(f"--against {path}: a leaderboard of manifest {recorded[:12]}, "
                             f"not of {suite.name} (manifest {suite.manifest_sha256[:12]})")
    rows, _ = read_episode_rows(path.parent / ROWS_FILE)
    return data, list(rows.values())


def _run(args: argparse.Namespace) -> int:
    from sim.batch.rows import RowWriter
    from sim.benchmark.contenders import BenchmarkError, Entrant, parse
    from sim.benchmark.leaderboard import (
        LEADERBOARD_FILE,
        MARKDOWN_FILE,
        build,
        gate_problems,
        headline_table,
        parse_gate,
        write_json,
        write_junit,
        write_markdown,
    )
    from sim.benchmark.plot import PLOT_FILE, plot
    from sim.benchmark.runner import ROW_KEYS, ROWS_FILE, read_episode_rows, run_benchmark
    from sim.benchmark.suite import episodes, load_suite
    from sim.core.arguments import check_count
    from sim.core.errors import ExitCode

    suite = load_suite(args.suite)
    entrants = parse(args.controllers)
    gates = [parse_gate(g) for g in args.gate]
    for name, value in (("--workers", args.workers), ("--sample", args.sample)):
        check_count(name, value, BenchmarkError, optional=True)
    selection = _selection(args, suite)
    committed: list[Entrant] = []
    out = Path(args.out) if args.out else Path("leaderboards") / suite.name
    if args.against:
        data, old_rows = _against(Path(args.against), suite)
        selection = dict(data["selection"])
        committed = [Entrant.from_record(k, e["controller"])
                     for k, e in data["controllers"].items()]
        clash = sorted({e.label for e in entrants} & {e.label for e in committed})
        if clash:
            raise BenchmarkError(f"--controllers: {', '.join(clash)} already on the "
                                 f"leaderboard {args.against}; list only new controllers")
        have, _ = read_episode_rows(out / ROWS_FILE)
        out.mkdir(parents=True, exist_ok=True)
        writer = RowWriter(out / ROWS_FILE, ROW_KEYS)
        for r in old_rows:
            if (r["controller"], r["episode_id"]) not in have:
                writer.write(r)
        writer.close()
    eps = episodes(suite, families=selection["families"], tiers=selection["tiers"],
                   robots=selection["robots"], seeds=selection["seeds"],
                   quick=selection["quick"])
    if args.export:
        return _export(entrants, eps, Path(args.export))
    everyone = committed + entrants
    rows = run_benchmark(suite, everyone, eps, out, workers=args.workers,
                         scheduler=args.scheduler, progress=not args.no_progress)
    suite_block = {"name": suite.name, "version": suite.version,
                   "manifest_sha256": suite.manifest_sha256}
    data = build(suite_block, {**selection, "episodes": len(eps)},
                 {e.label: e.record() for e in everyone}, rows)
    write_json(out / LEADERBOARD_FILE, data)
    write_markdown(out / MARKDOWN_FILE, data)
    plot(out / PLOT_FILE, data, rows)
    if args.junit:
        write_junit(Path(args.junit), suite.name, rows)
    print(headline_table(data), end="")
    print(f"wrote {out / LEADERBOARD_FILE}, {out / MARKDOWN_FILE}, {out / PLOT_FILE} and "
          f"{out / ROWS_FILE} ({len(rows)} episodes)")
    problems = [f"{label}: incomplete, {e['errors']} episode(s) ended in error (see their "
                "reason in episodes.jsonl)"
                for label, e in data["controllers"].items() if not e["complete"]]
    problems += gate_problems(gates, data, rows)
    for p in problems:
        print(f"FAILED {p}")
    return ExitCode.FAILED if problems else ExitCode.OK


def _verify(args: argparse.Namespace) -> int:
    from sim.benchmark.verify import SAMPLE, verify
    from sim.core.errors import ExitCode
    v = verify(Path(args.verify), sample=args.sample or SAMPLE)
    for p in v.problems:
        print(f"DIFFERS {p}")
    if v.toolchain:
        print("toolchain differs (the episodes were not rerun; rerun them on the recorded "
              "toolchain): " + "; ".join(v.toolchain))
    if v.ok:
        print(f"verified {args.verify}: every score and the leaderboard follow from the rows; "
              f"{len(v.rerun)} episode(s) rerun gave the recorded digests and metrics")
        return ExitCode.OK
    return ExitCode.FAILED


def main(args: argparse.Namespace) -> int:
    """The command's exit code (:class:`~sim.core.errors.ExitCode`: 0 every controller
    complete and every gate met, 1 an episode ended in error, a gate was missed or
    ``--verify`` found a difference, 2 invalid input, 130 interrupted)."""
    from sim.batch.cli import run_command

    out = args.out or f"leaderboards/{args.suite}"
    return run_command(lambda: _verify(args) if args.verify else _run(args),
                       interrupted=f"interrupted: the finished episodes are kept in {out}; "
                       "run the same command again to resume")


def _names(text: str) -> list[str]:
    return [x.strip() for x in text.split(",") if x.strip()]


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``rectform benchmark``'s arguments (docs/benchmark.md)."""
    b = sub.add_parser("benchmark", help="score controllers on a versioned suite")
    b.add_argument("--suite", default="formation-v1",
                   help="a shipped suite, by name and version (default formation-v1)")
    b.add_argument("--controllers", default="paper,cbf,orca,nominal", help="comma-separated: "
                   "paper, cbf, orca, nominal, package.module:Class, policy:package.module:fn")
    for name in ("families", "tiers", "robots"):
        b.add_argument(f"--{name}", type=_names, help="comma-separated (default: all)")
    b.add_argument("--seeds", default="dev", help="dev, test or N[,N...] (default dev)")
    b.add_argument("--quick", action="store_true", help="one seed per cell, no 1,000 agents")
    b.add_argument("--workers", type=int, help="worker processes (default: the CPUs)")
    b.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
    b.add_argument("--out", help="folder (default leaderboards/<suite>); resumable")
    b.add_argument("--no-progress", action="store_true")
    b.add_argument("--gate", action="append", default=[], metavar="KEY>=LEVEL",
                   help="exit 1 when a controller misses it, e.g. 'collision_free>=0.99'")
    b.add_argument("--junit", metavar="FILE", help="JUnit XML, one testcase per episode")
    b.add_argument("--against", metavar="LEADERBOARD", help="a committed leaderboard.json: "
                   "score new controllers beside its own, which are not run again")
    b.add_argument("--export", metavar="DIR", help="write each episode under each controller "
                   "as a scenario file and exit")
    b.add_argument("--verify", metavar="DIR", help="check DIR's leaderboard and rerun a "
                   "seeded sample of its episodes")
    b.add_argument("--sample", type=int, metavar="K", help="episodes --verify reruns")
    b.set_defaults(func=main)
