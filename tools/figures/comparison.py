"""docs/comparison.md's figures: the shipped scenarios under each controller, from committed
records of ``rectform compare`` runs.

``make comparison`` runs ``rectform compare`` on every shipped scenario and stores each
``compare.json`` as a record, ``docs/records/compare/<scenario>.json``: without its timings
(wall time, time per agent-step), with every run's row and the trajectory digest of each.
The tables are written from those records; a test re-runs a seeded sample of their rows and
requires the same trajectories (:func:`rerun_row`).
"""

from __future__ import annotations

import json
import random
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from sim.ci.media import same_bits
from sim.core.provenance import provenance
from sim.scenario import INAPPLICABLE

#: Where the comparison records live, relative to the repository.
RECORDS = Path("docs/records/compare")
#: The scenario files docs/comparison.md runs as a new user would (not shipped scenarios:
#: they claim nothing) and where their comparison records live.
EXAMPLES = Path("docs/examples")
EXAMPLE_RECORDS = Path("docs/records/examples")
_TIMINGS = ("us_per_agent_step", "sensor_us_per_agent_step")


def _without_timings(data: Mapping[str, Any]) -> dict[str, Any]:
    out = {k: v for k, v in data.items() if k not in ("wall_time", "files", "video")}
    ctl = {}
    for label, entry in data["controllers"].items():
        e = dict(entry)
        e["distributions"] = {k: v for k, v in e["distributions"].items() if k not in _TIMINGS}
        e["rows"] = [{k: v for k, v in r.items() if k not in _TIMINGS} for r in e["rows"]]
        ctl[label] = e
    out["controllers"] = ctl
    return out


def load(root: Path, names: Iterable[str], folder: Path = RECORDS
         ) -> dict[str, dict[str, Any]]:
    """The comparison records of ``names`` in ``folder`` that exist, in that order."""
    out = {}
    for name in names:
        path = root / folder / f"{name}.json"
        if path.is_file():
            out[name] = json.loads(path.read_text(encoding="utf-8"))
    return out


def _num(x: Any, spec: str = ".3g", unit: str = "") -> str:
    if x is None:
        return "-"
    return f"{int(x) if spec == 'd' else float(x):{spec}}{unit}"


def _median(entry: Mapping[str, Any], key: str) -> Any:
    return entry["distributions"][key]["median"]


def table(records: Mapping[str, Mapping[str, Any]]) -> str:
    """One line per scenario and controller: what its run showed (timings left out: see
    ``rectform bench``)."""
    head = ("scenario", "controller", "contacts", "least clearance", "links lost", "stalls",
            "final error", "settle", "effort", "peak \\|u\\|", "chattering",
            "QP infeasible", "passed")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, data in records.items():
        for k, label in enumerate(data["order"]):
            e = data["controllers"][label]
            if e["statuses"] == {INAPPLICABLE: e["runs"]}:  # ORCA's discs overlapped
                lines.append("| " + " | ".join([name if k == 0 else "", label,
                                                f"not run ({INAPPLICABLE})",
                                                *["-"] * (len(head) - 3)]) + " |")
                continue
            t, settle = e["totals"], e["distributions"]["settle_time"]
            rate = e["rates"]["passed"]
            cells = [name if k == 0 else "", label, _num(t["contacts"], "d"),
                     _num(e["least_clearance"], ".3f", " m"), _num(t["links_lost"], "d"),
                     _num(t["stalls"], "d"), _num(_median(e, "final_error")),
                     "never" if settle["median"] is None else _num(settle["median"], ".3g", " s"),
                     _num(_median(e, "control_effort")), _num(e["peak_u"]),
                     _num(_median(e, "chattering")), _num(t["qp_infeasible"], "d"),
                     "yes" if rate["count"] == rate["runs"] else "no"]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def ratios(records: Mapping[str, Mapping[str, Any]], a: str = "paper",
           b: str = "cbf") -> str:
    """Controller ``a`` against ``b`` per scenario: effort, chattering and peak |u| as
    ratios a / b, and each one's least clearance."""
    head = ("scenario", f"effort {a} / {b}", f"chattering {a} / {b}", f"peak \\|u\\| {a} / {b}",
            f"least clearance {a} / {b}")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def ratio(x: Any, y: Any) -> str:
        return "-" if x is None or y is None or float(y) == 0 else f"{float(x) / float(y):.3g}"

    for name, data in records.items():
        c = data["controllers"]
        if a not in c or b not in c:
            continue
        ea, eb = c[a], c[b]
        lines.append("| " + " | ".join([
            name, ratio(_median(ea, "control_effort"), _median(eb, "control_effort")),
            ratio(_median(ea, "chattering"), _median(eb, "chattering")),
            ratio(ea["peak_u"], eb["peak_u"]),
            " / ".join(_num(e["least_clearance"], ".3f", " m") for e in (ea, eb)),
        ]) + " |")
    return "\n".join(lines) + "\n"


def sample(records: Mapping[str, Mapping[str, Any]], k: int, seed: int,
           scenarios: Iterable[str] | None = None) -> list[tuple[str, str, dict[str, Any]]]:
    """A seeded sample of ``k`` rows ``(scenario, controller, row)``, drawn from the records
    of ``scenarios`` (default: all; the re-run check picks the cheap ones)."""
    keep = set(records if scenarios is None else scenarios)
    rows = [(name, label, row) for name, data in records.items() if name in keep
            for label, e in data["controllers"].items() for row in e["rows"]]
    return random.Random(seed).sample(rows, min(k, len(rows)))


def rerun_row(root: Path, data: Mapping[str, Any], label: str,
              row: Mapping[str, Any]) -> list[str]:
    """Run one recorded row again; how it differs (empty: the same trajectory, or within
    the figures' tolerances where the versions or the CPU target differ)."""
    import sim
    from sim.scenario import load as load_scenario

    block = data["controllers"][label]["controller"]
    scenario = load_scenario(root / data["source"]).with_controller(
        block["kind"], block.get("target"), dict(block.get("options") or {}))
    summary = sim.run(scenario.build(seed=int(row["seed"]))).summary
    if same_bits(provenance(), data):
        if summary["trajectory_sha256"] == row["trajectory_sha256"]:
            return []
        return [f"{data['scenario']} under {label}, seed {row['seed']}: trajectory digest "
                f"{summary['trajectory_sha256'][:12]}, recorded {row['trajectory_sha256'][:12]}"]
    out = []
    for key, got in (("contacts", summary["contact_count"]),
                     ("links_lost", summary["links"]["lost"]),
                     ("passed", summary["passed"])):
        if got != row[key]:
            out.append(f"{data['scenario']} under {label}: {key} = {got}, recorded {row[key]}")
    return out
