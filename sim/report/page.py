"""``index.html``: one static page over the runs and sweeps of an output folder.

The page works offline from the folder it is written in: plain HTML with its style inline,
no script, no font or file from elsewhere; every link is relative. Runs that did not pass
come first.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from html import escape
from pathlib import Path
from typing import Any
from urllib.parse import quote

from sim.benchmark.leaderboard import HEADLINE, headline_rows
from sim.certificates.verdict import describe
from sim.ci.digest import COLUMNS, problems, result_word, show, table_row, verdict
from sim.core import table
from sim.core.io import atomic_path
from sim.core.summary import Complex, Summary, as_complex
from sim.report import glossary
from sim.report.collect import (
    ReportError,
    RunEntry,
    SweepEntry,
    find_benchmarks,
    find_robustness,
    find_runs,
    find_sweeps,
)

INDEX_FILE = "index.html"
#: Contacts listed on the page per run (all of those kept are in summary.json).
CONTACTS_SHOWN = 200
#: Failing runs of a sweep listed on the page (all are in sweep.json).
SWEEP_FAILURES_SHOWN = 20

_STYLE = """
body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; }
th { background: #f3f3f3; }
tr.pass td.verdict, .badge.pass { color: #176117; }
tr.fail td.verdict, .badge.fail { color: #b00020; font-weight: bold; }
section { border-top: 2px solid #ddd; margin-top: 1.5em; padding-top: 0.5em; }
section.fail { border-top-color: #b00020; }
.media { display: flex; flex-wrap: wrap; gap: 1em; align-items: flex-start; }
video, .media img { max-width: 640px; width: 100%; height: auto; border: 1px solid #ccc; }
ul.problems li { color: #b00020; }
tr.unjudged td, p.partial { color: #8a5a00; }
dt { font-weight: bold; } dd { margin: 0 0 0.4em 1.5em; }
code { background: #f3f3f3; padding: 0 0.2em; }
"""


def _href(target: Path, base: Path) -> str:
    rel = os.path.relpath(target.resolve(), base.resolve())
    return quote(rel.replace(os.sep, "/"))


def _link(target: Path, base: Path, text: str) -> str:
    return f'<a href="{_href(target, base)}">{escape(text)}</a>'


def _table(heads: Sequence[str], rows: Sequence[Sequence[str]], cls: str = "",
           row_classes: Sequence[str] | None = None) -> str:
    """A table of already escaped cells."""
    return table.html(heads, rows, cls, row_classes, raw=True)


def _anchor(run: RunEntry, base: Path) -> str:
    return "run-" + quote(os.path.relpath(run.folder.resolve(), base.resolve()), safe="")


def _overview(runs: Sequence[RunEntry], base: Path) -> str:
    rows = []
    for run in runs:
        cells = [escape(x) for x in table_row(run.summary)]
        rows.append([f'<a href="#{_anchor(run, base)}">{cells[0]}</a>',
                     escape(verdict(run.summary).upper()), *cells[2:]])
    return table.html((COLUMNS[0], "result", *COLUMNS[2:]), rows, "runs",
                      ["pass" if r.summary["passed"] else "fail" for r in runs],
                      ["", "verdict"] + [""] * (len(COLUMNS) - 2), raw=True)


def _media(run: RunEntry, base: Path) -> str:
    f, name = run.files, escape(run.summary["scenario"])
    parts = []
    if "video" in f:
        src = _href(f["video"], base)
        poster = f' poster="{_href(f["poster"], base)}"' if "poster" in f else ""
        inner = (f'<a href="{src}"><img src="{_href(f["poster"], base)}" '
                 f'alt="poster of {name}"></a>' if "poster" in f else _link(f["video"], base,
                                                                           "MP4"))
        parts.append(f'<video controls preload="none"{poster}>'
                     f'<source src="{src}" type="video/mp4">{inner}</video>')
    if "plot" in f:
        src = _href(f["plot"], base)
        parts.append(f'<a href="{src}"><img src="{src}" alt="plots of {name}" '
                     'loading="lazy"></a>')
    return f'<div class="media">{"".join(parts)}</div>' if parts else ""


def _failures(summary: Summary) -> str:
    """What preceded the run's contacts and lost links (summary.json ``failures``), in
    plain words (the glossary at the end of the page explains each)."""
    f = summary["failures"]
    if not f["events"]:
        return ""
    return (f"<p>What preceded them ({f['events']} contacts and lost links; causes found at "
            "the control sample before each, see the glossary below): "
            f"{escape(glossary.counted(f['by_cause']))}.</p>")


def _glossary() -> str:
    """The failure causes in plain words, one line each."""
    items = "".join(f"<dt>{escape(words)} <code>{escape(key)}</code></dt><dd>{escape(line)}</dd>"
                    for key, (words, line) in glossary.CAUSES.items())
    return ('<section class="glossary"><h2>Glossary of failure causes</h2>'
            f"<dl>{items}</dl></section>")


def _motion(s: Summary) -> str:
    """Peak speed, the mu3 the worst entry needed beside the one set, and the stalls."""
    peak = s.get("peak_speed")
    entry = s["entry_speed"]
    speed = ("" if peak is None else f"Peak speed {peak['value']:.3g} m/s (agent "
             f"{escape(_named(s, 'agents', peak['agent']))} at t = {peak['t']:.3g} s). ")
    worst = max(entry["worst_agents"], entry["worst_obstacles"])
    html = (f"<p>{speed}Worst entry into R_a at {worst:.3g} m/s: it needed mu3 &ge; "
            f"{escape(show(entry['mu3_bound']))} (v^2 / (4 (R_a - r_a))); mu3 is "
            f"{escape(show(entry['mu3']))}.</p>")
    stalls = s["stalls"]
    if not stalls:
        return html + "<p>No stall.</p>"
    rows = [[show(x["start"]), show(x["end"]) + " (open at the end)" * x["ongoing"],
             x["kind"], show(x["error"])] for x in stalls]
    return (html + f"<p>{len(stalls)} stall(s): agents held at a barrier while the formation "
            "error fell slower than the linear law predicts (docs/diagnostics.md).</p>"
            + table.html(["from (s)", "to (s)", "held pairs", "error at start"], rows,
                         "stalls"))


def _point(x: Complex) -> str:
    z = as_complex(x)
    return f"{show(z.real)}, {show(z.imag)}"


def _named(summary: Summary, kind: str, index: int) -> str:
    """``3 (east_b)`` for an agent or obstacle with a name of its own, else ``3``."""
    block = summary.get("names")
    names: list[str] = [] if block is None else block["agents" if kind == "agents" else "obstacles"]
    name = names[index] if 0 <= index < len(names) else None
    return str(index) if name in (None, f"{kind[0]}{index}") else f"{index} ({name})"


def _contacts(summary: Summary) -> str:
    kept = summary["contacts"]
    total = summary["contact_count"]
    if not total:
        return "<p>No contact (pymunk).</p>" + _failures(summary)
    rows = [[escape(show(c["t"])), escape(str(c["kind"])),
             escape(_named(summary, "agents", c["i"])),
             escape(_named(summary, "agents" if c["kind"] == "agent-agent" else "obstacles",
                           c["j"])), escape(_point(c["point"])),
             escape(show(c["depth"]))] for c in kept[:CONTACTS_SHOWN]]
    more = (f"<p>{total - len(rows)} more in summary.json"
            + (" (which keeps the first " + str(len(kept)) + ")" if len(kept) < total else "")
            + ".</p>") if total > len(rows) else ""
    table = _table(["t (s)", "kind", "agent", "with (agent or obstacle)", "point (m)",
                    "depth (m)"], rows, "contacts")
    return (f"<details><summary>{total} contact(s) (pymunk)</summary>{table}{more}"
            "</details>" + _failures(summary))


def _run_section(run: RunEntry, base: Path) -> str:
    s = run.summary
    ok = bool(s["passed"])
    cls = "pass" if ok else "fail"
    word = verdict(s)
    head = (f'<section class="run {cls}" id="{_anchor(run, base)}"><h2>{escape(s["scenario"])} '
            f'<span class="badge {cls}">{escape(word.upper())}</span></h2>')
    meta = (f"<p>source <code>{escape(str(s.get('source')))}</code>, seed "
            f"<code>{escape(show(s.get('seed')))}</code>, status "
            f"<code>{escape(str(s['status']))}</code></p>")
    if "measured_until" in s:
        meta += (f'<p class="partial">Measured up to t = {s["measured_until"]:.4g} s of '
                 f'{s["parameters"]["duration"]:g} s ({escape(str(s["status"]))}): every '
                 "figure below is partial and no expectation is judged.</p>")
    issues = "".join(f"<li>{escape(p)}</li>" for p in problems(s))
    issues = f'<ul class="problems">{issues}</ul>' if issues else ""
    observed = "observed so far" if "measured_until" in s else "observed"
    expect = _table(["expectation", "expected", observed, "result"],
                    [[escape(str(e["name"])), escape(show(e["expected"])),
                      escape(show(e["observed"])), escape(result_word(e))]
                     for e in s["expectations"]], "expect",
                    ["unjudged" if e["passed"] is None else "pass" if e["passed"] else "fail"
                     for e in s["expectations"]])
    files = " · ".join(_link(p, base, p.name) for label, p in run.files.items()
                       if label in ("summary", "trajectory", "video"))
    return (head + meta + issues + expect + _certificates(s) + _motion(s) + _media(run, base)
            + _contacts(s) + f"<p>files: {files}</p></section>")


def _certificates(s: Mapping[str, Any]) -> str:
    """The certificates' negative controls (``rectform run --controls``), if run."""
    certs = s.get("certificates")
    if not certs:
        return ""
    rows, classes = [], []
    for name, c in certs.items():
        held = c["scenario"]
        controls = "; ".join(f"{k['control']}: broke it {k['broke']}/{k['runs']}"
                             for k in c["controls"]) or "no control"
        rows.append([escape(name), f"{held['held']} / {held['runs']}", escape(controls),
                     "discriminates" if c["discriminates"] else "DOES NOT"])
        classes.append("pass" if c["discriminates"] else "fail")
    table = _table(["certificate", "scenario kept it", "controls", "result"], rows,
                   "certificates", classes)
    return table + f"<p>{escape(describe(s['controls']))}</p>"


def _sweep_section(sw: SweepEntry, base: Path) -> str:
    d = sw.data
    rows = []
    for name, r in d["rates"].items():
        label = name.replace("_", " ")
        if name == "formation_reached" and "formation_tolerance" in d:
            label += f" (< {show(d['formation_tolerance'])})"
        rate, ci = "-", "-"
        if r["ci95"] is not None:
            lo, hi = r["ci95"]
            rate, ci = f"{100 * r['rate']:.1f}%", f"[{100 * lo:.1f}%, {100 * hi:.1f}%]"
        rows.append([escape(label), f"{r['count']} / {r['runs']}", rate, ci])
    rates = _table(["rate", "runs", "rate", "95% CI (Wilson)"], rows, "rates")
    skipped = d.get("not_ran", {})
    if skipped.get("count"):
        kinds = ", ".join(f"{k} {c}" for k, c in skipped["by_status"].items())
        rates += (f"<p>{skipped['count']} run(s) without a result are in no rate "
                  f"({escape(kinds)}).</p>")
    plot = ""
    if "plot" in sw.files:
        src = _href(sw.files["plot"], base)
        plot = (f'<div class="media"><a href="{src}"><img src="{src}" '
                f'alt="histograms of sweep {escape(d["scenario"])}" loading="lazy"></a></div>')
    fails = d.get("failing", [])
    failing = ""
    if fails:
        frows = [[escape(str(f["index"])), escape(str(f["seed"])), escape(str(f["status"])),
                  escape(show(f["min_clearance"])), f"<code>{escape(str(f['command']))}</code>"]
                 for f in fails[:SWEEP_FAILURES_SHOWN]]
        more = (f"<p>{len(fails) - len(frows)} more in sweep.json.</p>"
                if len(fails) > len(frows) else "")
        failing = (f"<h3>{len(fails)} failing run(s), worst first</h3>"
                   + _table(["run", "seed", "status", "min clearance", "replay"], frows)
                   + more)
    files = " · ".join(_link(p, base, p.name) for p in sw.files.values())
    odd = d.get("unlimited") or []
    if odd:  # rows whose worker was not held to the baseline CPU target
        failing += (f'<p class="fail">{len(odd)} of {d["runs"]} runs ran in a process not '
                    "held to the baseline CPU target (runs "
                    f"{escape(', '.join(map(str, odd[:20])))}{', ...' * (len(odd) > 20)}): "
                    "their numbers may differ in the last bits from <code>rectform run "
                    "--seed</code>; start Dask workers with <code>rectform worker</code>.</p>")
    cls = "pass" if not fails else "fail"
    return (f'<section class="sweep {cls}"><h2>sweep {escape(d["scenario"])}: '
            f'{d["runs"]} runs</h2>{rates}{plot}{failing}<p>files: {files}</p></section>')


def _robustness_section(entry: SweepEntry, base: Path) -> str:
    """Curves of ``rectform robustness``: the figure, then the collision-free rate per level
    and controller."""
    d = entry.data
    parts = []
    for curve in d["curves"]:
        names = list(curve["controllers"])
        rows = []
        for q, level in enumerate(curve["levels"]):
            cells = [show(level)]
            for name in names:
                cf = curve["controllers"][name][q]["collision_free"]
                cells.append("-" if cf["rate"] is None else
                             f"{cf['count']} / {cf['runs']} [{100 * cf['ci95'][0]:.0f}%, "
                             f"{100 * cf['ci95'][1]:.0f}%]")
            rows.append(cells)
        parts.append(f"<h3>{escape(curve['key'])}: collision-free runs (Wilson 95%)</h3>"
                     + _table([escape(curve["key"]), *map(escape, names)], rows))
    plot = ""
    if "plot" in entry.files:
        src = _href(entry.files["plot"], base)
        plot = (f'<div class="media"><a href="{src}"><img src="{src}" '
                f'alt="robustness curves of {escape(d["scenario"])}" loading="lazy"></a></div>')
    files = " · ".join(_link(p, base, p.name) for p in entry.files.values())
    return (f'<section class="sweep"><h2>robustness {escape(d["scenario"])}: {d["runs"]} runs '
            f'per point</h2>{plot}{"".join(parts)}<p>files: {files}</p></section>')


def _benchmark_section(entry: SweepEntry, base: Path) -> str:
    """A leaderboard of ``rectform benchmark``: the headline per controller, then the
    figure (score per family, success per tier, every episode)."""
    d = entry.data
    s, sel = d["suite"], d["selection"]
    rows = [[escape(c) for c in r] for r in headline_rows(d)]
    incomplete = [label for label, e in d["controllers"].items() if not e["complete"]]
    plot = ""
    if "plot" in entry.files:
        src = _href(entry.files["plot"], base)
        plot = (f'<div class="media"><a href="{src}"><img src="{src}" alt="benchmark '
                f'{escape(s["name"])}: score per family, success per tier" '
                'loading="lazy"></a></div>')
    files = " · ".join(_link(p, base, p.name) for p in entry.files.values())
    cls = "fail" if incomplete else "pass"
    note = (f'<p class="fail">incomplete (episodes ended in error): '
            f'{escape(", ".join(incomplete))}</p>' if incomplete else "")
    return (f'<section class="sweep {cls}"><h2>benchmark {escape(s["name"])} v{s["version"]}: '
            f'{sel.get("episodes", "?")} episodes per controller, {escape(str(sel["seeds"]))} '
            f'seeds</h2><p>manifest <code>{escape(s["manifest_sha256"][:16])}</code></p>'
            f'{_table(list(HEADLINE), rows, "rates")}{note}{plot}<p>files: {files}</p>'
            '</section>')


def _section(make: Callable[[SweepEntry, Path], str], entry: SweepEntry, out_dir: Path
             ) -> str:
    """``make(entry, out_dir)``; a result file whose values are not of the layout rectform
    writes (edited by hand, or cut short) as a :class:`ReportError` naming the file."""
    try:
        return make(entry, out_dir)
    except (AttributeError, IndexError, KeyError, TypeError, ValueError) as exc:
        raise ReportError(f"{entry.files['report']}: not a result this rectform reads "
                          f"({type(exc).__name__}: {exc}); allowed: the file as the command "
                          "wrote it (run it again)") from None


def render(out_dir: Path, runs: Sequence[RunEntry], sweeps: Sequence[SweepEntry],
           title: str = "rectform report", robustness: Sequence[SweepEntry] = (),
           benchmarks: Sequence[SweepEntry] = ()) -> str:
    """The page's HTML; links are relative to ``out_dir`` (where the page is written)."""
    runs = sorted(runs, key=lambda r: (bool(r.summary["passed"]), r.summary["scenario"],
                                       str(r.folder)))
    passed = sum(1 for r in runs if r.summary["passed"])
    body = [f"<h1>{escape(title)}</h1>"]
    if runs:
        body.append(f"<p>{passed} of {len(runs)} runs passed.</p>")
        body.append(_overview(runs, out_dir))
        body.extend(_run_section(r, out_dir) for r in runs)
    body.extend(_section(_sweep_section, s, out_dir) for s in sweeps)
    body.extend(_section(_robustness_section, r, out_dir) for r in robustness)
    body.extend(_section(_benchmark_section, b, out_dir) for b in benchmarks)
    if runs:
        body.append(_glossary())
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{escape(title)}</title><style>{_STYLE}</style></head>\n<body>\n"
            + "\n".join(body) + "\n</body></html>\n")


def write_report(out_dir: str | Path, *, video_dir: str | Path | None = None,
                 videos: Mapping[str, Path] | None = None,
                 title: str = "rectform report") -> Path:
    """Write ``out_dir/index.html`` (atomically) over the runs and sweeps under ``out_dir``.

    Parameters
    ----------
    out_dir : path
        The folder of the runs (``rectform run --out``) and/or sweeps.
    video_dir : path, optional
        Where the runs' MP4s are (``rectform run --video-dir``).
    videos : mapping, optional
        Run folder name to MP4 path, for videos written elsewhere (``--video FILE``).
    title : str
        The page's title.

    Returns
    -------
    pathlib.Path
        The page.

    Raises
    ------
    ReportError
        ``out_dir`` is not a folder, holds no run nor sweep, or a result file is unreadable.
    """
    out = Path(out_dir)
    if not out.is_dir():
        raise ReportError(f"{out}: not a folder; allowed: the --out folder of rectform run "
                          "or rectform sweep")
    runs = find_runs(out, Path(video_dir) if video_dir is not None else None, videos)
    sweeps, curves, boards = find_sweeps(out), find_robustness(out), find_benchmarks(out)
    if not runs and not sweeps and not curves and not boards:
        raise ReportError(f"{out}: no summary.json, sweep.json, robustness.json or "
                          "leaderboard.json under it; allowed: the --out folder of rectform "
                          "run, sweep, robustness or benchmark")
    page = out / INDEX_FILE
    with atomic_path(page) as tmp:
        tmp.write_text(render(out, runs, sweeps, title, curves, boards), encoding="utf-8")
    return page
