"""One score per episode, and a controller's headline over the suite.

An episode scores ``s = success x T_ref / clip(T_form, T_ref, 4 T_ref)``: 1 for a success as
fast as the formation law alone with contacts disabled (the reference, which does not depend
on the contender), falling to 1/4 for one four times slower or more, 0 for a failure. The
headline is the unweighted mean over the cells (family x tier x robot) of the seed means, so
a family with more seeds or a cell with more robots weighs no more than another. Its 95 %
interval is a stratified percentile bootstrap (seeds resampled within each cell) from a
fixed seed, so the same rows give the same interval anywhere (none with one seed per cell,
``--quick``: there is nothing to resample); success rates carry Wilson
intervals (:func:`sim.batch.stats.proportion`).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from sim.batch.stats import proportion

__all__ = ["BOOTSTRAP", "BOOTSTRAP_SEED", "GROUPS", "Cell", "cell_of", "episode_score",
           "scores", "summarize"]

#: The bootstrap's resamples and its seed (fixed: the interval is part of the result).
BOOTSTRAP, BOOTSTRAP_SEED = 2000, 20260101
#: The groupings a leaderboard reports beside the headline, by the row key they group on.
GROUPS = ("family", "tier", "robot")
#: A cell of the suite: (family, tier, robot).
Cell = tuple[str, str, str]


def episode_score(success: bool, time_to_form: float | None, t_ref: float) -> float:
    """``success x T_ref / clip(T_form, T_ref, 4 T_ref)``, in [0, 1].

    Parameters
    ----------
    success : bool
        The episode's success (:func:`sim.benchmark.metrics.episode_metrics`).
    time_to_form : float or None
        When the formation was reached (s); None when never.
    t_ref : float
        The reference run's settle time (s), ``> 0``.
    """
    if not success or time_to_form is None:
        return 0.0
    if not t_ref > 0:
        raise ValueError(f"t_ref: got {t_ref!r}; allowed: a settle time > 0")
    return float(t_ref / min(max(time_to_form, t_ref), 4.0 * t_ref))


def cell_of(row: Mapping[str, Any]) -> Cell:
    """The cell of an ``episodes.jsonl`` row."""
    return str(row["family"]), str(row["tier"]), str(row["robot"])


def scores(rows: Iterable[Mapping[str, Any]]) -> dict[Cell, list[float]]:
    """Each cell's episode scores, in the rows' seed order, cells sorted."""
    by: dict[Cell, list[tuple[int, float]]] = defaultdict(list)
    for r in rows:
        by[cell_of(r)].append((int(r["seed"]), float(r["score"])))
    return {c: [s for _, s in sorted(by[c])] for c in sorted(by)}


def _headline(cells: Mapping[Cell, Sequence[float]]) -> dict[str, Any]:
    """The mean over cells of the seed means, and its stratified bootstrap interval."""
    if not cells:
        return {"mean": None, "ci95": None, "cells": 0}
    arrays = [np.asarray(v, float) for v in cells.values()]
    mean = float(np.mean([a.mean() for a in arrays]))
    if all(a.size == 1 for a in arrays):  # nothing to resample: no interval (not a point)
        return {"mean": mean, "ci95": None, "cells": len(arrays)}
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    boot = np.zeros(BOOTSTRAP)
    for a in arrays:  # cells in sorted order: the same draws for the same rows
        boot += a[rng.integers(0, a.size, size=(BOOTSTRAP, a.size))].mean(axis=1)
    boot /= len(arrays)
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return {"mean": mean, "ci95": [float(lo), float(hi)], "cells": len(arrays)}


def _entry(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The score (headline and interval) and success rate (Wilson) of some rows."""
    wins = sum(1 for r in rows if r["success"] is True)
    return {"score": _headline(scores(rows)), "success": proportion(wins, len(rows))}


def summarize(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One controller's leaderboard entry from its rows.

    Returns
    -------
    dict
        ``episodes``, ``errors`` (rows with status ``error``), ``complete`` (no error),
        ``score`` (``mean``, ``ci95``, ``cells``), ``success`` (count, runs, rate, Wilson
        ``ci95``), ``by_family`` / ``by_tier`` / ``by_robot`` (the same over each group's
        cells) and ``cells`` (``family/tier/robot`` -> seed mean, success and seeds).
    """
    errors = sum(1 for r in rows if r["status"] == "error")
    out: dict[str, Any] = {"episodes": len(rows), "errors": errors, "complete": errors == 0,
                           **_entry(rows)}
    for k, key in enumerate(GROUPS):
        groups: dict[str, list[Mapping[str, Any]]] = defaultdict(list)
        for r in rows:
            groups[cell_of(r)[k]].append(r)
        out[f"by_{key}"] = {g: _entry(groups[g]) for g in sorted(groups)}
    cells: dict[str, Any] = {}
    by_cell: dict[Cell, list[Mapping[str, Any]]] = defaultdict(list)
    for r in rows:
        by_cell[cell_of(r)].append(r)
    for c in sorted(by_cell):
        cr = sorted(by_cell[c], key=lambda r: int(r["seed"]))  # one order: one float sum
        cells["/".join(c)] = {"score": float(np.mean([float(r["score"]) for r in cr])),
                              "success": proportion(sum(r["success"] is True for r in cr),
                                                    len(cr)),
                              "seeds": len(cr)}
    out["cells"] = cells
    return out
