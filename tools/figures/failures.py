"""docs/comparison.md's "Why a contender collides": the scenarios of docs/examples/ under
each controller, the events of each run (contacts, lost links) and the causes found before
them (:mod:`sim.record.causes`), from the committed records of their ``rectform compare``
runs (``docs/records/examples/``, :mod:`tools.figures.comparison`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from sim.record.causes import why
from sim.scenario import INAPPLICABLE

__all__ = ["evidence", "label", "table"]


def label(name: str, entry: Mapping[str, Any]) -> str:
    """A controller's name in the tables, with the options it ran under."""
    block = entry["controller"]
    opts = ", ".join(f"{k}: {v}" for k, v in (block.get("options") or {}).items())
    if name.partition(":")[0] == block["kind"]:  # a contender spec says its options
        return name
    return f"{name} ({block['kind']}{', ' + opts if opts else ''})"


def table(records: Mapping[str, Mapping[str, Any]]) -> str:
    """One line per example and controller: contacts, links lost, QP infeasibilities and the
    events with how many of them each cause preceded."""
    head = ("scenario", "controller", "contacts", "links lost", "QP infeasible",
            "events: causes")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, data in records.items():
        for k, key in enumerate(data["order"]):
            e = data["controllers"][key]
            t = e["totals"]
            skipped = e["statuses"] == {INAPPLICABLE: e["runs"]}  # ORCA's discs overlapped
            cells = [name if k == 0 else "", label(key, e), _count(t["contacts"]),
                     _count(t["links_lost"]), _count(t["qp_infeasible"]),
                     f"not run ({INAPPLICABLE})" if skipped else why(e)]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def evidence(records: Mapping[str, Mapping[str, Any]]) -> str:
    """The first event of each controller that had one: when, which pair, and the evidence
    of each cause found."""
    head = ("scenario", "controller", "first event", "causes", "evidence")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, data in records.items():
        for key in data["order"]:
            e = data["controllers"][key]
            f = e.get("failures")
            if not f or not f["first"]:
                continue
            ev = f["first"][0]
            other = f"obstacle {ev['pair'][1]}" if ev["obstacle"] else f"agent {ev['pair'][1]}"
            what = "contact" if ev["kind"] == "contact" else "link lost"
            cells = [name, label(key, e),
                     f"{what} at {ev['t']:.2f} s: agent {ev['pair'][0]}, {other}",
                     ", ".join(ev["causes"]),
                     "; ".join(_says(c, x) for c, x in ev["evidence"].items()) or "-"]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _count(x: Any) -> str:
    return "-" if x is None else str(int(x))


def _says(cause: str, x: Mapping[str, Any]) -> str:
    """One cause's evidence in words."""
    if cause == "avoidance_off":
        pair = "an agent and an obstacle" if x["obstacle"] else "two agents"
        return f"no term keeps {pair} apart"
    if cause == "maintenance_off":
        return "no term holds the link below R_m"
    if cause == "qp_infeasible":
        row = (f" (pair row {x['row']['b']:.3g} m/s^2, given {x['row']['w']:.3g})"
               if "row" in x else "")
        return f"agents {x['agents']} relaxed by {x['slack']:.3g} m/s^2{row}"
    if cause == "barrier_row_met":
        held = "active" if x["active"] else "inactive"
        return f"row {x['b']:.3g} m/s^2 met at {x['w']:.3g} ({held})"
    if cause == "no_barrier_row":
        return f"no row: {x['sd']:.3g} m apart at the sample"
    if cause == "velocity_untracked":
        return f"agents {x['agents']} short of ORCA's velocity (acceleration clipped)"
    if cause == "barrier_cancelled":
        return ", ".join(f"agent {a}: \\|G\\| / largest term {v['ratio']:.2g}, "
                         f"away {v['away']:.2g}" for a, v in x.items())
    if cause.startswith("entry_speed_above"):
        extra = f" (mu3 {x['mu3']:.3g}, needed {x['mu3_needed']:.3g})" if "mu3" in x else ""
        return f"entered at {x['entry_speed']:.3g} m/s, limit {x['limit']:.3g} m/s{extra}"
    if cause == "vertex_switch":
        return (f"{' / '.join(x['before'])} -> {' / '.join(x['after'])}, "
                f"gradient turned {x['turn_degrees']:.0f} deg")
    return str(dict(x))
