"""How often the diagnostics are right: ``python -m tools.diagnostics``.

Draws :data:`RUNS` leaderless scenarios from a seed (agent count, box sizes, start scale,
rotation and noise, mirror-image starts, sensing graph, an obstacle, a drift), runs each
(:data:`DURATION` s, on the process pool of :mod:`sim.batch`) and sets what the
diagnostics said against what the run did: the prediction's ``cannot_form`` grade and
the stalls, each a claim that the formation is not reached (final error at or above the
settle tolerance).
The first :data:`TUNE` runs tune :data:`~sim.diagnose.prediction.CANNOT_FORM_FACTOR` and
the stall detector's :data:`~sim.diagnose.stall.HORIZON` (each the threshold that maximises
the smaller of precision and recall there); the others, held out, are reported: precision,
recall and false alarm rate with Wilson 95 % intervals.
``--write`` puts the tables in docs/diagnostics.md (between its markers).
"""

from __future__ import annotations

import argparse
import functools
import itertools
import json
import math
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sim.batch.backends import make_backend
from sim.batch.execute import run_rows
from sim.batch.stats import wilson
from sim.batch.task import Task, guarded_row
from sim.core.io import atomic_path
from sim.diagnose.prediction import CANNOT_FORM_FACTOR
from sim.diagnose.stall import HORIZON
from sim.pipeline.simulation import Simulation
from sim.scenario import ScenarioError, ScenarioWarning, loads
from tools.doc_block import replace_generated

__all__ = ["DURATION", "RUNS", "TOLERANCE", "TUNE", "confusion", "family", "main", "stalled",
           "tables", "tune", "tune_horizon", "work"]

RUNS, TUNE = 300, 100
#: Seconds simulated per run, and the final error below which the formation is reached.
DURATION, TOLERANCE = 15.0, 0.05
BASE_SEED = 2026
DOC = Path(__file__).resolve().parents[1] / "docs" / "diagnostics.md"
BEGIN, END = "<!-- measure:begin -->", "<!-- measure:end -->"


def family(k: int, base: int = BASE_SEED) -> str:
    """The text of scenario ``k`` of the family (JSON, which the YAML loader reads)."""
    return valid_draw(_draw, k, base, "family")


def valid_draw(draw: Callable[[np.random.Generator, int], dict[str, Any]], k: int, base: int,
               label: str) -> str:
    """The first of 50 seeded draws of scenario ``k`` that builds (boxes that overlap at the
    start, a link beyond R_m, an obstacle on a box: drawn again), as JSON text."""
    for attempt in range(50):
        rng = np.random.default_rng(np.random.SeedSequence([base, k, attempt]))
        text = json.dumps(draw(rng, k))
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ScenarioWarning)
                loads(text, f"{label}[{k}]").build()
        except ScenarioError:
            continue
        return text
    raise RuntimeError(f"{label}[{k}]: no valid draw in 50 attempts")


def _draw(rng: np.random.Generator, k: int) -> dict[str, Any]:
    n = int(rng.integers(4, 9))
    beta = np.exp(2j * np.pi * np.arange(n) / n)
    start = rng.uniform(0.5, 3.0) * np.exp(1j * rng.uniform(0, 2 * np.pi)) * beta
    if rng.random() < 0.3:
        start = np.conj(start)  # the mirror image: w1 near 0
    start = start + rng.uniform(0.0, 0.4) * (rng.standard_normal(n)
                                             + 1j * rng.standard_normal(n))
    length = rng.uniform(0.3, 1.1, n)
    width = length * rng.uniform(0.3, 0.7, n)
    heading = rng.uniform(0, np.pi, n)
    agents = [{"pose": [float(p.real), float(p.imag), float(h)], "size": [float(a), float(b)]}
              for p, h, a, b in zip(start, heading, length, width, strict=True)]
    out: dict[str, Any] = {
        "name": f"family_{k}", "seed": k, "agents": agents,
        "formation": {"polygon": {"radius": 1.0}},
        "sensing": {"circulant": [1, 2, 3] if n >= 6 and rng.random() < 0.5 else [1, 2]},
        "gains": {"alpha": "auto", "mu3": 5.0, "mu4": 1.0, "r_a": 0.1, "R_a": 0.6,
                  "r_m": 6.5, "R_m": 8.0, "eps": 0.2},
        "timing": {"duration": DURATION, "dt": 0.01, "substeps": 2},
        "expect": {"collision_free": True},
    }
    if rng.random() < 0.4:
        a = rng.uniform(0, 2 * np.pi)
        out["initial"] = {"v_tilde": [0.3 * math.cos(a), 0.3 * math.sin(a)]}
    if rng.random() < 0.3:
        c = start.mean() + 3.0 * np.exp(1j * rng.uniform(0, 2 * np.pi))
        out["obstacles"] = [{"centre": [float(c.real), float(c.imag)],
                             "heading": float(rng.uniform(0, np.pi)),
                             "size": [float(rng.uniform(0.3, 1.5)),
                                      float(rng.uniform(0.2, 0.8))]}]
    return out


def work(task: Task) -> dict[str, Any]:
    """One run of the family: what the diagnostics said and what the run did."""
    def simulate() -> dict[str, Any]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ScenarioWarning)
            sim = Simulation(loads(task.text, task.source).build())
        while not sim.done:
            sim.step()
        s = sim.result().summary
        pred = s["prediction"]
        w1 = pred["abs_w1"]
        return {
            "index": task.index, "seed": task.seed, "status": s["status"],
            "final_error": s["formation"]["final_error"],
            "reached": s["formation"]["final_error"] < TOLERANCE,
            "grade": pred["grade"]["kind"], "scale_range": pred["grade"]["scale_range"],
            "separated": pred["separated"], "links_held": pred["links_held"],
            "clear_of_obstacles": (pred["obstacle_distance"] is None
                                   or pred["obstacle_distance"] > pred["R_a"]),
            "factor": pred["scale_needed"] / w1 if w1 > 0 else math.inf,
            "no_scale": pred["scale_needed"] >= pred["scale_limit"],
            "observed_w1": pred["observed"]["abs_w1"],
            # a stall occurs at a horizon below the first, is open at the end below the
            # second (the rows do not depend on the horizon the code has)
            "stall_windows": sim.stalls.most_windows,
            "stall_windows_end": sim.stalls.last_windows,
        }

    return guarded_row(task.index, task.seed, simulate)


def _run_all(runs: int, workers: int | None) -> list[dict[str, Any]]:
    tasks = [Task(family(k), f"family[{k}]", k, k) for k in range(runs)]
    rows = run_rows(make_backend(None, workers, runs, job=work), tasks)
    return [rows[k] for k in range(runs)]


def cannot_form(row: Mapping[str, Any], factor: float) -> bool:
    """The ``cannot_form`` grade of a row's prediction with the threshold ``factor``."""
    return bool(not row["clear_of_obstacles"] or row["no_scale"]
                or (not row["separated"] and row["factor"] >= factor))


def _cannot_form_at(factor: float, row: Mapping[str, Any]) -> bool:
    return cannot_form(row, factor)


def confusion(rows: Sequence[Mapping[str, Any]],
              claim: Callable[[Mapping[str, Any]], bool]) -> dict[str, Any]:
    """Counts and rates of ``claim`` (the formation is not reached) against the runs."""
    tp = sum(1 for r in rows if claim(r) and not r["reached"])
    fp = sum(1 for r in rows if claim(r) and r["reached"])
    fn = sum(1 for r in rows if not claim(r) and not r["reached"])
    tn = sum(1 for r in rows if not claim(r) and r["reached"])

    def rate(k: int, n: int) -> dict[str, Any]:
        return {"k": k, "n": n, "rate": k / n if n else None,
                "ci95": list(wilson(k, n)) if n else None}

    return {"tp": tp, "fp": fp, "fn": fn, "tn": tn, "precision": rate(tp, tp + fp),
            "recall": rate(tp, tp + fn), "false_alarm_rate": rate(fp, fp + tn)}


def stalled(row: Mapping[str, Any], horizon: float) -> bool:
    """Whether a row's run stalls with the stall detector's horizon ``horizon``."""
    return bool(row["stall_windows"] > horizon)


def _threshold(rows: Sequence[Mapping[str, Any]], key: str, default: float,
               claim: Callable[[float, Mapping[str, Any]], bool]) -> float:
    """The threshold on ``row[key]`` that maximises min(precision, recall) of ``claim``.

    The candidates are the midpoints between consecutive finite values seen (a threshold on
    a seen value would decide that run by a rounding); among equal scores, the higher
    precision, then the lower threshold; ``default`` when there are none.
    """
    seen: list[float] = sorted({float(r[key]) for r in rows if math.isfinite(r[key])})
    best, best_key = default, (-1.0, -1.0)
    for lo, hi in itertools.pairwise(seen):
        f = (lo + hi) / 2
        c = confusion(rows, functools.partial(claim, f))
        p, rec = c["precision"]["rate"] or 0.0, c["recall"]["rate"] or 0.0
        if (min(p, rec), p) > best_key:
            best, best_key = f, (min(p, rec), p)
    return best


def tune(rows: Sequence[Mapping[str, Any]]) -> float:
    """The factor that maximises min(precision, recall) of ``cannot_form`` on ``rows``."""
    return _threshold(rows, "factor", CANNOT_FORM_FACTOR, _cannot_form_at)


def _stalled_at(horizon: float, row: Mapping[str, Any]) -> bool:
    return stalled(row, horizon)


def tune_horizon(rows: Sequence[Mapping[str, Any]]) -> float:
    """The stall horizon that maximises min(precision, recall) of "any stall" on ``rows``."""
    return _threshold(rows, "stall_windows", HORIZON, _stalled_at)


def _cell(r: Mapping[str, Any]) -> str:
    if r["rate"] is None:
        return "-"
    lo, hi = r["ci95"]
    return f"{r['rate']:.2f} [{lo:.2f}, {hi:.2f}] ({r['k']}/{r['n']})"


def tables(rows: Sequence[Mapping[str, Any]], tuned: float, tuned_horizon: float) -> str:
    """The Markdown the docs hold: held-out confusion tables and the reshaped check
    (``tuned`` and ``tuned_horizon``: the factor and the horizon the tuning runs give)."""
    ran = [r for r in rows if r.get("reached") is not None]
    held = [r for r in ran if r["index"] >= TUNE]
    claims = {
        f"prediction `cannot_form` (factor {CANNOT_FORM_FACTOR:g})":
            lambda r: cannot_form(r, CANNOT_FORM_FACTOR),
        f"any stall (horizon {HORIZON:g})": lambda r: stalled(r, HORIZON),
        "a stall still open at the end": lambda r: r["stall_windows_end"] > HORIZON,
    }
    lines = [f"Held-out runs {TUNE}..{len(rows) - 1} ({len(held)} ran; "
             f"{sum(not r['reached'] for r in held)} did not reach the formation, final "
             f"error >= {TOLERANCE:g} after {DURATION:g} s). Factor tuned on runs "
             f"0..{TUNE - 1}: {tuned:.3g}; the code's `CANNOT_FORM_FACTOR`: "
             f"{CANNOT_FORM_FACTOR:g}. Stall horizon tuned on them: {tuned_horizon:.3g} "
             f"windows; the code's `HORIZON`: {HORIZON:g}.", "",
             "| claim: not reached | TP | FP | FN | TN | precision | recall | false alarm rate |",
             "|---|---|---|---|---|---|---|---|"]
    for label, claim in claims.items():
        c = confusion(held, claim)
        lines.append(f"| {label} | {c['tp']} | {c['fp']} | {c['fn']} | {c['tn']} | "
                     f"{_cell(c['precision'])} | {_cell(c['recall'])} | "
                     f"{_cell(c['false_alarm_rate'])} |")
    def graded(r: Mapping[str, Any]) -> str:  # the grade with the code's factor
        if r["separated"] and r["links_held"] and r["clear_of_obstacles"]:
            return "reached"
        return "cannot_form" if cannot_form(r, CANNOT_FORM_FACTOR) else "reshaped"

    reshaped = [r for r in held if graded(r) == "reshaped"]
    inside = sum(1 for r in reshaped if r["scale_range"] is not None
                 and r["scale_range"][0] <= r["observed_w1"] * 1.0001
                 and r["observed_w1"] < (r["scale_range"][1] or math.inf))
    reached = sum(1 for r in reshaped if r["reached"])
    lines += ["", f"Graded `reshaped`: {len(reshaped)} held-out runs, {reached} reached the "
              f"formation, {inside} ended with |w1| in the range the grade gave. Graded "
              f"`reached`: {sum(1 for r in held if graded(r) == 'reached')} runs, "
              f"{sum(1 for r in held if graded(r) == 'reached' and r['reached'])} reached it."]
    return "\n".join(lines)


def measurement_cli(prog: str, description: str | None, runs: int,
                    run: Callable[[int, int | None], list[dict[str, Any]]],
                    table: Callable[[list[dict[str, Any]]], str], block: tuple[str, str],
                    argv: Sequence[str] | None = None) -> int:
    """A measurement's command line: ``--runs`` drawn runs on ``--workers`` (or the rows of
    ``--from-rows``), the rows written to ``--rows``, the ``table`` printed and, with
    ``--write``, put between ``block``'s markers in docs/diagnostics.md."""
    ap = argparse.ArgumentParser(prog=prog, description=description)
    ap.add_argument("--runs", type=int, default=runs)
    ap.add_argument("--workers", type=int)
    ap.add_argument("--rows", type=Path, help="also write the rows (JSON) here")
    ap.add_argument("--from-rows", type=Path, help="tabulate these rows instead of running")
    ap.add_argument("--write", action="store_true", help=f"update {DOC}")
    args = ap.parse_args(argv)
    if args.from_rows:
        rows = json.loads(args.from_rows.read_text())
    else:
        rows = run(args.runs, args.workers)
    if args.rows:
        with atomic_path(args.rows) as tmp:
            tmp.write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    text = table(rows)
    print(text)
    if args.write:
        replace_generated(DOC, *block, text + "\n")
    return 0


def _tables(rows: list[dict[str, Any]]) -> str:
    ran = [r for r in rows if r.get("reached") is not None]
    tuning = [r for r in ran if r["index"] < TUNE]
    return tables(rows, tune(tuning), tune_horizon(tuning))


def main(argv: Sequence[str] | None = None) -> int:
    return measurement_cli("python -m tools.diagnostics", __doc__, RUNS, _run_all, _tables,
                           (BEGIN, END), argv)


if __name__ == "__main__":
    sys.exit(main())
