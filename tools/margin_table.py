"""The tables of docs/robustness.md: the predicted margins of a scenario's law against alpha.

``python -m tools.margin_table [FILE]`` rewrites the block between the markers of
FILE (default: the repository's docs/robustness.md) with the tables for
scenarios/theorem1_swap.yaml; ``tests/tools/test_margin_table.py`` checks that the
file is current. Same law (graph and weights), alpha at each multiple of its bound.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from controllers.delay import delay_margin
from controllers.formation import FormationLaw
from controllers.misalignment import misalignment_limit
from sim.scenario import Setup, load
from tools.doc_block import replace_generated

__all__ = ["BEGIN", "DOC", "END", "FACTORS", "SCENARIO", "markdown", "update"]

BEGIN, END = "<!-- margins:begin -->", "<!-- margins:end -->"
_ROOT = Path(__file__).resolve().parents[1]
#: The document that holds the tables, and the scenario they are computed for.
DOC = _ROOT / "docs" / "robustness.md"
SCENARIO = _ROOT / "scenarios" / "theorem1_swap.yaml"
#: Multiples of the stability bound on alpha in the table.
FACTORS = (1.2, 1.5, 2.0, 3.0)
#: Draws of theta ~ N(0, 1) per agent for the critical standard deviation, and their seed.
DRAWS, DRAW_SEED = 20, 0


def _row(setup: Setup, law: FormationLaw, factor: float) -> str:
    m = delay_margin(law, setup.dt, setup.substeps)
    rng = np.random.default_rng(DRAW_SEED)
    sigma = [misalignment_limit(law, rng.standard_normal(law.n)) for _ in range(DRAWS)]
    common = min(misalignment_limit(law, 1.0), misalignment_limit(law, -1.0))
    cells = [f"{factor:g}", f"{law.alpha:.4f}", _num(m.continuous), _num(abs(m.frequency)),
             _num(m.sampled), str(m.steps), _num(common),
             _num(float(np.median(sigma))), _num(min(sigma))]
    return "| " + " | ".join(cells) + " |"


def _num(x: float | None) -> str:
    return "none" if x is None or not math.isfinite(x) else f"{x:.4f}"


def markdown(scenario: Path = SCENARIO, factors: Sequence[float] = FACTORS) -> str:
    """The table of margins against alpha for ``scenario``'s law."""
    setup = load(scenario).build()
    law = setup.law
    rows = [_row(setup, dataclasses.replace(law, alpha=f * law.alpha_bound), f)
            for f in factors]
    head = [
        f"`{scenario.name}`: n = {law.n}, alpha bound {law.alpha_bound:.4f}, "
        f"dt = {setup.dt:g} s, {setup.substeps} substeps; sigma over {DRAWS} draws of "
        f"theta ~ N(0, 1) per agent (seed {DRAW_SEED}).",
        "",
        "| alpha / bound | alpha | tau* (s) | omega (rad/s) | k* dt (s) | k* "
        "| common bias limit (rad) | critical sigma, median (rad) | critical sigma, least (rad) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    return "\n".join(head + rows) + "\n"


def update(doc: Path = DOC) -> None:
    """Rewrite the block between the markers of ``doc`` with :func:`markdown`."""
    replace_generated(doc, BEGIN, END, markdown())


if __name__ == "__main__":
    update(Path(sys.argv[1]) if len(sys.argv) > 1 else DOC)
