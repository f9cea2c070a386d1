"""docs/comparison.md's contender figures: the sweep of dense random starts of elongated
boxes under every contender, and whether the braking CBF meets its target, from committed
records of ``rectform compare`` runs.

A record (``docs/records/{compare,examples,sweeps}/<scenario>.json``) is the ``compare.json``
of ``rectform compare FILE`` without its timings (wall time, time per agent-step), or several
of them of one scenario merged (:func:`store_merged`: one per group of contenders, each job
short), contenders in the order given; a part may have fewer runs (a contender too slow for
the whole sweep), whose seeds are then the first of the sweep's. A sweep record keeps the
controller's time per agent-step, which the table's time column reads beside each run's wall
time.

The braking target: every run of a braking CBF (``barrier: braking``) without noise,
latency or faults whose QPs stayed feasible has no contact, over the shipped scenarios, the
examples and the sweeps; and the centralized braking filter's QPs are feasible in at least
:data:`FEASIBLE_TARGET` of those it solved in the sweeps. The barrier's rows hold the
headings fixed (docs/controllers.md), so differential-drive runs (a row with a wheel
saturation), whose boxes turn, lie outside the claim: counted apart, and in the contacts
of all runs.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from sim.batch.stats import proportion
from sim.ci.media import write_record
from sim.scenario import INAPPLICABLE
from sim.scenario import load as load_scenario
from tools.figures.comparison import _without_timings

__all__ = ["FEASIBLE_TARGET", "KEPT", "SWEEPS", "SWEEP_RECORDS", "braking_target",
           "load_sweeps", "store_merged", "sweep_table"]

#: Where the swept scenario files and their records live, relative to the repository.
SWEEPS = Path("docs/examples/sweeps")
SWEEP_RECORDS = Path("docs/records/sweeps")
#: The share of its QPs the centralized braking filter must solve as posed in the sweeps.
FEASIBLE_TARGET = 0.9
#: The timing a sweep record keeps (per run and its distribution).
KEPT = ("us_per_agent_step",)


def store_merged(parts: Sequence[Path], root: Path, folder: Path = SWEEP_RECORDS,
                 keep: Sequence[str] = KEPT) -> Path:
    """Merge the ``compare.json`` files ``parts`` (one scenario; the seeds of each the first
    of the longest's) into the record of their scenario in ``folder``, without timings but
    ``keep`` (a sweep's: :data:`KEPT`; a comparison's: none); the record's path.

    Raises
    ------
    ValueError
        Parts of different scenarios, seeds that are not the first of the sweep's, or a
        contender in two parts.
    """
    merged: dict[str, Any] | None = None
    for part in parts:
        data = json.loads(part.read_text(encoding="utf-8"))
        record = _without_timings(data)
        for label, entry in record["controllers"].items():
            timed = data["controllers"][label]
            entry["distributions"].update({k: timed["distributions"][k] for k in keep})
            for row, full in zip(entry["rows"], timed["rows"], strict=True):
                row.update({k: full[k] for k in keep})
        record["order"] = list(data["controllers"])
        if merged is None:
            merged = record
            continue
        if record["scenario"] != merged["scenario"]:
            raise ValueError(f"{part}: scenario {record['scenario']!r}, the first part's "
                             f"{merged['scenario']!r}")
        short, long_ = sorted((record["seeds"], merged["seeds"]), key=len)
        if long_[:len(short)] != short:
            raise ValueError(f"{part}: its seeds are not the first of the other parts'")
        merged["seeds"], merged["runs"] = long_, len(long_)
        twice = set(record["order"]) & set(merged["order"])
        if twice:
            raise ValueError(f"{part}: {', '.join(sorted(twice))} already in an earlier part")
        merged["controllers"].update(record["controllers"])
        merged["order"] += record["order"]
        merged["problems"] += record["problems"]
    if merged is None:
        raise ValueError("no compare.json to store")
    path = root / folder / f"{merged['scenario']}.json"
    write_record(path, merged)
    return path


def load_sweeps(root: Path) -> dict[str, dict[str, Any]]:
    """The sweep records of the files in :data:`SWEEPS` that have one, by scenario."""
    out = {}
    for f in sorted((root / SWEEPS).glob("*.yaml")):
        path = root / SWEEP_RECORDS / f"{f.stem}.json"
        if path.is_file():
            out[f.stem] = json.loads(path.read_text(encoding="utf-8"))
    return out


def _rate(k: int, n: int) -> str:
    p = proportion(k, n)
    if not n:
        return "-"
    lo, hi = p["ci95"]
    return f"{k}/{n} [{100 * lo:.0f}-{100 * hi:.0f} %]"


def _steps(root: Path, data: Mapping[str, Any]) -> int:
    timing = load_scenario(root / data["source"]).timing
    return round(timing.duration / timing.dt)


def _median(values: Iterable[float]) -> float | None:
    v = sorted(values)
    if not v:
        return None
    m = len(v) // 2
    return v[m] if len(v) % 2 else 0.5 * (v[m - 1] + v[m])


def sweep_table(root: Path, records: Mapping[str, Mapping[str, Any]]) -> str:
    """One line per swept scenario and contender, over the runs it could start (ORCA's
    discs overlap in the others: ``not run``): collision-free and formation-reached rates
    with Wilson 95 % intervals, contacts, the median settle time of the runs that settled,
    infeasible QPs (and their share of the QPs solved), the median wall time per control
    step of a run (the whole run: physics, sensing, controller) and the controller's median
    time per agent and step."""
    head = ("scenario", "controller", "runs", "not run (discs overlap)", "collision-free",
            "contacts", "formation reached", "settle (median)", "QP infeasible",
            "wall ms/step", "controller us/agent-step")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, data in records.items():
        steps, tol = _steps(root, data), float(data["formation_tolerance"])
        for k, label in enumerate(data["order"]):
            rows = data["controllers"][label]["rows"]
            ran = [r for r in rows if r["status"] == "completed"]
            skipped = sum(1 for r in rows if r["status"] == INAPPLICABLE)
            reached = [r for r in ran if r["final_error"] is not None
                       and r["final_error"] < tol]
            settle = _median(r["settle_time"] for r in ran if r["settle_time"] is not None)
            qp = [r for r in ran if r["qp_infeasible"] is not None]
            if qp:
                bad = sum(r["qp_infeasible"] for r in qp)
                solved = sum(r["counts"].get("qp_solved", 0) for r in qp)
                infeasible = f"{bad} ({100 * bad / solved:.2g} %)" if solved else str(bad)
            else:
                infeasible = "-"
            wall = _median(1e3 * r["wall_time"] / steps for r in ran)
            us = _median(r["us_per_agent_step"] for r in ran
                         if r.get("us_per_agent_step") is not None)
            cells = [name if k == 0 else "", label, str(len(rows)), str(skipped),
                     _rate(sum(1 for r in ran if r["contacts"] == 0), len(ran)),
                     str(sum(r["contacts"] for r in ran)), _rate(len(reached), len(ran)),
                     "-" if settle is None else f"{settle:.3g} s", infeasible,
                     "-" if wall is None else f"{wall:.3g}", "-" if us is None else f"{us:.3g}"]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _braking(entry: Mapping[str, Any]) -> bool:
    block = entry["controller"]
    return block["kind"] == "cbf" and (block.get("options") or {}).get("barrier") == "braking"


def braking_target(groups: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> str:
    """The braking target, per group of records (shipped scenarios, examples, sweeps) and
    braking contender: runs, those whose QPs stayed feasible, their contacts (target 0) and
    where they were, the contacts of all its runs (those with infeasible QPs too) and the
    least clearance pymunk measured in the runs whose QPs stayed feasible; then
    the share of feasible QPs of the centralized filter in the sweeps (target
    :data:`FEASIBLE_TARGET`)."""
    head = ("records", "controller", "runs", "differential drive (outside the claim)",
            "runs with every QP feasible", "contacts in them (target 0)", "met",
            "where it fails", "contacts in all runs", "least clearance, QPs feasible")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    labels = list(dict.fromkeys(label for records in groups.values()
                                for data in records.values() for label in data["order"]
                                if _braking(data["controllers"][label])))
    for group, records in groups.items():
        for label in labels:
            runs, turning, feasible, contacts, every, where = 0, 0, 0, 0, 0, []
            least: list[float] = []
            for name, data in records.items():
                entry = data["controllers"].get(label)
                if entry is None:
                    continue
                for r in entry["rows"]:
                    runs += 1
                    every += r["contacts"] or 0
                    if r.get("wheel_saturation") is not None:
                        turning += 1
                        continue
                    if r["status"] != "completed" or r["qp_infeasible"]:
                        continue
                    feasible += 1
                    if r["min_clearance"] is not None:
                        least.append(r["min_clearance"])
                    if r["contacts"]:
                        contacts += r["contacts"]
                        where.append(f"{name} seed {r['seed']}: {r['contacts']}")
            shown = "; ".join(where[:3]) + (f"; {len(where) - 3} more runs"
                                             if len(where) > 3 else "")
            met = "-" if not feasible else "yes" if not contacts else "no"
            lines.append("| " + " | ".join([group, label, str(runs), str(turning),
                                            str(feasible), str(contacts), met, shown or "-",
                                            str(every),
                                            f"{min(least):.3g} m" if least else "-"]) + " |")
    sweeps = groups.get("sweeps", {})
    for name, data in sweeps.items():
        for label in data["order"]:
            entry = data["controllers"][label]
            if not (_braking(entry) and entry["controller"]["options"].get("mode")
                    == "centralized"):
                continue
            rows = [r for r in entry["rows"] if r["qp_infeasible"] is not None]
            bad = sum(r["qp_infeasible"] for r in rows)
            solved = sum(r["counts"].get("qp_solved", 0) for r in rows)
            share = 1 - bad / solved if solved else None
            reached = share is not None and share >= FEASIBLE_TARGET
            lines.append(f"\nQPs of {label} feasible as posed in the sweep {name}: "
                         + ("-" if share is None else f"{100 * share:.4g} %")
                         + f" of {solved} (target {100 * FEASIBLE_TARGET:.0f} %): "
                         + ("met" if reached else "not met") + "\n")
    return "\n".join(lines) + "\n"
