"""The numbers of a comparison: what each run adds to its sweep row, each controller's
aggregate over its runs (compare.json), the printed table and the exit rule.

A run's row is the sweep's (:func:`sim.sweep.row_from_summary`: contacts, pymunk's least
clearance, links lost, settle time, final formation error, status) plus what tells
controllers apart (:data:`EXTRA_KEYS`). Over several runs, rates carry Wilson 95 %
intervals (:func:`sim.batch.stats.proportion`) and every metric its distribution
(:func:`sim.batch.stats.distribution`).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

from sim.batch.rows import outcomes
from sim.batch.stats import distribution, proportion
from sim.compare.contenders import Contender
from sim.core.table import text
from sim.record.causes import FIRST, why
from sim.scenario import INAPPLICABLE

__all__ = ["DISTRIBUTED", "EXTRA_KEYS", "aggregate", "controller_row", "exit_rule", "failures",
           "table"]

#: What a comparison adds to a sweep row: the controller's effort (integral of the mean
#: |u|^2), its largest |u| (over every control step and agent), chattering (the summary's mean
#: total variation of u per second), its events (summary ``controller.counts``; the QP
#: ones only for controllers that solve QPs), its largest magnitudes (``controller.maxima``)
#: its time per agent-step (controller and sensor, microseconds), the SHA-256 of its
#: trajectory (what a re-run must reproduce) and what preceded its contacts and lost links
#: (summary ``failures``: :mod:`sim.record.causes`).
EXTRA_KEYS = ("control_effort", "peak_u", "chattering", "qp_infeasible",
              "us_per_agent_step", "sensor_us_per_agent_step", "counts", "maxima",
              "trajectory_sha256", "failures")
#: Row keys whose distribution over the runs compare.json gives.
DISTRIBUTED = ("contacts", "min_clearance", "links_lost", "final_error", "settle_time",
               "control_effort", "peak_u", "chattering", "qp_infeasible",
               "us_per_agent_step")


def _finite(x: Any) -> float | None:
    if x is None or isinstance(x, str):
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def controller_row(summary: Mapping[str, Any]) -> dict[str, Any]:
    """The :data:`EXTRA_KEYS` of a run, from its summary."""
    ctl = summary.get("controller") or {}
    counts = {str(k): int(v) for k, v in (ctl.get("counts") or {}).items()}
    maxima = {str(k): _finite(v) for k, v in (ctl.get("maxima") or {}).items()}
    qp = counts.get("qp_infeasible")
    return {
        "control_effort": _finite(summary["control_effort"]),
        "peak_u": _finite(ctl.get("peak_u")),
        "chattering": _finite(summary["chattering"]["mean"]),
        "qp_infeasible": qp,
        "us_per_agent_step": _finite(ctl.get("us_per_agent_step")),
        "sensor_us_per_agent_step": _finite(ctl.get("sensor_us_per_agent_step")),
        "counts": counts,
        "maxima": maxima,
        "trajectory_sha256": summary.get("trajectory_sha256"),
        "failures": summary.get("failures"),
    }


def _least(values: Sequence[float | None]) -> float | None:
    found = [v for v in values if v is not None]
    return min(found) if found else None


def _most(values: Sequence[float | None]) -> float | None:
    found = [v for v in values if v is not None]
    return max(found) if found else None


def _total(rows: Sequence[Mapping[str, Any]], key: str) -> int | None:
    found = [r[key] for r in rows if r.get(key) is not None]
    return int(sum(found)) if found else None


def failures(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """What preceded the contacts and lost links of the runs: ``events`` and ``by_cause``
    summed over the runs, ``first``: the first :data:`~sim.record.causes.FIRST` events in
    run order, each with its ``run`` index; None when no run has the block."""
    found = [(k, r["failures"]) for k, r in enumerate(rows) if r.get("failures") is not None]
    if not found:
        return None
    by_cause: Counter[str] = Counter()
    for _, f in found:
        by_cause.update(f["by_cause"])
    first = [{"run": k, **ev} for k, f in found for ev in f["first"]][:FIRST]
    return {"events": sum(int(f["events"]) for _, f in found),
            "by_cause": dict(sorted(by_cause.items(), key=lambda kv: (-kv[1], kv[0]))),
            "first": first}


def aggregate(contender: Contender, rows: Sequence[Mapping[str, Any]],
              tolerance: float) -> dict[str, Any]:
    """One controller's entry of compare.json, over its runs (one per seed).

    Parameters
    ----------
    contender : Contender
        The controller.
    rows : sequence of Mapping
        Its runs' rows (sweep keys and :data:`EXTRA_KEYS`), in seed order.
    tolerance : float
        Formation error below which a run counts as "formation reached".

    Returns
    -------
    dict
        ``controller`` (its block), ``runs``, ``statuses``, ``rates`` (collision_free,
        connectivity_kept, formation_reached, passed: count, runs, rate, Wilson ``ci95``),
        ``totals`` over the runs (contacts, links_lost, stalls, qp_infeasible; None when no
        run has the count; ``stalls``: stretches where the formation error stopped improving
        while a pair was held at a barrier, as the sweep counts them), ``least_clearance``
        (the least over the runs), ``peak_u`` (the largest), ``distributions`` (of each of
        :data:`DISTRIBUTED`), ``failures`` (:func:`failures`) and the ``rows``.
    """
    n = len(rows)
    return {
        "controller": contender.block(),
        "runs": n,
        "statuses": dict(sorted(Counter(str(r["status"]) for r in rows).items())),
        "rates": {name: proportion(sum(1 for r in rows if test(r)), n)
                  for name, test in outcomes(tolerance).items()},
        "totals": {key: _total(rows, key) for key in ("contacts", "links_lost", "stalls",
                                                      "qp_infeasible")},
        "least_clearance": _least([r["min_clearance"] for r in rows]),
        "peak_u": _most([r["peak_u"] for r in rows]),
        "distributions": {key: distribution(r[key] for r in rows) for key in DISTRIBUTED},
        "failures": failures(rows),
        "rows": [dict(r) for r in rows],
    }


def _num(x: float | None, fmt: str = ".3g", unit: str = "") -> str:
    return "-" if x is None else f"{x:{fmt}}{unit}"


def _median(entry: Mapping[str, Any], key: str) -> float | None:
    med = entry["distributions"][key]["median"]
    return None if med is None else float(med)


def _rate(entry: Mapping[str, Any]) -> str:
    r = entry["rates"]["collision_free"]
    lo, hi = r["ci95"]
    return f"{r['count']}/{r['runs']} [{100 * lo:.0f}-{100 * hi:.0f}%]"


def _settle(entry: Mapping[str, Any]) -> str:
    d = entry["distributions"]["settle_time"]
    if d["median"] is None:
        return "never"
    never = f" ({d['missing']} never)" if d["missing"] else ""
    return f"{d['median']:.3g} s{never}"


_HEAD = ("controller", "collision-free", "contacts", "least clr", "links lost", "stalls",
         "final err", "settle", "effort", "peak |u|", "chatter", "QP infeas", "us/agent-step",
         "why (events: causes)")


def _cells(label: str, e: Mapping[str, Any]) -> list[str]:
    t = e["totals"]
    return [label, _rate(e), _num(t["contacts"], "d"), _num(e["least_clearance"], ".3f", " m"),
            _num(t["links_lost"], "d"), _num(t["stalls"], "d"), _num(_median(e, "final_error")),
            _settle(e),
            _num(_median(e, "control_effort")), _num(e["peak_u"]),
            _num(_median(e, "chattering")), _num(t["qp_infeasible"], "d"),
            _num(_median(e, "us_per_agent_step"), ".1f"), _why(e)]


def _why(e: Mapping[str, Any]) -> str:
    """The events and their causes, after the runs the controller could not start."""
    k = e["statuses"].get(INAPPLICABLE, 0)
    return f"{INAPPLICABLE} {k}/{e['runs']}; {why(e)}" if k else why(e)


def table(data: Mapping[str, Any]) -> str:
    """The printed table of compare.json's ``data``: one line per controller.

    Counts (contacts, links lost, stalls, QP infeasibilities) are totals over the runs,
    the least clearance the least, peak |u| the largest; final error, settle time,
    effort, chattering and time per agent-step are medians (with one run: that run's
    values); ``why`` is :func:`why`.
    """
    rows = [_cells(label, e) for label, e in data["controllers"].items()]
    runs = data["runs"]
    head = (f"{data['scenario']}: {runs} run{'s' * (runs > 1)} per controller"
            + (" (totals, least clearance, largest |u|, medians of the rest)"
               if runs > 1 else ""))
    return head + "\n" + text(_HEAD, rows).rstrip("\n")


def exit_rule(data: Mapping[str, Any]) -> list[str]:
    """Why the comparison fails, one line per reason; empty when it holds.

    It fails when any run of any controller did not complete (it diverged, raised, had
    no valid scenario or crashed: its numbers compare with nothing), or when a run of the
    reference controller (the first listed) breaks the scenario's ``expect:`` block.
    The others' expectations are what the comparison measures, not a failure of it: the
    scenario files promise what the paper's law does, and ``nominal`` is meant to collide.
    So is a start another controller cannot run from (status ``inapplicable``: ORCA's
    discs overlapping), which the table counts.
    """
    why = []
    for k, (label, entry) in enumerate(data["controllers"].items()):
        for r in entry["rows"]:
            run = f"{label} run {r['index']} (seed {r['seed']})"
            if r["status"] == INAPPLICABLE and k:
                continue
            if r["status"] != "completed":
                why.append(f"{run}: {r['status']}: {r['reason']}")
            elif k == 0 and not r["passed"]:
                why.append(f"{run}, the reference: {r['reason']}")
    return why
