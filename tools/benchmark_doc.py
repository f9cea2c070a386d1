"""The tables of docs/benchmark.md and README's headline, from the committed leaderboard.

``make benchmark`` runs ``rectform benchmark`` on the dev seeds of formation-v1 for the
built-in contenders into docs/records/benchmark/ and then ``python -m tools.benchmark_doc``,
which rewrites the blocks between the markers of docs/benchmark.md and README.md from
docs/records/benchmark/leaderboard.json (``--check``: exit 1 naming every stale block,
what ``tests/tools/test_benchmark_doc.py`` runs). Open cells (no contender succeeds in any
seed), saturated ones (every contender succeeds in every seed of every tier), the best
contender per cell and where ``nominal`` falls below ``paper`` are computed, never typed.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from sim.benchmark.leaderboard import group_table, headline_table, seeds_text
from sim.core.table import markdown
from tools.doc_block import generated_block, replace_generated

__all__ = ["BLOCKS", "RECORD", "blocks", "main"]

_ROOT = Path(__file__).resolve().parents[1]
#: The committed benchmark, relative to the repository.
RECORD = Path("docs/records/benchmark")
#: (document, block name) of every generated block.
BLOCKS = (("docs/benchmark.md", "headline"), ("docs/benchmark.md", "groups"),
          ("docs/benchmark.md", "cells"), ("docs/benchmark.md", "findings"),
          ("README.md", "readme"))


def _markers(name: str) -> tuple[str, str]:
    return f"<!-- benchmark:{name}:begin -->", f"<!-- benchmark:{name}:end -->"


def _headline(data: Mapping[str, Any]) -> str:
    s, sel = data["suite"], data["selection"]
    return (headline_table(data) + f"\n{s['name']} v{s['version']} (manifest "
            f"`{s['manifest_sha256'][:12]}`), {seeds_text(sel)}, {sel['episodes']} "
            "episodes per controller; the score's interval is a 95 % bootstrap, success's a "
            "Wilson interval.\n")


def _groups(data: Mapping[str, Any]) -> str:
    return ("Score by family:\n\n" + group_table(data, "family")
            + "\nSuccess by tier:\n\n" + group_table(data, "tier", "success")
            + "\nSuccess by robot:\n\n" + group_table(data, "robot", "success"))


def _cell_names(data: Mapping[str, Any]) -> list[str]:
    return sorted({c for e in data["controllers"].values() for c in e["cells"]})


def _cells(data: Mapping[str, Any]) -> str:
    labels = list(data["controllers"])
    rows = []
    for cell in _cell_names(data):
        row = [cell.replace("/", " / ")]
        for c in labels:
            e = data["controllers"][c]["cells"].get(cell)
            row.append("-" if e is None else
                       f"{e['score']:.2f} ({e['success']['count']}/{e['success']['runs']})")
        rows.append(row)
    return markdown(("cell (family / tier / robot)", *(f"`{c}`" for c in labels)), rows)


def _successes(data: Mapping[str, Any], cell: str) -> dict[str, tuple[int, int]]:
    out = {}
    for label, e in data["controllers"].items():
        c = e["cells"].get(cell)
        if c is not None:
            out[label] = (int(c["success"]["count"]), int(c["success"]["runs"]))
    return out


def _listed(items: Sequence[str], cells: Sequence[str] = ()) -> str:
    """Cells (``family/tier/robot``) grouped by family: a family all of whose ``cells``
    are listed reads ``family (all N)``."""
    if not items:
        return "none"
    out = []
    for family in sorted({c.split("/")[0] for c in items}):
        mine = [c for c in items if c.split("/")[0] == family]
        every = [c for c in cells if c.split("/")[0] == family]
        if every and sorted(mine) == sorted(every):
            out.append(f"`{family}` (all {len(every)})")
        else:
            out.append(f"`{family}`: " + ", ".join(c.split("/", 1)[1] for c in mine))
    return "; ".join(out)


def _findings(data: Mapping[str, Any]) -> str:
    cells = _cell_names(data)
    labels = list(data["controllers"])
    open_ = [c for c in cells if all(k == 0 for k, _ in _successes(data, c).values())]
    by_pair: dict[str, list[str]] = {}
    for c in cells:
        family, _, robot = c.split("/")
        by_pair.setdefault(f"{family}/{robot}", []).append(c)
    saturated = [p for p, cs in sorted(by_pair.items())
                 if all(k == n for c in cs for k, n in _successes(data, c).values())]
    lines = [f"- Open cells (no contender succeeds in any seed): {_listed(open_, cells)}.",
             "- Saturated (every contender succeeds in every seed of every tier), as family / "
             f"robot: {', '.join(f'`{p}`' for p in saturated) or 'none'}."]
    for label in labels:
        e = data["controllers"][label]["cells"]
        best = [c for c in cells if c in e and e[c]["score"] > 0 and e[c]["score"] >= max(
            data["controllers"][o]["cells"][c]["score"] for o in labels
            if c in data["controllers"][o]["cells"])]
        none = [c for c in cells if c in e and e[c]["success"]["count"] == 0]
        lines.append(f"- `{label}` has the best score in {len(best)} of {len(cells)} cells "
                     f"({_listed(best, cells)}); it succeeds in no seed of {len(none)} "
                     f"({_listed(none, cells)}).")
    if {"paper", "nominal"} <= set(labels):
        p, n = data["controllers"]["paper"]["cells"], data["controllers"]["nominal"]["cells"]
        below = [c for c in cells if c in p and c in n and n[c]["score"] < p[c]["score"]]
        above = [c for c in cells if c in p and c in n and n[c]["score"] > p[c]["score"]]
        lines.append(f"- `nominal` (the formation law without its safety terms) scores below "
                     f"`paper` in {len(below)} of {len(cells)} cells ({_listed(below, cells)}) "
                     f"and above it in {len(above)} ({_listed(above, cells)}).")
    return "\n".join(lines) + "\n"


_MAKERS = {"headline": _headline, "groups": _groups, "cells": _cells, "findings": _findings,
           "readme": headline_table}


def blocks(data: Mapping[str, Any]) -> dict[str, str]:
    """Every generated block's content, by name."""
    return {name: make(data) for name, make in _MAKERS.items()}


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.benchmark_doc", description=__doc__)
    ap.add_argument("--check", action="store_true", help="exit 1 naming every stale block")
    ap.add_argument("--root", type=Path, default=_ROOT, help="the repository (default: this)")
    args = ap.parse_args(argv)
    data = json.loads((args.root / RECORD / "leaderboard.json").read_text(encoding="utf-8"))
    made = blocks(data)
    stale = []
    for doc, name in BLOCKS:
        begin, end = _markers(name)
        path = args.root / doc
        if args.check:
            if generated_block(path.read_text(encoding="utf-8"), begin, end).strip() != (
                    made[name].strip()):
                stale.append(f"{doc}: block {name!r} differs from what {RECORD}/"
                             "leaderboard.json gives (python -m tools.benchmark_doc writes it)")
        else:
            replace_generated(path, begin, end, made[name])
    for line in stale:
        print(line, file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
