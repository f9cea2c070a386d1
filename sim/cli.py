"""``rectform``: run, validate and benchmark scenarios.

Exit codes: 0 all passed, 1 an expectation failed (or a run diverged), 2 invalid input,
130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

from sim.scenario import ScenarioError, ScenarioWarning, json_schema, load

EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130

_COLUMNS = ("scenario", "passed", "min clear (pymunk)", "contacts", "links lost",
            "form. error", "wall s")


def _scenario_files(paths: Sequence[str]) -> list[Path]:
    files: list[Path] = []
    for p in map(Path, paths):
        files.extend(sorted(p.glob("*.yaml")) if p.is_dir() else [p])
    return files


def _row(summary: dict) -> list[str]:
    clr = summary["min_clearance"]
    pm = [x for x in (clr["agents"]["pymunk"], clr["obstacles"]["pymunk"]) if x is not None]
    status = "yes" if summary["passed"] else ("NO" if summary["status"] == "completed"
                                              else summary["status"].upper())
    return [summary["scenario"], status, f"{min(pm):.4f}" if pm else f">{clr['audit_radius']}",
            str(summary["contact_count"]), str(summary["links"]["lost"]),
            f"{summary['formation']['final_error']:.2e}", f"{summary['wall_time']:.1f}"]


def _print_table(rows: list[list[str]]) -> None:
    widths = [max(len(r[c]) for r in [list(_COLUMNS), *rows]) for c in range(len(_COLUMNS))]
    for r in [list(_COLUMNS), *rows]:
        print("  ".join(x.ljust(w) for x, w in zip(r, widths, strict=True)), flush=True)


def _cmd_run(args: argparse.Namespace) -> int:
    from sim.runner import run
    files = _scenario_files(args.files)
    video = {k: v for k, v in (("fps", args.fps), ("size", args.size)) if v is not None}
    try:  # validate everything before running anything
        scenarios = [load(f) for f in files]
        if video:
            scenarios = [sc.with_video(**video) for sc in scenarios]
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    rows, code = [], EXIT_OK
    for f, sc in zip(files, scenarios, strict=True):
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", ScenarioWarning)
                setup = sc.build(seed=args.seed)
            for w in caught:
                print(f"warning: {f}: {w.message}", file=sys.stderr)
        except ScenarioError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_INVALID
        name = setup.name
        out = Path(args.out) / name if args.out else None
        video = None
        if not args.no_video:
            video = Path(args.video) if args.video else Path(args.video_dir) / f"{name}.mp4"
        plot = None if args.no_plot or video is None else video.with_suffix(".png")
        try:
            res = run(setup, out=out, video=video, plot=plot,
                      progress=not args.no_progress)
        except KeyboardInterrupt as exc:
            if exc.args and hasattr(exc.args[0], "summary"):
                print(f"interrupted: partial results of {name}"
                      + (f" kept in {out}" if out else ""), file=sys.stderr)
            return EXIT_INTERRUPTED
        rows.append(_row(res.summary))
        if res.summary["reason"]:
            print(f"{name}: {res.summary['reason']}", file=sys.stderr)
        for e in res.summary["expectations"]:
            if not e["passed"]:
                print(f"{name}: expectation {e['name']} failed: expected {e['expected']}, "
                      f"observed {e['observed']}", file=sys.stderr)
        if not res.passed:
            code = EXIT_FAILED
    _print_table(rows)
    return code


def _cmd_validate(args: argparse.Namespace) -> int:
    code = EXIT_OK
    for f in _scenario_files(args.files):
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", ScenarioWarning)
                setup = load(f).build(seed=args.seed)
            for w in caught:
                print(f"warning: {f}: {w.message}", file=sys.stderr)
            law = setup.law
            print(f"ok: {f}: {law.n} agents, {len(law.sensing)} sensing edges, "
                  f"alpha {law.alpha:.4g} (bound {law.alpha_bound:.4g}), "
                  f"{len(setup.obstacles)} obstacles")
        except ScenarioError as exc:
            print(f"error: {exc}", file=sys.stderr)
            code = EXIT_INVALID
    return code


def _cmd_schema(args: argparse.Namespace) -> int:
    print(json.dumps(json_schema(), indent=2))
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from sim.bench import bench, print_bench
    figures = bench(sizes=args.sizes, steps=args.steps)
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        print_bench(figures)
    return EXIT_OK


def _cmd_sweep(args: argparse.Namespace) -> int:
    from sim.sweep import main as sweep_main
    return sweep_main(args)


def _size(text: str) -> tuple[int, int]:
    w, sep, h = text.lower().partition("x")
    if not (sep and w.strip().isdigit() and h.strip().isdigit()):
        raise argparse.ArgumentTypeError(f"got {text!r}; allowed: WIDTHxHEIGHT, e.g. 640x480")
    return int(w), int(h)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rectform", description=(
        "Formation control of rectangular agents (Li, Jia, Hu) in pymunk."))
    sub = ap.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run scenarios, write results and videos")
    r.add_argument("files", nargs="+", help="scenario YAML files or folders of them")
    r.add_argument("--out", help="folder for <scenario>/summary.json and trajectory.npz")
    r.add_argument("--seed", type=int, help="override the scenario seed (replays a sweep run)")
    r.add_argument("--video", help="MP4 path (one scenario only)")
    r.add_argument("--video-dir", default="videos", help="folder for <scenario>.mp4")
    r.add_argument("--no-video", action="store_true", help="no MP4 (and no plot)")
    r.add_argument("--fps", type=int, help="video frames per second (instead of video.fps)")
    r.add_argument("--size", type=_size, metavar="WxH",
                   help="video size in pixels, e.g. 640x480 (instead of video.size)")
    r.add_argument("--no-plot", action="store_true", help="no PNG beside the MP4")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_run)

    v = sub.add_parser("validate", help="check scenario files without running them")
    v.add_argument("files", nargs="+")
    v.add_argument("--seed", type=int)
    v.set_defaults(func=_cmd_validate)

    s = sub.add_parser("schema", help="print the JSON Schema of scenario files")
    s.set_defaults(func=_cmd_schema)

    b = sub.add_parser("bench", help="time controller, physics and audit per agent-step")
    b.add_argument("--sizes", type=int, nargs="+", default=[10, 100, 1000])
    b.add_argument("--steps", type=int, default=50, help="control steps per size")
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.set_defaults(func=_cmd_bench)

    w = sub.add_parser("sweep", help="Monte-Carlo runs of a scenario's randomize: block")
    w.add_argument("file")
    w.add_argument("--runs", type=int, required=True)
    w.add_argument("--workers", type=int, default=None)
    w.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
    w.add_argument("--out", default=None)
    w.add_argument("--no-progress", action="store_true")
    w.set_defaults(func=_cmd_sweep)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if getattr(args, "video", None) and len(_scenario_files(args.files)) > 1:
        print("error: --video takes one scenario; use --video-dir for several",
              file=sys.stderr)
        return EXIT_INVALID
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
