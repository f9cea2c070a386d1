"""Robustness curves: every controller at every level of every ``--vary``, N seeded runs each,
on the comparison's process pool, resumable (docs/robustness.md, "Measured curves").

Run ``k`` of every cell has the sweep's seed :func:`sim.batch.rows.run_seed` ``(seed, k)``.
Each finished run is appended to ``OUT/runs.jsonl`` at once; a second call with the same
file, levels, controllers and runs does only the runs that file does not hold yet (a
different plan refuses to mix with it). ``OUT/robustness.json`` holds, per key, controller
and level: the collision-free rate with its Wilson 95 % interval, the formation-reached
rate (final error below the sweep's tolerance), the median final error and the links lost.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sim.batch.cli import stderr
from sim.batch.rows import (
    ROWS_FILE,
    RowWriter,
    read_rows,
    rewrite_rows,
    run_seed,
    unlimited_warning,
)
from sim.batch.stats import proportion
from sim.compare.contenders import Contender, parse_controllers
from sim.compare.errors import CompareError
from sim.compare.runs import Job, run_jobs
from sim.core.arguments import MOST_RUNS, check_count
from sim.core.io import atomic_path
from sim.diagnose.margins import margins
from sim.robustness.grid import RobustnessError, Vary, text_at
from sim.scenario import Scenario, ScenarioError, loads
from sim.sweep.report import DEFAULT_FORMATION_TOLERANCE

__all__ = ["RESULT_FILE", "ROWS_FILE", "Plan", "aggregate", "plan", "run_plan"]

RESULT_FILE = "robustness.json"
#: The key whose curves carry the predicted latency margins.
LATENCY = ("disturbances", "comms", "latency")
#: What a row keeps of the comparison's (the plotted series are dropped; ``determinism`` is
#: the CPU target of the process that ran it), and the digest of the plan it belongs to.
_KEPT = ("index", "seed", "status", "collision_free", "contacts", "links_lost", "final_error",
         "passed", "determinism", "plan")


@dataclass(frozen=True)
class Plan:
    """The checked grid: scenario, varied keys, contenders, runs, and one job per cell-run.

    ``cells[index]`` is ``(vary number, level number, contender number, run)`` of job
    ``index``.
    """

    source: str
    varies: tuple[Vary, ...]
    contenders: tuple[Contender, ...]
    runs: int
    jobs: tuple[Job, ...]
    cells: tuple[tuple[int, int, int, int], ...]
    digest: str
    predicted: dict[str, Any] | None = None


def plan(path: str | os.PathLike[str], varies: Sequence[Vary], controllers: str,
         runs: int) -> Plan:
    """Check the input and list the jobs (no run yet).

    Raises
    ------
    RobustnessError
        An unreadable or invalid file, a level it refuses, bad controllers, ``runs < 1``.
    """
    check_count("--runs", runs, RobustnessError, most=MOST_RUNS)
    if not varies:
        raise RobustnessError("give at least one --vary KEY=START:STOP:COUNT")
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
        scenario = loads(text, source)
        contenders = tuple(parse_controllers(controllers, scenario))
    except OSError as exc:
        raise RobustnessError(f"{source}: cannot read it ({exc.strerror})") from None
    except (ScenarioError, CompareError) as exc:
        raise RobustnessError(str(exc)) from None
    total = sum(len(v.levels) for v in varies) * len(contenders) * runs
    if total > MOST_RUNS:
        raise RobustnessError(f"--vary x --controllers x --runs: got {total:,} runs; allowed: "
                              f"at most {MOST_RUNS:,}")
    base = scenario.seed
    jobs: list[Job] = []
    cells: list[tuple[int, int, int, int]] = []
    for v, vary in enumerate(varies):
        for q, level in enumerate(vary.levels):
            level_text, _ = text_at(text, source, vary, level)
            for c, who in enumerate(contenders):
                for k in range(runs):
                    cells.append((v, q, c, k))
                    jobs.append(Job(level_text, source, len(jobs), run_seed(base, k),
                                    who.kind, who.target, dict(who.options)))
    key = json.dumps([text, [(x.key, x.levels) for x in varies],
                      [c.block() for c in contenders], runs])
    return Plan(source, tuple(varies), contenders, runs, tuple(jobs), tuple(cells),
                hashlib.sha256(key.encode()).hexdigest(), _predicted(scenario, varies))


def _predicted(scenario: Scenario, varies: Sequence[Vary]) -> dict[str, Any] | None:
    """The predicted latency margins of the file's law, when a key is the comms latency."""
    if not any(v.path == LATENCY for v in varies):
        return None
    m = margins(scenario.build()).delay
    return None if m is None else m.as_dict()


def _done(out: Path, p: Plan, log: Callable[[str], None]) -> dict[int, dict[str, Any]]:
    """The rows ``out`` already holds for this plan (refusing another plan's; a truncated
    or damaged line is dropped and its run done again)."""
    rows_path = out / ROWS_FILE
    rows, dropped = read_rows(rows_path, _KEPT)
    if any(row["plan"] != p.digest for row in rows.values()):
        raise RobustnessError(f"{rows_path} holds the runs of another robustness plan "
                              "(file, --vary, --controllers or --runs differ); give "
                              "another --out")
    if dropped:
        log(f"note: {rows_path}: ignored {dropped} truncated or damaged line(s); those runs "
            "are done again")
        rewrite_rows(rows_path, sorted(rows.values(), key=lambda r: r["index"]), _KEPT)
    return rows


def run_plan(p: Plan, out: Path, workers: int | None = None, scheduler: str | None = None,
             log: Callable[[str], None] = stderr) -> dict[str, Any]:
    """Run the jobs ``out`` does not hold yet (local pool of ``workers``, or the Dask
    cluster at ``scheduler``), then write and return robustness.json."""
    check_count("--workers", workers, RobustnessError, optional=True)
    out.mkdir(parents=True, exist_ok=True)
    rows = _done(out, p, log)
    todo = [j for j in p.jobs if j.index not in rows]
    if todo:
        writer = RowWriter(out / ROWS_FILE, _KEPT)

        def keep(row: dict[str, Any]) -> None:
            kept = {k: row.get(k) for k in _KEPT} | {"plan": p.digest}
            rows[int(row["index"])] = kept
            writer.write(kept)

        try:
            run_jobs(todo, workers, keep, scheduler)
        finally:
            writer.close()
    warning = unlimited_warning(rows.values())
    if warning is not None:
        log(warning)
    data = aggregate(p, rows)
    with atomic_path(out / RESULT_FILE) as tmp:
        tmp.write_text(json.dumps(data, indent=1), encoding="utf-8")
    return data


def _cell(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    errors = [r["final_error"] for r in rows if r.get("final_error") is not None]
    reached = sum(e < DEFAULT_FORMATION_TOLERANCE for e in errors)
    lost = [r["links_lost"] for r in rows if r.get("links_lost") is not None]
    return {"runs": len(rows),
            "collision_free": proportion(sum(bool(r["collision_free"]) for r in rows),
                                         len(rows)),
            "formation_reached": proportion(reached, len(rows)),
            "median_final_error": float(np.median(errors)) if errors else None,
            "links_lost_mean": float(np.mean(lost)) if lost else None}


def aggregate(p: Plan, rows: dict[int, dict[str, Any]]) -> dict[str, Any]:
    """robustness.json: per key, per controller, one entry per level."""
    curves = []
    for v, vary in enumerate(p.varies):
        per = {}
        for c, who in enumerate(p.contenders):
            per[who.label] = [
                {"level": level} | _cell([rows[i] for i, cell in enumerate(p.cells)
                                          if cell[:3] == (v, q, c) and i in rows])
                for q, level in enumerate(vary.levels)]
        curves.append({"key": vary.key, "path": ".".join(vary.path),
                       "levels": list(vary.levels), "controllers": per,
                       "predicted_margin": p.predicted if vary.path == LATENCY else None})
    return {"scenario": p.source, "runs": p.runs,
            "controllers": {c.label: c.block() for c in p.contenders},
            "formation_tolerance": DEFAULT_FORMATION_TOLERANCE, "curves": curves}
