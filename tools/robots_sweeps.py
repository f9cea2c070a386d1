"""The measured table of docs/robots.md: unicycles against double integrators over drawn
starts, from the rows of ``rectform sweep``.

Each shipped differential-drive scenario of :data:`SWEEPS` gives two sweep scenarios
(:func:`variant`): the file itself with a ``randomize:`` block, and the same file with its
boxes made double integrators under the same speed limit (the unicycle's ``max_speed``,
what its wheels allow unless given) and, for both, the same bound on the commanded
acceleration (``disturbances.actuation.max_accel``). Both keep the file's seed, so run
``k`` of the two sweeps starts from the same draw. The steps::

    python -m tools.robots_sweeps files out/robots
    rectform sweep out/robots/NAME.yaml --runs 200 --workers 1 --out out/robots/NAME  # each
    python -m tools.robots_sweeps store out/robots

``files`` writes the four sweep scenarios; ``store`` keeps the rows of their sweeps in
docs/records/robots.json (the runs both models of a scenario finished, up to :data:`RUNS`)
and rewrites the table between the markers of docs/robots.md; ``table`` (no folder)
rewrites the table from the stored rows alone.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from sim.batch.rows import read_rows
from sim.batch.stats import wilson
from sim.core.io import atomic_path
from sim.scenario.dynamics import DynamicsSpec, limits
from tools.doc_block import replace_generated

__all__ = ["BEGIN", "DOC", "END", "KEPT", "MODELS", "RECORD", "RUNS", "SWEEPS", "main",
           "store", "table", "variant"]

_ROOT = Path(__file__).resolve().parents[1]
DOC = _ROOT / "docs" / "robots.md"
RECORD = _ROOT / "docs" / "records" / "robots.json"
BEGIN, END = "<!-- sweeps:begin -->", "<!-- sweeps:end -->"
RUNS = 200
MODELS = ("unicycle", "double_integrator")
#: Shipped scenario -> what each drawn start perturbs, and the bound on the commanded
#: acceleration (m/s^2) both models get.
SWEEPS: dict[str, dict[str, Any]] = {
    "theorem1_swap_unicycle": {
        "randomize": {"position": {"dist": "normal", "sigma": 0.1, "clip": [-0.3, 0.3]},
                      "heading": {"dist": "normal", "sigma": 0.3}},
        "max_accel": 3.0},
    "robotarium_arena": {
        "randomize": {"position": {"dist": "normal", "sigma": 0.03, "clip": [-0.1, 0.1]}},
        "max_accel": 1.0},
}
#: Statuses of the runs that simulated (the others found no valid draw, or raised).
_RAN = ("completed", "diverged")
#: The columns of a sweep row the record keeps.
KEPT = ("index", "seed", "status", "collision_free", "contacts", "min_clearance",
        "final_error", "settle_time", "wheel_saturation")


def _speed_limit(dynamics: Mapping[str, Any]) -> float:
    """The unicycle's forward speed limit: ``max_speed``, or what its wheels allow."""
    return float(limits((DynamicsSpec(**dynamics).resolved(),))["max_speed"][0])


def variant(name: str, model: str) -> str:
    """The YAML text of the sweep of shipped scenario ``name`` (a key of :data:`SWEEPS`)
    under ``model`` (one of :data:`MODELS`)."""
    doc = yaml.safe_load((_ROOT / "scenarios" / f"{name}.yaml").read_text(encoding="utf-8"))
    plan = SWEEPS[name]
    if model == "double_integrator":
        doc["dynamics"] = {"model": model, "max_speed": _speed_limit(doc["dynamics"])}
    elif model != "unicycle":
        raise ValueError(f"model {model!r}; allowed: {', '.join(MODELS)}")
    doc["name"] = f"{name}_{model}_sweep"
    doc["randomize"] = plan["randomize"]
    doc["disturbances"] = {"actuation": {"max_accel": plan["max_accel"]}}
    doc.pop("video", None)
    return yaml.safe_dump(doc, sort_keys=False)


def _sweeps() -> list[tuple[str, str]]:
    return [(name, model) for name in SWEEPS for model in MODELS]


def _label(name: str, model: str) -> str:
    return f"{name}_{model}"


def files(out: Path) -> None:
    """Write the sweep scenarios into ``out`` as ``<scenario>_<model>.yaml``."""
    out.mkdir(parents=True, exist_ok=True)
    for name, model in _sweeps():
        with atomic_path(out / f"{_label(name, model)}.yaml") as tmp:
            tmp.write_text(variant(name, model), encoding="utf-8")


def _prefix(rows: Mapping[int, Any], runs: int) -> int:
    """How many of runs ``0, 1, ...`` (at most ``runs``) ``rows`` holds without a gap."""
    n = 0
    while n < runs and n in rows:
        n += 1
    return n


def store(out: Path, runs: int = RUNS) -> dict[str, Any]:
    """The record of the sweeps in ``out``, written to :data:`RECORD`: for each scenario,
    the runs ``0 .. k - 1`` that both of its sweeps finished (``k`` at most ``runs``; a
    sweep still under way contributes what it has, and the table says how many).

    Raises
    ------
    SystemExit
        A sweep has no rows.
    """
    record: dict[str, Any] = {"runs": runs, "sweeps": {}}
    for name in SWEEPS:
        found = {model: read_rows(out / _label(name, model) / "runs.jsonl")[0]
                 for model in MODELS}
        k = min(_prefix(rows, runs) for rows in found.values())
        if k == 0:
            raise SystemExit(f"{out}: no finished runs of both sweeps of {name}; run them "
                             "first")
        for model, rows in found.items():
            record["sweeps"][_label(name, model)] = {
                "scenario": name, "model": model, "max_accel": SWEEPS[name]["max_accel"],
                "rows": [{key: rows[i][key] for key in KEPT} for i in range(k)]}
    with atomic_path(RECORD) as tmp:
        tmp.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    return record


def _rate(count: int, runs: int) -> str:
    lo, hi = wilson(count, runs)
    return f"{count}/{runs} [{lo:.2f}, {hi:.2f}]"


def _tolerance(name: str) -> float:
    doc = yaml.safe_load((_ROOT / "scenarios" / f"{name}.yaml").read_text(encoding="utf-8"))
    return float(doc["expect"]["formation_error_below"])


def table(record: Mapping[str, Any]) -> str:
    """The markdown block: one row per sweep, over the runs that simulated (a draw that
    found no valid start is counted apart), with 95 % Wilson intervals on the rates."""
    lines = ["| scenario | model | runs | collision-free | formation reached | settled "
             "(< 0.05) | median settle time (s) | wheels saturated: median, largest share "
             "of substeps |", "|---|---|---|---|---|---|---|---|"]
    for sweep in record["sweeps"].values():
        ran = [r for r in sweep["rows"] if r["status"] in _RAN]
        n, tol = len(ran), _tolerance(sweep["scenario"])
        other = len(sweep["rows"]) - n
        free = sum(bool(r["collision_free"]) for r in ran)
        reached = sum(r["final_error"] is not None and r["final_error"] < tol for r in ran)
        settle = [r["settle_time"] for r in ran if r["settle_time"] is not None]
        wheels = [r["wheel_saturation"] for r in ran if r["wheel_saturation"] is not None]
        median = f"{statistics.median(settle):.1f}" if settle else "-"
        sat = (f"{statistics.median(wheels):.3f}, {max(wheels):.3f}" if wheels
               else "no wheels")
        runs = f"{n}" + (f" ({other} without a valid draw)" if other else "")
        lines.append(f"| `{sweep['scenario']}` | {sweep['model']} | {runs} | "
                     f"{_rate(free, n)} | {_rate(reached, n)} (< {tol:g}) | "
                     f"{_rate(len(settle), n)} | {median} | {sat} |")
    accel = ", ".join(f"`{name}` {plan['max_accel']:g} m/s^2" for name, plan in SWEEPS.items())
    lines += ["", "Runs: the drawn starts `0 .. runs - 1` of each sweep, the same seeds for "
              f"both models; commanded acceleration bounded by {accel}; formation reached: "
              "final error at the centres below the scenario's `formation_error_below`; "
              "settle time over the runs that settled."]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """``files OUT``, ``store OUT`` or ``table`` (module docstring)."""
    parser = argparse.ArgumentParser(prog="python -m tools.robots_sweeps")
    parser.add_argument("step", choices=("files", "store", "table"))
    parser.add_argument("out", nargs="?", type=Path)
    args = parser.parse_args(argv)
    if args.step in ("files", "store") and args.out is None:
        parser.error(f"{args.step} needs the sweeps' folder")
    if args.step == "files":
        files(args.out)
        return 0
    record = (store(args.out) if args.step == "store"
              else json.loads(RECORD.read_text(encoding="utf-8")))
    replace_generated(DOC, BEGIN, END, table(record))
    return 0


if __name__ == "__main__":
    sys.exit(main())
