"""What explains a sweep's failures: its outcome rates against each drawn parameter, and the
theorem check of docs/paper.md §4.

The parameters are those the ``randomize:`` block drew (each row's ``drawn``: randomized
gains by name, perturbation magnitudes as ``position_rms``, ``position_max``, ...). For
each, the runs are split into :data:`BINS` equal-count bins of its value
(:func:`~sim.batch.stats.quantile_bins`) and every outcome is rated per bin with its Wilson
95% interval: a rate that moves across the bins points at the parameter.

The theorem check compares the collision-free rate of the runs whose mu3 exceeded the mu3
their worst entry speed needed (mu3 > v_n^2 / (4 (R_a - r_a))) with that of the runs
whose mu3 did not. The bound is sufficient for a head-on pair only: a collision among runs
that met it points at several neighbours cancelling G_i, or a boundary layer eps > 0.

The diagnoses count the runs whose final formation was predicted unreachable
(docs/paper.md §3) and the runs that stalled.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from sim.batch.rows import Outcome, outcomes
from sim.batch.stats import proportion, quantile_bins

__all__ = ["BINS", "MU3_BOUND", "by_parameter", "diagnoses", "theorem_check"]

#: Bins per drawn parameter (fewer when equal values would straddle a bin edge).
BINS = 4
#: The bound of the theorem check, as ``sweep.json`` and the table name it.
MU3_BOUND = "mu3 > v_n^2 / (4 (R_a - r_a))"


def _rates(rows: Sequence[Mapping[str, Any]],
           tests: Mapping[str, Outcome]) -> dict[str, dict[str, Any]]:
    return {name: proportion(sum(1 for r in rows if test(r)), len(rows))
            for name, test in tests.items()}


def by_parameter(rows: Sequence[Mapping[str, Any]], tolerance: float,
                 bins: int = BINS) -> dict[str, dict[str, Any]]:
    """Each drawn parameter's runs, binned by its value, with the outcome rates per bin.

    Parameters
    ----------
    rows : sequence of Mapping
        The sweep's rows (their ``drawn`` dicts).
    tolerance : float
        Formation error below which a run counts as "formation reached".
    bins : int
        Bins asked for per parameter.

    Returns
    -------
    dict
        Parameter name (sorted) -> ``{"bins": [...], "missing": m}``; each bin
        ``{"low", "high", "runs", "rates"}`` (``low`` and ``high`` the least and largest
        value in it; ``rates`` as in ``sweep.json``'s ``rates``), bins in increasing value.
        ``missing`` counts the rows without the parameter (no valid draw, or no result);
        the bins' runs and ``missing`` add up to ``len(rows)``.
    """
    tests = outcomes(tolerance)
    names = sorted({k for r in rows for k, v in r["drawn"].items() if v is not None})
    out: dict[str, dict[str, Any]] = {}
    for name in names:
        have = [r for r in rows if r["drawn"].get(name) is not None]
        values = [float(r["drawn"][name]) for r in have]
        table = []
        for members in quantile_bins(values, bins):
            group = [have[i] for i in members]
            table.append({"low": values[members[0]], "high": values[members[-1]],
                          "runs": len(group), "rates": _rates(group, tests)})
        out[name] = {"bins": table, "missing": len(rows) - len(have)}
    return out


def theorem_check(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The collision-free rate among the runs whose mu3 met the bound and among the rest.

    Returns
    -------
    dict
        ``bound`` (:data:`MU3_BOUND`), ``met`` and ``not_met`` (each a rate of
        collision-free runs, as in ``sweep.json``'s ``rates``), and ``unknown``: runs
        without a margin (no result); ``met.runs + not_met.runs + unknown == len(rows)``.
    """
    free = outcomes(0.0)["collision_free"]
    out: dict[str, Any] = {"bound": MU3_BOUND}
    for key, flag in (("met", True), ("not_met", False)):
        group = [r for r in rows if r["mu3_met"] is flag]
        out[key] = proportion(sum(1 for r in group if free(r)), len(group))
    out["unknown"] = sum(1 for r in rows if r["mu3_met"] is None)
    return out


def diagnoses(rows: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    """How many runs had their formation predicted unreachable, how many stalled, and how
    many have no such diagnosis (no result)."""
    return {
        "predicted_unreachable": sum(1 for r in rows if r["reachable"] is False),
        "stalled": sum(1 for r in rows if r["stalls"]),
        "unknown": sum(1 for r in rows if r["reachable"] is None),
    }
