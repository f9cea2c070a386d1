"""The figures of README.md and docs/ that come from runs, regenerated from the records.

A figure is a block of a Markdown file between ``<!-- figure: NAME -->`` and
``<!-- /figure: NAME -->``; :data:`FIGURES` makes each one from the committed run records
(``videos/<scenario>.json``, written by ``make videos``). ``python -m tools.figures`` writes
them; ``python -m tools.figures --check`` names every figure that no longer matches what its
records give, the test suite runs that check, so a hand edit or a stale figure fails.
"""

from __future__ import annotations

import re
import statistics
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sim.ci.media import read_record
from sim.core.io import atomic_path
from sim.core.summary import Summary, check_version
from sim.report.markdown import table
from tools.figures import comparison, contenders, failures

#: The files whose figure blocks are regenerated, relative to the repository.
DOCUMENTS = ("README.md", "docs/reproducibility.md", "docs/comparison.md", "docs/paper.md")
_BLOCK = re.compile(r"(<!-- figure: (?P<name>[\w-]+) -->\n)(?P<body>.*?)"
                    r"(<!-- /figure: (?P=name) -->)", re.DOTALL)


@dataclass(frozen=True)
class Records:
    """The committed records of the shipped scenarios, by scenario name, in file order."""

    by_name: Mapping[str, Mapping[str, Any]]
    #: The comparison records (:mod:`tools.figures.comparison`), by scenario name.
    compared: Mapping[str, Mapping[str, Any]]
    #: The comparison records of docs/examples/, by scenario name.
    examples: Mapping[str, Mapping[str, Any]]
    #: The sweep records of docs/examples/sweeps/ (:mod:`tools.figures.contenders`).
    sweeps: Mapping[str, Mapping[str, Any]]
    #: The repository (the sweep table reads each sweep's timing from its file).
    root: Path

    @classmethod
    def load(cls, root: Path) -> Records:
        out: dict[str, Mapping[str, Any]] = {}
        for f in sorted((root / "scenarios").glob("*.yaml")):
            rec = read_record(root / "videos" / f"{f.stem}.json")
            if rec is not None:
                out[rec["summary"]["scenario"]] = rec
        examples = [f.stem for f in sorted((root / comparison.EXAMPLES).glob("*.yaml"))]
        return cls(out, comparison.load(root, out),
                   comparison.load(root, examples, comparison.EXAMPLE_RECORDS),
                   contenders.load_sweeps(root), root)


def _results(records: Records) -> str:
    """README's results table: one row per shipped scenario (sim.report.markdown.table),
    a sensitive figure as the median over the perturbed starts."""
    summaries = [_with_medians(r) for r in records.by_name.values()]
    return table(summaries, "videos")


def _with_medians(record: Mapping[str, Any]) -> Summary:
    """The record's summary, its sensitive figures replaced by their median over the nominal
    and the perturbed starts (``median_of`` says over how many)."""
    summary = check_version(record["summary"], "record").copy()
    spread = record.get("perturbed")
    if not spread or not spread["sensitive"]:
        return summary
    form = summary["formation"].copy()
    errors = [form["final_error"], *spread["final_error"]]
    form["final_error"], form["median_of"] = statistics.median(errors), len(errors)
    pred = dict(summary["prediction"])
    pred["observed"] = dict(pred["observed"],
                            abs_w1=statistics.median([pred["observed"]["abs_w1"],
                                                      *spread["abs_w1"]]))
    summary["formation"], summary["prediction"] = form, pred
    return summary


def _sensitivity(records: Records) -> str:
    """docs/reproducibility.md's table: each scenario's figures over starts 1e-12 m apart."""
    lines = ["| scenario | final formation error: nominal / perturbed min - max | spread | "
             "reported as |", "|---|---|---|---|"]
    for name, rec in records.by_name.items():
        p = rec.get("perturbed")
        if not p:
            continue
        nominal = rec["summary"]["formation"]["final_error"]
        values = p["final_error"]
        lines.append(f"| {name} | {nominal:.4g} / {min(values):.4g} - {max(values):.4g} | "
                     f"{p['spread']:.1e} | "
                     + (f"median of {len(values) + 1} starts" if p["sensitive"] else "the run")
                     + " |")
    return "\n".join(lines) + "\n"


def _prediction(records: Records) -> str:
    """docs/paper.md's table: the linear law's predicted |w1| beside the |w1| the boxes need
    and the |w1| the run reached."""
    lines = ["| scenario | abs w1 predicted | abs w1 the boxes need | abs w1 reached | "
             "predicted reachable |", "|---|---|---|---|---|"]
    for name, rec in records.by_name.items():
        p = rec["summary"]["prediction"]
        if p.get("abs_w1") is None:
            continue
        need = p.get("scale_needed")
        lines.append(f"| {name} | {p['abs_w1']:.3f} | "
                     f"{'-' if need is None else format(need, '.3f')} | "
                     f"{p['observed']['abs_w1']:.3f} | {'yes' if p['reachable'] else 'no'} |")
    return "\n".join(lines) + "\n"


#: Every figure, by the name its block carries.
FIGURES: dict[str, Callable[[Records], str]] = {
    "results": _results,
    "sensitivity": _sensitivity,
    "prediction": _prediction,
    "comparison": lambda r: comparison.table(r.compared),
    "comparison-ratios": lambda r: comparison.ratios(r.compared),
    "failure-causes": lambda r: failures.table(r.examples),
    "failure-evidence": lambda r: failures.evidence(r.examples),
    "contender-sweep": lambda r: contenders.sweep_table(r.root, r.sweeps),
    "braking-target": lambda r: contenders.braking_target(
        {"shipped scenarios": r.compared, "examples": r.examples, "sweeps": r.sweeps}),
}


def render(text: str, records: Records) -> str:
    """``text`` with every figure block regenerated."""
    def fill(m: re.Match[str]) -> str:
        make = FIGURES.get(m["name"])
        if make is None:
            raise KeyError(f"unknown figure {m['name']!r}; known: {', '.join(FIGURES)}")
        return m.group(1) + make(records) + m.group(4)
    return _BLOCK.sub(fill, text)


def stale(root: Path, documents: Sequence[str] = DOCUMENTS) -> list[str]:
    """``FILE: figure NAME`` for every block whose text differs from what its records give."""
    records = Records.load(root)
    out = []
    for doc in documents:
        text = (root / doc).read_text(encoding="utf-8")
        fresh = dict((m["name"], m["body"]) for m in _BLOCK.finditer(render(text, records)))
        for m in _BLOCK.finditer(text):
            if fresh[m["name"]] != m["body"]:
                out.append(f"{doc}: figure {m['name']!r} differs from what "
                           "videos/*.json give (python -m tools.figures writes it)")
    return out


def write(root: Path, documents: Sequence[str] = DOCUMENTS) -> list[str]:
    """Regenerate every block in place; the files that changed."""
    records = Records.load(root)
    changed = []
    for doc in documents:
        path = root / doc
        text = path.read_text(encoding="utf-8")
        new = render(text, records)
        if new != text:
            with atomic_path(path) as tmp:
                tmp.write_text(new, encoding="utf-8")
            changed.append(doc)
    return changed
