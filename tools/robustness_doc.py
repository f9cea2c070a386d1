"""The measured part of docs/robustness.md, regenerated: ``python -m tools.robustness_doc``.

Rewrites the block between the markers of docs/robustness.md (or FILE) with the measured
latency margin and compass-bias limit of ``scenarios/robustness/latency_margin.yaml``
(:mod:`tools.robustness_measured`) beside their predictions, and the robustness curves of
``scenarios/theorem1_swap.yaml`` against the comms latency (:mod:`sim.robustness.curves`),
as tables. Takes a few minutes (dozens of runs); the curves' runs are kept in
``robustness/doc`` so a second call only redraws.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from sim.robustness.curves import plan, run_plan
from sim.robustness.grid import parse_vary
from sim.scenario import load
from tools.doc_block import replace_generated
from tools.robustness_measured import Measured, measure

__all__ = ["BEGIN", "CURVES", "DOC", "END", "MEASURED", "markdown", "measured_table", "update"]

BEGIN, END = "<!-- measured:begin -->", "<!-- measured:end -->"
_ROOT = Path(__file__).resolve().parents[1]
DOC = _ROOT / "docs" / "robustness.md"
#: The linear loop measured, its levels (latency s, bias rad).
MEASURED = _ROOT / "scenarios" / "robustness" / "latency_margin.yaml"
LATENCY_LEVELS, BIAS_LEVELS = (0.40, 0.45, 0.50, 0.55), (0.25, 0.30, 0.35, 0.40)
#: The curves: scenario, --vary, runs, controllers.
CURVES = (_ROOT / "scenarios" / "theorem1_swap.yaml", "comms.latency=0:0.6:4", 4, "paper,cbf")


def measured_table(m: Measured, unit: str) -> list[str]:
    """Markdown lines: the rate per level, then the measured and predicted limits."""
    rows = [f"| {x:.2f} | {r:+.5f} |" for x, r in zip(m.levels, m.rates, strict=True)]
    limit = "none in the range" if m.limit is None else f"{m.limit:.4f} {unit}"
    pred = ", ".join(f"{k} {v:.4f} {unit}" for k, v in m.predicted.items() if v is not None)
    return [f"| {m.kind} ({unit}) | growth rate of \\|L_s p\\| (1/s) |", "|---|---|", *rows,
            "", f"Measured: **{limit}**; predicted: {pred}.", ""]


def _curve_table(data: dict[str, Any]) -> list[str]:
    curve = data["curves"][0]
    out = [f"`{Path(data['scenario']).name}`, `--vary {CURVES[1]}`, {data['runs']} runs per "
           "point (95 % Wilson interval of the collision-free rate):", "",
           "| controller | latency (s) | collision-free | formation reached | median final "
           "error | links lost (mean) |", "|---|---|---|---|---|---|"]
    for name, entries in curve["controllers"].items():
        for e in entries:
            cf, fr = e["collision_free"], e["formation_reached"]
            lo, hi = cf["ci95"]
            err = e["median_final_error"]
            out.append(f"| {name} | {e['level']:.2f} | {cf['count']}/{cf['runs']} "
                       f"[{lo:.2f}, {hi:.2f}] | {fr['count']}/{fr['runs']} | "
                       f"{err:.3g} | {e['links_lost_mean']:.2g} |")
    return out


def markdown(work: Path = _ROOT / "robustness" / "doc") -> str:
    """The block: both measured limits, then the curves' table."""
    setup = load(MEASURED).build()
    lines = [f"Measured on `{MEASURED.name}` (formation law alone, one disturbance at a "
             "time, rate fitted over the second half of each run):", ""]
    lines += measured_table(measure(setup, LATENCY_LEVELS, "latency"), "s")
    lines += measured_table(measure(setup, BIAS_LEVELS, "bias"), "rad")
    path, vary, runs, controllers = CURVES
    lines += _curve_table(run_plan(plan(path, [parse_vary(vary)], controllers, runs), work))
    return "\n".join(lines) + "\n"


def update(doc: Path = DOC) -> None:
    """Rewrite the block between the markers of ``doc`` with :func:`markdown`."""
    replace_generated(doc, BEGIN, END, markdown())


if __name__ == "__main__":
    update(Path(sys.argv[1]) if len(sys.argv) > 1 else DOC)
