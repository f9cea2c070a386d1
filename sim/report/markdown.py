"""A Markdown results table: one row per run, no timings (they are the machine's, not the
run's).

``python -m sim.report.markdown out [--video-dir videos]`` prints it from the
``summary.json`` files that ``rectform run scenarios --out out`` wrote; README's table is
this table over the committed records (:mod:`tools.figures.blocks`).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from sim.core.summary import Summary, read_summary
from sim.core.table import markdown

HEADER = ("scenario", "video", "passed", "contacts", "min clearance agents / obstacles (m)",
          "ctl - pymunk", "links lost (max d / R_m)", "final formation error",
          "abs w1 predicted / reached", "stalls", "worst entry speed (mu3 needed / set)")


def _clear(x: float | None, radius: float) -> str:
    return f"> {radius:g}" if x is None else f"{x:.3f}"


def _number(x: float | None, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def _notes(never: bool, median_of: int | None) -> str:
    notes = ["never settles"] * never + [f"median of {median_of} starts"] * bool(median_of)
    return f" ({'; '.join(notes)})" if notes else ""


def row(summary: Summary, video_dir: str = "videos") -> list[str]:
    """The cells of one run's row."""
    s, c = summary, summary["min_clearance"]
    radius = c["audit_radius"]
    links, form, entry = s["links"], s["formation"], s["entry_speed"]
    pred = s["prediction"]
    settle = form["settle_time"]
    stalls = s["stalls"]
    worst = max(entry["worst_agents"], entry["worst_obstacles"])
    return [
        s["scenario"], f"[mp4]({video_dir}/{s['scenario']}.mp4)",
        "yes" if s["passed"] else "NO", str(s["contact_count"]),
        f"{_clear(c['agents']['pymunk'], radius)} / {_clear(c['obstacles']['pymunk'], radius)}",
        _number(c["max_disagreement"], ".1e"),
        f"{links['lost']} ({_number(links['max_distance'], '.2f')} / {links['R_m']:g})",
        f"{form['final_error']:.2e}" + _notes(settle is None, form.get("median_of")),
        f"{pred['abs_w1']:.3f} / {pred['observed']['abs_w1']:.3f}" + _grade_note(pred),
        "none" if not stalls else f"{len(stalls)} from {stalls[0]['start']:.1f} s",
        f"{worst:.2f} ({_number(entry['mu3_bound'], '.2f')} / {entry['mu3']:g})",
    ]


def _grade_note(pred: Mapping[str, Any]) -> str:
    """`` (cannot form)`` for that grade; a record made before the grades says
    `` (unreachable)`` where the prediction was not reachable as it stood."""
    if "grade" not in pred:
        return "" if pred["reachable"] else " (unreachable)"
    return " (cannot form)" if pred["grade"]["kind"] == "cannot_form" else ""


def table(summaries: Sequence[Summary], video_dir: str = "videos") -> str:
    """The Markdown table of ``summaries``, in the given order."""
    return markdown(HEADER, [row(s, video_dir) for s in summaries])


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sim.report.markdown",
                                 description="print the results table of an output folder")
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--video-dir", default="videos")
    args = ap.parse_args(argv)
    files = sorted(args.out_dir.glob("*/summary.json"))
    if not files:
        print(f"error: no <scenario>/summary.json under {args.out_dir}", file=sys.stderr)
        return 2
    try:
        summaries = [read_summary(f) for f in files]
    except (OSError, ValueError) as exc:  # SummaryError is a ValueError
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(table(summaries, args.video_dir), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
