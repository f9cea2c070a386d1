"""The episode score and the headline: the formula's corners, the cell weighting, and a
bootstrap interval that the same rows give again."""

from __future__ import annotations

from typing import Any

import pytest

from sim.benchmark.score import episode_score, summarize


def _row(family: str, seed: int, score: float, *, tier: str = "ideal",
         robot: str = "double_integrator", success: bool | None = None,
         status: str = "completed") -> dict[str, Any]:
    return {"family": family, "tier": tier, "robot": robot, "seed": seed, "score": score,
            "success": score > 0 if success is None else success, "status": status}


def test_score_is_one_at_the_reference_time_and_a_quarter_at_four_times_it() -> None:
    assert episode_score(True, 5.0, 5.0) == 1.0
    assert episode_score(True, 2.0, 5.0) == 1.0  # faster than the reference: clipped
    assert episode_score(True, 10.0, 5.0) == 0.5
    assert episode_score(True, 20.0, 5.0) == 0.25
    assert episode_score(True, 60.0, 5.0) == 0.25  # clipped at 4 T_ref


def test_a_failed_episode_scores_zero_however_fast() -> None:
    assert episode_score(False, 5.0, 5.0) == 0.0
    assert episode_score(True, None, 5.0) == 0.0


def test_a_reference_time_that_is_not_positive_is_refused() -> None:
    with pytest.raises(ValueError, match="t_ref"):
        episode_score(True, 1.0, 0.0)


def test_the_headline_weighs_every_cell_alike_whatever_its_seeds() -> None:
    # swap: three seeds scoring 1; crossing: one seed scoring 0 -> (1 + 0) / 2, not 3 / 4
    rows = [_row("swap", s, 1.0) for s in range(3)] + [_row("crossing", 0, 0.0)]
    entry = summarize(rows)
    assert entry["score"]["mean"] == pytest.approx(0.5)
    assert entry["score"]["cells"] == 2
    assert entry["success"]["count"] == 3 and entry["success"]["runs"] == 4
    assert entry["by_family"]["swap"]["score"]["mean"] == 1.0
    assert entry["cells"]["crossing/ideal/double_integrator"]["seeds"] == 1


def test_the_bootstrap_interval_holds_the_mean_and_repeats_exactly() -> None:
    rows = [_row("swap", s, x) for s, x in enumerate([0.2, 0.9, 0.5, 1.0, 0.0, 0.7])]
    rows += [_row("dense", s, x) for s, x in enumerate([0.4, 0.6, 0.3])]
    a, b = summarize(rows), summarize(list(reversed(rows)))
    lo, hi = a["score"]["ci95"]
    assert lo < a["score"]["mean"] < hi
    assert a == b  # the fixed bootstrap seed, cells and seeds in sorted order


def test_an_error_episode_marks_the_controller_incomplete() -> None:
    rows = [_row("swap", 0, 1.0), _row("swap", 1, 0.0, success=False, status="error")]
    entry = summarize(rows)
    assert entry["errors"] == 1 and entry["complete"] is False
    assert summarize(rows[:1])["complete"] is True


def test_one_seed_per_cell_gives_no_interval_rather_than_a_point() -> None:
    entry = summarize([_row("swap", 0, 0.8), _row("dense", 0, 0.4)])
    assert entry["score"]["mean"] == pytest.approx(0.6) and entry["score"]["ci95"] is None
