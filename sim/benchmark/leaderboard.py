"""The leaderboard of a benchmark: ``leaderboard.json`` made from the rows of
``episodes.jsonl`` (and only from them, so ``--verify`` can make it again), its Markdown
tables, the ``--gate`` levels and the JUnit file.
"""

from __future__ import annotations

import hashlib
import json
import operator
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from sim.benchmark.contenders import BenchmarkError
from sim.benchmark.score import BOOTSTRAP, BOOTSTRAP_SEED, summarize
from sim.core.io import atomic_path
from sim.core.provenance import provenance
from sim.core.table import markdown
from sim.core.xmltext import seconds, xml_text

__all__ = ["GATE_KEYS", "HEADLINE", "LEADERBOARD_FILE", "MARKDOWN_FILE", "SCORE_RULE",
           "build", "gate", "gate_problems", "group_table", "headline_rows", "headline_table",
           "leaderboard_markdown", "parse_gate", "rate_cell", "rows_sha256", "score_cell",
           "seeds_text", "write_json", "write_junit", "write_markdown"]

LEADERBOARD_FILE, MARKDOWN_FILE = "leaderboard.json", "leaderboard.md"
#: The score as leaderboard.json states it.
SCORE_RULE = ("s = success x T_ref / clip(T_form, T_ref, 4 T_ref); headline: the unweighted "
              "mean over cells (family x tier x robot) of the seed means")


def rows_sha256(rows: Sequence[Mapping[str, Any]]) -> str:
    """SHA-256 of rows as ``episodes.jsonl`` holds them, in (controller, episode) order,
    without ``wall_time`` (the machine's, not the episode's): what the leaderboard was made
    from."""
    def canon(r: Mapping[str, Any]) -> str:
        return json.dumps({k: v for k, v in r.items() if k != "wall_time"}, sort_keys=True,
                          allow_nan=False)

    h = hashlib.sha256()
    for r in sorted(rows, key=lambda r: (str(r["controller"]), str(r["episode_id"]))):
        h.update(canon(r).encode() + b"\n")
    return h.hexdigest()


def build(suite: Mapping[str, Any], selection: Mapping[str, Any],
          records: Mapping[str, Mapping[str, Any]],
          rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The content of ``leaderboard.json``.

    Parameters
    ----------
    suite : Mapping
        ``name``, ``version`` and ``manifest_sha256``.
    selection : Mapping
        The cells and seeds run (families, tiers, robots, seeds, quick).
    records : Mapping
        Each controller's label -> what it is (:meth:`~sim.benchmark.contenders.Entrant.record`),
        in leaderboard order.
    rows : sequence of Mapping
        Every row (``episodes.jsonl``).

    Returns
    -------
    dict
        ``suite``, ``selection``, ``rectform`` (versions and platform,
        :func:`sim.core.provenance.provenance`), ``score`` (the rule, the bootstrap's
        resamples and seed) and ``controllers``: label -> its record (``controller``),
        :func:`sim.benchmark.score.summarize` of its rows and ``rows_sha256``.
    """
    out: dict[str, Any] = {
        "suite": dict(suite), "selection": dict(selection), "rectform": provenance(),
        "score": {"rule": SCORE_RULE, "bootstrap": {"resamples": BOOTSTRAP,
                                                     "seed": BOOTSTRAP_SEED}},
        "controllers": {}}
    for label, record in records.items():
        mine = [r for r in rows if r["controller"] == label]
        out["controllers"][label] = {"controller": dict(record), **summarize(mine),
                                     "rows_sha256": rows_sha256(mine)}
    return out


def write_json(path: Path, data: Mapping[str, Any]) -> None:
    """Write ``data`` as indented JSON, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")


def write_markdown(path: Path, data: Mapping[str, Any]) -> None:
    """Write ``leaderboard.md`` (:func:`leaderboard_markdown`), atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(leaderboard_markdown(data), encoding="utf-8")


# --------------------------------------------------------------------------------------
# Markdown
# --------------------------------------------------------------------------------------


def score_cell(entry: Mapping[str, Any]) -> str:
    """A score with its bootstrap interval, ``0.712 [0.650, 0.770]``."""
    s = entry["score"]
    if s["mean"] is None:
        return "-"
    if s["ci95"] is None:
        return f"{s['mean']:.3f} (one seed per cell)"
    lo, hi = s["ci95"]
    return f"{s['mean']:.3f} [{lo:.3f}, {hi:.3f}]"


def rate_cell(entry: Mapping[str, Any]) -> str:
    """A success rate with its Wilson interval and counts."""
    p = entry["success"]
    if p["rate"] is None:
        return "-"
    lo, hi = p["ci95"]
    return f"{p['rate']:.2f} [{lo:.2f}, {hi:.2f}] ({p['count']}/{p['runs']})"


#: The headline table's columns.
HEADLINE = ("controller", "score [95 % CI]", "success [95 % CI]", "episodes", "errors")


def headline_rows(data: Mapping[str, Any]) -> list[list[str]]:
    """One row per controller (:data:`HEADLINE`), best score first."""
    ranked = sorted(data["controllers"].items(),
                    key=lambda kv: -(kv[1]["score"]["mean"] or 0.0))
    return [[label, score_cell(e), rate_cell(e), str(e["episodes"]),
             str(e["errors"]) + ("" if e["complete"] else " (incomplete)")]
            for label, e in ranked]


def headline_table(data: Mapping[str, Any]) -> str:
    """The headline as Markdown: score with its bootstrap interval, success with its Wilson
    interval, episodes and errors per controller."""
    rows = [[f"`{r[0]}`", *r[1:]] for r in headline_rows(data)]
    return markdown(HEADLINE, rows)


def group_table(data: Mapping[str, Any], group: str, what: str = "score") -> str:
    """Controllers as columns, the groups (``family``, ``tier`` or ``robot``) as rows; each
    cell the group's score (or success rate) with its interval."""
    labels = list(data["controllers"])
    names = sorted({g for e in data["controllers"].values() for g in e[f"by_{group}"]})
    show = score_cell if what == "score" else rate_cell
    rows = [[name] + [show(data["controllers"][c][f"by_{group}"][name])
                      if name in data["controllers"][c][f"by_{group}"] else "-"
                      for c in labels] for name in names]
    return markdown((group, *(f"`{c}`" for c in labels)), rows)


def seeds_text(selection: Mapping[str, Any]) -> str:
    """The seeds of a selection in words: ``dev seeds``, ``seeds 0, 1``, ``seed 7``, with
    ``(quick)`` for one seed per cell."""
    seeds = selection["seeds"]
    if isinstance(seeds, str):
        text = f"{seeds} seeds"
    elif isinstance(seeds, int):
        text = f"seed {seeds}"
    else:
        text = "seeds " + ", ".join(map(str, seeds))
    return text + (" (quick)" if selection.get("quick") else "")


def leaderboard_markdown(data: Mapping[str, Any]) -> str:
    """``leaderboard.md``: the headline, then score by family and success by tier and
    robot."""
    s, sel = data["suite"], data["selection"]
    head = (f"# {s['name']} v{s['version']} leaderboard\n\nManifest SHA-256 "
            f"`{s['manifest_sha256']}`; {seeds_text(sel)}; rectform "
            f"{data['rectform']['versions']['rectform']}. {SCORE_RULE}.\n\n")
    parts = [head, headline_table(data), "\n## Score by family\n\n",
             group_table(data, "family"), "\n## Success by tier\n\n",
             group_table(data, "tier", "success"), "\n## Success by robot\n\n",
             group_table(data, "robot", "success")]
    return "".join(parts)


# --------------------------------------------------------------------------------------
# --gate
# --------------------------------------------------------------------------------------

_OPS: dict[str, Callable[[float, float], bool]] = {
    ">=": operator.ge, "<=": operator.le, ">": operator.gt, "<": operator.lt}
#: What ``--gate`` can hold a controller to: a rate over its episodes or its score.
GATE_KEYS: dict[str, Callable[[Mapping[str, Any]], bool]] = {
    "success": lambda r: r["success"] is True,
    "collision_free": lambda r: r["contacts"] == 0,  # None: the episode gave no result
    "connectivity_kept": lambda r: r["links_lost"] == 0,
    "formed": lambda r: r["formed"] is True,
}
_GATE = re.compile(r"^\s*([a-z_]+)\s*(>=|<=|>|<)\s*([0-9.eE+-]+)\s*$")


def parse_gate(text: str) -> tuple[str, str, float]:
    """``'collision_free>=0.99'`` as (key, operator, level).

    Raises
    ------
    BenchmarkError
        Not of that form, or a key not in :data:`GATE_KEYS` nor ``score``.
    """
    m = _GATE.match(text)
    allowed = ", ".join([*GATE_KEYS, "score"])
    if m is None:
        raise BenchmarkError(f"--gate: got {text!r}; allowed: KEY OP LEVEL, e.g. "
                             f"'collision_free>=0.99', KEY one of {allowed}, OP one of "
                             f"{', '.join(_OPS)}")
    key, op, level = m.group(1), m.group(2), m.group(3)
    if key not in GATE_KEYS and key != "score":
        raise BenchmarkError(f"--gate: key {key!r}; allowed: {allowed}")
    try:
        value = float(level)
    except ValueError:
        raise BenchmarkError(f"--gate: level {level!r}; allowed: a number") from None
    return key, op, value


def gate(key: str, rows: Sequence[Mapping[str, Any]], entry: Mapping[str, Any]) -> float:
    """A controller's value of ``key``: its headline score, or the rate of its episodes
    that pass :data:`GATE_KEYS` ``[key]`` (0 for no episode)."""
    if key == "score":
        return float(entry["score"]["mean"] or 0.0)
    return sum(1 for r in rows if GATE_KEYS[key](r)) / len(rows) if rows else 0.0


def gate_problems(gates: Sequence[tuple[str, str, float]], data: Mapping[str, Any],
                  rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Each controller that misses a gate, with its value."""
    out = []
    for label, entry in data["controllers"].items():
        mine = [r for r in rows if r["controller"] == label]
        for key, op, level in gates:
            got = gate(key, mine, entry)
            if not _OPS[op](got, level):
                out.append(f"{label}: {key} = {got:.4g}, gate {key}{op}{level:g}")
    return out


# --------------------------------------------------------------------------------------
# JUnit
# --------------------------------------------------------------------------------------


def _why(r: Mapping[str, Any]) -> str:
    """Why an episode that gave a result did not succeed."""
    if r["status"] != "completed":
        return f"{r['status']}: {r['reason']}"
    parts = []
    if not r["formed"]:
        parts.append(f"formation error {r['final_error']} not below the tolerance by the "
                     "time limit")
    if r["contacts"]:
        parts.append(f"{r['contacts']} contact(s), the first after "
                     f"{r['first_contact_cause'] or 'no known cause'}")
    if r["links_lost"]:
        parts.append(f"{r['links_lost']} maintained link(s) lost")
    return "; ".join(parts) or "not successful"


def write_junit(path: Path, suite: str, rows: Sequence[Mapping[str, Any]]) -> None:
    """JUnit XML, one ``testcase`` per episode (``classname`` suite.controller, ``name``
    the episode id): a ``failure`` for an episode that did not succeed, an ``error`` for one
    whose run gave no result."""
    root = ET.Element("testsuites", name=f"rectform benchmark {suite}")
    by: dict[str, list[Mapping[str, Any]]] = {}
    for r in rows:
        by.setdefault(str(r["controller"]), []).append(r)
    for label, mine in by.items():
        ts = ET.SubElement(root, "testsuite", name=xml_text(f"{suite}.{label}"),
                           tests=str(len(mine)))
        fails = errors = 0
        wall = 0.0
        for r in mine:
            wall += float(r["wall_time"] or 0.0)
            tc = ET.SubElement(ts, "testcase", classname=xml_text(f"{suite}.{label}"),
                               name=xml_text(str(r["episode_id"])),
                               time=seconds(float(r["wall_time"] or 0.0)))
            if r["status"] == "error":
                errors += 1
                ET.SubElement(tc, "error", type="error",
                              message=xml_text(str(r["reason"]))).text = xml_text(
                                  str(r["reason"]))
            elif not r["success"]:
                fails += 1
                ET.SubElement(tc, "failure", type="episode",
                              message=xml_text(_why(r)))
            ET.SubElement(tc, "system-out").text = xml_text(
                f"score {r['score']:.4f}; time to form {r['time_to_form']}; replay: "
                f"{r['command']}")
        ts.set("failures", str(fails))
        ts.set("errors", str(errors))
        ts.set("time", seconds(wall))
    root.set("tests", str(len(rows)))
    tree = ET.ElementTree(root)
    ET.indent(tree)
    with atomic_path(path) as tmp:
        tree.write(tmp, encoding="utf-8", xml_declaration=True)

