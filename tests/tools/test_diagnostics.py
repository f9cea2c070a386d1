"""tools.diagnostics: the drawn family, the confusion counts and the tuning."""

from __future__ import annotations

import math

from sim.diagnose.prediction import CANNOT_FORM_FACTOR, grade, predict
from sim.scenario import loads
from tools.diagnostics import cannot_form, confusion, family, stalled, tune, tune_horizon


def test_the_family_is_drawn_from_its_seed_and_valid():
    texts = [family(k) for k in range(6)]
    assert texts == [family(k) for k in range(6)]  # the same seed, the same scenarios
    assert len(set(texts)) == 6
    for k, text in enumerate(texts):
        setup = loads(text, f"family[{k}]").build()
        pred = predict(setup)
        row = {"no_scale": pred.scale_needed >= pred.scale_limit,
               "separated": pred.separated, "clear_of_obstacles": pred.clear_of_obstacles,
               "factor": pred.scale_needed / abs(pred.w1) if abs(pred.w1) else math.inf}
        # the measured rule is the grade's rule (leaderless family)
        assert cannot_form(row, CANNOT_FORM_FACTOR) == (grade(pred).kind == "cannot_form")


def _row(k: int, factor: float, reached: bool, windows: float = 0.0) -> dict:
    return {"index": k, "factor": factor, "separated": False, "no_scale": False,
            "clear_of_obstacles": True, "reached": reached, "stall_windows": windows}


def test_confusion_counts_and_wilson_intervals():
    rows = [_row(0, 5.0, False), _row(1, 5.0, True), _row(2, 1.2, False), _row(3, 1.1, True)]
    c = confusion(rows, lambda r: cannot_form(r, 2.0))
    assert (c["tp"], c["fp"], c["fn"], c["tn"]) == (1, 1, 1, 1)
    assert c["precision"]["rate"] == 0.5 and c["recall"]["rate"] == 0.5
    lo, hi = c["false_alarm_rate"]["ci95"]
    assert 0 < lo < 0.5 < hi < 1
    never = confusion(rows, lambda r: False)  # a detector that never warns
    assert never["false_alarm_rate"]["rate"] == 0.0 and never["recall"]["rate"] == 0.0
    assert never["precision"]["rate"] is None


def test_tuning_finds_the_threshold_that_separates():
    rows = [_row(k, f, reached) for k, (f, reached) in enumerate(
        [(1.1, True), (1.3, True), (1.6, True), (2.5, False), (4.0, False), (9.0, False)])]
    assert tune(rows) == (1.6 + 2.5) / 2  # midway between the last reached and the first not
    c = confusion(rows, lambda r: cannot_form(r, tune(rows)))
    assert c["precision"]["rate"] == 1.0 and c["recall"]["rate"] == 1.0


def test_an_obstacle_on_the_formation_is_cannot_form_whatever_the_factor():
    row = _row(0, 1.0, False)
    assert not cannot_form(row, 2.0)
    assert cannot_form(row | {"clear_of_obstacles": False}, 2.0)


def test_tuning_the_stall_horizon_separates_by_the_windows_needed():
    # runs that reached needed at most 3 windows at their pace; those that did not, 8 or more
    rows = [_row(k, 1.0, reached, windows) for k, (windows, reached) in enumerate(
        [(0.0, True), (1.5, True), (3.0, True), (8.0, False), (float("inf"), False)])]
    assert tune_horizon(rows) == (3.0 + 8.0) / 2
    assert [stalled(r, 5.5) for r in rows] == [False, False, False, True, True]
    c = confusion(rows, lambda r: stalled(r, 2.0))  # too low: a false alarm
    assert (c["tp"], c["fp"]) == (2, 1)
