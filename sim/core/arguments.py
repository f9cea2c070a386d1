"""The command line's values, checked in one place with one template: argparse's types turn
an option's text into its value or refuse it (``argument --X: got 'TEXT'; allowed: WHAT``),
:func:`refusal` says what a parsed command line asks that cannot be done, both before the
command does anything, and :func:`check_count` refuses a count a command's Python entry
point was given, with the same words."""

from __future__ import annotations

import argparse
import operator
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import SupportsIndex

from sim.core.errors import RectformError

__all__ = ["MOST_RUNS", "at_least", "check_count", "refusal", "scenario_files", "size"]

#: The most runs one command plans: a million runs of the smallest scenario take days on two
#: cores, and a plan of a billion would fill the memory before its first run.
MOST_RUNS = 1_000_000


def size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` as ``(width, height)``; the video's checks say which sizes it takes."""
    w, sep, h = text.lower().partition("x")
    if not (sep and w.strip().isdigit() and h.strip().isdigit()):
        raise argparse.ArgumentTypeError(f"got {text!r}; allowed: WIDTHxHEIGHT, e.g. 640x480")
    return int(w), int(h)


def _integers(minimum: int, most: int | None) -> str:
    """What an integer from ``minimum`` to ``most`` (None: no bound) is called in a refusal."""
    return f"an integer >= {minimum}" if most is None else f"an integer from {minimum} to {most:,}"


def _within(value: int, minimum: int, most: int | None) -> bool:
    """Whether ``value`` is from ``minimum`` to ``most`` (None: no bound)."""
    return minimum <= value and (most is None or value <= most)


def at_least(minimum: int, most: int | None = None) -> Callable[[str], int]:
    """The type of an integer option no smaller than ``minimum`` and, when given, no larger
    than ``most``."""
    allowed = _integers(minimum, most)

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = minimum - 1
        if not _within(value, minimum, most):
            raise argparse.ArgumentTypeError(f"got {text!r}; allowed: {allowed}")
        return value
    return parse


def check_count(name: str, value: object, error: type[RectformError], *,
                optional: bool = False, most: int | None = None) -> None:
    """Raise ``error`` unless ``value`` is an integer >= 1 (numpy's too, not a bool) and at
    most ``most`` (when given), or None where ``optional``."""
    if value is None and optional:
        return
    if not (isinstance(value, SupportsIndex) and not isinstance(value, bool)
            and _within(operator.index(value), 1, most)):
        raise error(f"{name}: got {value!r}; allowed: {_integers(1, most)}")


def scenario_files(paths: Sequence[str]) -> list[Path]:
    """The scenario files ``paths`` name: each file as given, each folder's ``*.yaml``."""
    files: list[Path] = []
    for p in map(Path, paths):
        files.extend(sorted(p.glob("*.yaml")) if p.is_dir() else [p])
    return files


def refusal(args: argparse.Namespace) -> str | None:
    """Why the parsed command line cannot run (None if it can): a folder it would write in
    that cannot be written, a folder of scenarios with none in it, ``--video`` for several
    scenarios, ``--report`` without ``--out``."""
    from sim.core.io import unwritable  # numpy's import: not for --help
    for option, folder in _output_folders(args):
        why = unwritable(folder)
        if why is not None:
            return (f"{option}: cannot write in {folder} ({why}); allowed: a folder that can "
                    "be created and written")
    if args.command in ("run", "validate"):
        for p in map(Path, args.files):
            if p.is_dir() and not any(p.glob("*.yaml")):
                return (f"{p}: a folder without scenarios; allowed: a scenario file or a "
                        "folder holding *.yaml scenarios")
    if args.command == "run" and args.video and len(scenario_files(args.files)) > 1:
        return "--video takes one scenario; use --video-dir for several"
    if getattr(args, "report", False) and not args.out:
        return "--report writes OUT/index.html; give --out OUT"
    return None


def _output_folders(args: argparse.Namespace) -> list[tuple[str, Path]]:
    """The folders a command will write in (option, folder), known before it runs."""
    def given(option: str, attr: str, *, parent: bool = False) -> list[tuple[str, Path]]:
        value = getattr(args, attr, None)
        if not value:
            return []
        return [(f"{option} {value}", Path(value).parent if parent else Path(value))]

    if args.command == "run":
        out = given("--out", "out") + given("--junit", "junit", parent=True)
        if not args.no_video:
            out += (given("--video", "video", parent=True) if args.video
                    else given("--video-dir", "video_dir"))
        return out
    if args.command == "sweep":
        return given("--out", "out") or [("the default --out sweeps/", Path("sweeps"))]
    if args.command == "render":
        return given("--video", "video", parent=True) or [(f"RUN_DIR {args.run_dir}",
                                                          Path(args.run_dir))]
    if args.command == "benchmark":
        if args.verify:
            return []
        return (given("--out", "out") or [("the default --out leaderboards/",
                                           Path("leaderboards"))]) + (
            given("--junit", "junit", parent=True) + given("--export", "export"))
    if args.command == "compare":
        return (given("--out", "out") or [("the default --out comparisons/",
                                           Path("comparisons"))]) + (
            [] if args.no_video else given("--video", "video_path", parent=True))
    return []
