"""How often the pre-run speed warning is right: ``python -m tools.speed_measure``.

Draws :data:`RUNS` scenarios of crossing agents from a seed (4 to 6 boxes on a polygon,
some pairs started at each other's places so their paths cross, the formation's radius,
alpha's factor over its bound and mu3 drawn per run, an obstacle in the middle of 40 % of
them), runs each for :data:`DURATION` s on the sweep's process pool, and sets the warning of
:mod:`sim.diagnose.speed` (the claim "this run has a contact") against pymunk's contacts.
``--write`` puts the table in docs/diagnostics.md (between its markers).
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sim.batch.backends import make_backend
from sim.batch.execute import run_rows
from sim.batch.task import Task, guarded_row
from sim.diagnose import speed
from sim.pipeline.simulation import Simulation
from sim.scenario import ScenarioWarning, loads
from tools.diagnostics import confusion, measurement_cli, valid_draw

__all__ = ["BEGIN", "DOC", "DURATION", "END", "RUNS", "family", "main", "table", "work"]

RUNS = 120
DURATION = 10.0
BASE_SEED = 35
DOC = Path(__file__).resolve().parents[1] / "docs" / "diagnostics.md"
BEGIN, END = "<!-- speed:begin -->", "<!-- speed:end -->"


def _draw(rng: np.random.Generator, k: int) -> dict[str, Any]:
    n = int(rng.integers(4, 7))
    radius = float(rng.uniform(1.5, 5.0))
    beta = np.exp(2j * np.pi * np.arange(n) / n)
    order = np.arange(n)
    for _ in range(int(rng.integers(1, n // 2 + 1))):
        a, b = rng.choice(n, 2, replace=False)
        order[[a, b]] = order[[b, a]]  # a and b start at each other's places
    start = radius * beta[order] + 0.1 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    length = rng.uniform(0.4, 1.2, n)
    agents = [{"pose": [float(p.real), float(p.imag), float(h)],
               "size": [float(a), float(a * rng.uniform(0.4, 0.6))]}
              for p, h, a in zip(start, rng.uniform(0, np.pi, n), length, strict=True)]
    out: dict[str, Any] = {
        "name": f"speed_{k}", "seed": k, "agents": agents,
        "formation": {"polygon": {"radius": radius}},
        "sensing": {"circulant": [1, 2]},
        "gains": {"alpha": "auto", "mu3": float(np.exp(rng.uniform(np.log(0.5), np.log(15.0)))),
                  "mu4": 1.0, "r_a": 0.1, "R_a": 0.6, "r_m": 2 * radius + 4.0,
                  "R_m": 2 * radius + 6.0, "eps": 0.2},
        "timing": {"duration": DURATION, "dt": 0.01, "substeps": 4},
        "expect": {"collision_free": True},
    }
    if rng.random() < 0.4:
        out["obstacles"] = [{"centre": [float(rng.uniform(-0.5, 0.5)),
                                        float(rng.uniform(-0.5, 0.5))],
                             "size": [float(rng.uniform(0.2, 0.6))] * 2}]
    return out


def family(k: int, base: int = BASE_SEED) -> str:
    """The text of scenario ``k`` of the family (JSON, which the YAML loader reads)."""
    return valid_draw(_draw, k, base, "speed")


def work(task: Task) -> dict[str, Any]:
    """One run of the family: what the speed check said and what the run did."""
    def simulate() -> dict[str, Any]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ScenarioWarning)
            setup = loads(task.text, task.source).build()
            flight = speed.fly(setup)
            sim = Simulation(setup)
        while not sim.done:
            sim.step()
        s = sim.result().summary
        return {
            "index": task.index, "seed": task.seed, "status": s["status"],
            "mu3": setup.gains.mu3, "peak_speed": flight.peak_speed,
            "needed_agents": None if flight.agents is None else flight.agents.mu3_needed,
            "needed_obstacles": (None if flight.obstacles is None
                                 else flight.obstacles.mu3_needed),
            "warned": bool(speed.messages(flight, setup)),
            "contacts": int(s["contact_count"]),
        }

    return guarded_row(task.index, task.seed, simulate)


def table(rows: Sequence[Mapping[str, Any]]) -> str:
    """The Markdown the docs hold: the warning's confusion counts against the contacts."""
    ran = [dict(r, reached=r["contacts"] == 0) for r in rows if r.get("contacts") is not None]
    c = confusion(ran, lambda r: bool(r["warned"]))

    def cell(x: Mapping[str, Any]) -> str:
        if x["rate"] is None:
            return "-"
        lo, hi = x["ci95"]
        return f"{x['rate']:.2f} [{lo:.2f}, {hi:.2f}] ({x['k']}/{x['n']})"

    hit = sum(1 for r in ran if r["contacts"])
    return "\n".join([
        f"Runs 0..{len(rows) - 1} ({len(ran)} ran, {hit} with a contact after {DURATION:g} s).",
        "", "| claim: a contact | TP | FP | FN | TN | precision | recall | false alarm rate |",
        "|---|---|---|---|---|---|---|---|",
        f"| speed warning (mu3 below the bound at the fastest entry) | {c['tp']} | {c['fp']} | "
        f"{c['fn']} | {c['tn']} | {cell(c['precision'])} | {cell(c['recall'])} | "
        f"{cell(c['false_alarm_rate'])} |"])


def _run_all(runs: int, workers: int | None) -> list[dict[str, Any]]:
    tasks = [Task(family(k), f"speed[{k}]", k, k) for k in range(runs)]
    done = run_rows(make_backend(None, workers, runs, job=work), tasks)
    return [done[k] for k in range(runs)]


def main(argv: Sequence[str] | None = None) -> int:
    return measurement_cli("python -m tools.speed_measure", __doc__, RUNS, _run_all, table,
                           (BEGIN, END), argv)


if __name__ == "__main__":
    sys.exit(main())
