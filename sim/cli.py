"""``rectform``: run, validate and benchmark scenarios.

Exit codes: 0 all passed, 1 an expectation failed (or a run diverged), 2 invalid input,
130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from sim.ci.digest import COLUMNS as _COLUMNS
from sim.ci.digest import expectation_message, table_row
from sim.scenario import ScenarioError, ScenarioWarning, json_schema, load

if TYPE_CHECKING:
    from sim.ci.session import Session
    from sim.diagnose.prediction import Prediction

EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130


def _scenario_files(paths: Sequence[str]) -> list[Path]:
    files: list[Path] = []
    for p in map(Path, paths):
        files.extend(sorted(p.glob("*.yaml")) if p.is_dir() else [p])
    return files


@contextlib.contextmanager
def _warnings_to_stderr(f: Path) -> Iterator[None]:
    """Print every ScenarioWarning raised inside as ``warning: FILE: message``, at once (the
    prediction's warning comes before the run it is about)."""
    default = warnings.showwarning

    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int,
             file: TextIO | None = None, line: str | None = None) -> None:
        if issubclass(category, ScenarioWarning):
            sys.stdout.flush()  # the lines already printed come first
            print(f"warning: {f}: {message}", file=sys.stderr, flush=True)
        else:
            default(message, category, filename, lineno, file, line)

    with warnings.catch_warnings():
        warnings.simplefilter("always", ScenarioWarning)
        warnings.showwarning = show
        yield


def _print_table(rows: list[list[str]]) -> None:
    widths = [max(len(r[c]) for r in [list(_COLUMNS), *rows]) for c in range(len(_COLUMNS))]
    for r in [list(_COLUMNS), *rows]:
        print("  ".join(x.ljust(w) for x, w in zip(r, widths, strict=True)), flush=True)


def _cmd_run(args: argparse.Namespace) -> int:
    from sim.ci.session import Session
    ci = Session(junit=args.junit, report=args.out if args.report else None,
                 video_dir=None if args.no_video else args.video_dir)
    code = _run_files(args, ci)
    for problem in ci.finish():
        print(f"error: {problem}", file=sys.stderr)
        code = code or EXIT_INVALID
    return code


def _run_files(args: argparse.Namespace, ci: Session) -> int:
    from sim.runner import run
    files = _scenario_files(args.files)
    overrides = {k: v for k, v in (("fps", args.fps), ("size", args.size)) if v is not None}
    scenarios, loaded = [], []
    for f in files:  # validate everything before running anything
        try:
            sc = load(f)
            scenarios.append(sc.with_video(**overrides) if overrides else sc)
            loaded.append(f)
        except ScenarioError as exc:
            print(f"error: {exc}", file=sys.stderr)
            ci.invalid(f, exc)
    if len(scenarios) < len(files):
        ci.not_run(zip(loaded, scenarios, strict=True), "another scenario file is invalid")
        return EXIT_INVALID
    rows, code = [], EXIT_OK
    for k, (f, sc) in enumerate(zip(files, scenarios, strict=True)):
        try:
            with _warnings_to_stderr(f):
                setup = sc.build(seed=args.seed)
        except ScenarioError as exc:
            print(f"error: {exc}", file=sys.stderr)
            ci.invalid(f, exc)
            ci.not_run(zip(files[k + 1:], scenarios[k + 1:], strict=True),
                       "an earlier scenario file is invalid")
            return EXIT_INVALID
        name = setup.name
        out = Path(args.out) / name if args.out else None
        video = None
        if not args.no_video:
            video = Path(args.video) if args.video else Path(args.video_dir) / f"{name}.mp4"
        plot = None if args.no_plot or video is None else video.with_suffix(".png")
        try:
            with _warnings_to_stderr(f):
                res = run(setup, out=out, video=video, plot=plot,
                          progress=not args.no_progress)
        except KeyboardInterrupt as exc:
            if exc.args and hasattr(exc.args[0], "summary"):
                print(f"interrupted: partial results of {name}"
                      + (f" kept in {out}" if out else ""), file=sys.stderr)
                ci.ran(f, sc, exc.args[0].summary, out=out, video=video, plot=plot)
            ci.not_run(zip(files[k + 1:], scenarios[k + 1:], strict=True),
                       "interrupted (Ctrl-C)")
            return EXIT_INTERRUPTED
        ci.ran(f, sc, res.summary, out=out, video=video, plot=plot)
        rows.append(table_row(res.summary))
        if res.summary["reason"]:
            print(f"{name}: {res.summary['reason']}", file=sys.stderr)
        for e in res.summary["expectations"]:
            if not e["passed"]:
                print(f"{name}: {expectation_message(e)}", file=sys.stderr)
        if not res.passed:
            code = EXIT_FAILED
    _print_table(rows)
    return code


def _cmd_validate(args: argparse.Namespace) -> int:
    from sim.diagnose.prediction import predict, warn
    code = EXIT_OK
    for f in _scenario_files(args.files):
        try:
            with _warnings_to_stderr(f):
                setup = load(f).build(seed=args.seed)
                law = setup.law
                print(f"ok: {f}: {law.n} agents, {len(law.sensing)} sensing edges, "
                      f"alpha {law.alpha:.4g} (bound {law.alpha_bound:.4g}), "
                      f"{len(setup.obstacles)} obstacles")
                pred = predict(setup)
                print(f"predicted: {f}: {_prediction_line(pred)}")
                warn(pred, setup.names)
        except ScenarioError as exc:
            print(f"error: {exc}", file=sys.stderr)
            code = EXIT_INVALID
    return code


def _prediction_line(pred: Prediction) -> str:
    """One line of the predicted final formation (docs/paper.md §3)."""
    scale = (f"|w1| = {abs(pred.w1):.4g} (the boxes need {pred.scale_needed:.4g})"
             if pred.leaderless else "followers' targets from the leaders")
    return (f"{scale}, least distance {pred.least_distance:.4g} m (R_a = {pred.R_a:g}), "
            f"longest link {pred.max_link_distance:.4g} m (R_m = {pred.R_m:g}): "
            + ("reachable" if pred.reachable else "NOT reachable"))


def _cmd_report(args: argparse.Namespace) -> int:
    from sim.report import ReportError, write_report
    try:
        page = write_report(args.out_dir, video_dir=args.video_dir)
    except ReportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    print(f"report: {page}")
    if args.open:
        import webbrowser
        webbrowser.open(page.resolve().as_uri())
    return EXIT_OK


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
    r.add_argument("--junit", metavar="FILE", help="write JUnit XML, one testcase per scenario")
    r.add_argument("--report", action="store_true",
                   help="write OUT/index.html over the runs at the end (needs --out)")
    r.set_defaults(func=_cmd_run)

    h = sub.add_parser("report", help="write OUT_DIR/index.html over its runs and sweeps")
    h.add_argument("out_dir", metavar="OUT_DIR", help="the --out folder of run or sweep")
    h.add_argument("--video-dir", default="videos",
                   help="folder of the runs' <scenario>.mp4 (as given to run)")
    h.add_argument("--open", action="store_true", help="open the page in a browser")
    h.set_defaults(func=_cmd_report)

    v = sub.add_parser("validate", help="check scenario files without running them")
    v.add_argument("files", nargs="+")
    v.add_argument("--seed", type=int)
    v.set_defaults(func=_cmd_validate)

    s = sub.add_parser("schema", help="print the JSON Schema of scenario files")
    s.set_defaults(func=_cmd_schema)

    b = sub.add_parser("bench", help="time controller, physics and audit per agent-step")
    b.add_argument("--sizes", type=int, nargs="+", default=[10, 100, 1000, 10000])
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
    if getattr(args, "report", False) and not args.out:
        print("error: --report writes OUT/index.html; give --out OUT", file=sys.stderr)
        return EXIT_INVALID
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
