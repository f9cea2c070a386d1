"""Sweeps explain failures (sim/batch/rows.py, stats.py; sim/sweep/explain.py, report, plot):
every row carries its draw and its mu3 margin, sweep.json rates the outcomes per bin of
each drawn parameter and checks the theorem, with hand-checked binning and Wilson bounds
and a negative control.

The sweeps use tests/data/sweep_explain.yaml: two boxes closing head-on, mu3 drawn on both
sides of the mu3 their closing speed needs.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from sim.batch.stats import proportion, quantile_bins
from sim.pipeline.runner import run
from sim.scenario import load
from sim.sweep import SweepReport, failed_row, row_from_summary, sweep, wilson
from sim.sweep.explain import BINS, by_parameter, theorem_check
from sim.sweep.plot import plot

Rows = list[dict[str, Any]]
RUNS = 8
DRAWN = {"mu3", "position_rms", "position_max"}
OUTCOMES = ("collision_free", "connectivity_kept", "formation_reached", "passed")


@pytest.fixture(scope="module")
def explain(data_dir: Path) -> Path:
    return data_dir / "sweep_explain.yaml"


@pytest.fixture(scope="module")
def explained(tmp_path_factory: pytest.TempPathFactory, explain: Path) -> SweepReport:
    """8 runs of sweep_explain on a local pool of 2 processes."""
    return sweep(explain, RUNS, workers=2, out=tmp_path_factory.mktemp("explain"))


# ------------------------------------------------------------------ rows ---------------------


def test_rows_carry_the_draw_and_the_margins(explained: SweepReport, explain: Path,
                                             file_rows: Callable[[Path], Rows]) -> None:
    rows = explained.rows
    assert sorted(file_rows(explained.out), key=lambda r: r["index"]) == list(rows)
    for r in rows:
        assert set(r["drawn"]) == DRAWN
        assert 0.2 <= r["drawn"]["mu3"] <= 3.0 and r["mu3"] == r["drawn"]["mu3"]
        assert 0 < r["drawn"]["position_rms"] <= r["drawn"]["position_max"]
        assert r["drawn"]["position_max"] <= 0.25 * math.sqrt(2)  # clip per axis
        assert r["mu3_needed"] > 0  # the head-on pair entered the avoidance region
        assert r["mu3_met"] is (r["mu3"] > r["mu3_needed"])
        assert isinstance(r["reachable"], bool)
        assert isinstance(r["stalls"], int) and r["stalls"] >= 0
    # both sides of the bound are drawn, and the one collision is below it
    assert {r["mu3_met"] for r in rows} == {True, False}
    assert all(r["collision_free"] for r in rows if r["mu3_met"])
    # the row holds what the run's own summary says
    row = rows[3]
    s = run(explain, seed=row["seed"]).summary
    assert row["drawn"] == s["drawn"]
    assert row["mu3_needed"] == s["entry_speed"]["mu3_bound"]
    assert row["reachable"] is (s["prediction"]["grade"]["kind"] != "cannot_form")
    assert row["stalls"] == len(s["stalls"])
    assert row_from_summary(3, row["seed"], s)["drawn"] == row["drawn"]


def test_mu3_below_the_bound_is_flagged(explain: Path, tmp_path: Path) -> None:
    """Negative control: mu3 drawn far below the mu3 the head-on pair needs."""
    text = explain.read_text()
    low = text.replace("mu3: {dist: uniform, low: 0.2, high: 3.0}",
                       "mu3: {dist: uniform, low: 0.05, high: 0.3}")
    assert low != text
    path = tmp_path / "low.yaml"
    path.write_text(low)
    report = sweep(path, 2, workers=1, out=tmp_path / "out")
    for r in report.rows:
        assert r["mu3"] <= 0.3 < r["mu3_needed"] and r["mu3_met"] is False
    check = report.data["theorem_check"]
    assert check["not_met"]["runs"] == 2 and check["met"]["runs"] == 0
    assert check["met"]["rate"] is None and check["unknown"] == 0


def test_a_crashed_run_keeps_its_draw(explained: SweepReport, explain: Path, tmp_path: Path,
                                      inject: Callable[..., None]) -> None:
    inject({0: "exit"})
    report = sweep(explain, 2, workers=1, out=tmp_path)
    crashed, ok = report.rows
    assert crashed["status"] == "crashed"
    assert crashed["drawn"] == explained.rows[0]["drawn"]  # rebuilt from the seed
    assert crashed["mu3"] is None and crashed["mu3_met"] is None and crashed["stalls"] is None
    assert ok["drawn"] == explained.rows[1]["drawn"]
    assert report.data["theorem_check"]["unknown"] == 1


# ------------------------------------------------------------------ sweep.json --------------


def test_sweep_json_bins_each_drawn_parameter(explained: SweepReport) -> None:
    data = json.loads((explained.out / "sweep.json").read_text())
    assert data == explained.data
    rows = explained.rows
    assert set(data["by_parameter"]) == DRAWN
    for name, binned in data["by_parameter"].items():
        bins = binned["bins"]
        assert binned["missing"] == 0 and len(bins) == BINS
        assert sum(b["runs"] for b in bins) == RUNS
        assert all(a["high"] < b["low"] for a, b in itertools.pairwise(bins))
        for b in bins:
            members = [r for r in rows if b["low"] <= r["drawn"][name] <= b["high"]]
            assert len(members) == b["runs"] == RUNS // BINS
            free = sum(r["collision_free"] for r in members)
            assert b["rates"]["collision_free"]["count"] == free
            assert b["rates"]["passed"]["count"] == sum(r["passed"] for r in members)
            for key in OUTCOMES:
                rate = b["rates"][key]
                assert rate["ci95"] == list(wilson(rate["count"], rate["runs"]))
    # the collision is in the lowest mu3 bin
    mu3 = data["by_parameter"]["mu3"]["bins"]
    assert mu3[0]["rates"]["collision_free"]["count"] < mu3[0]["runs"]
    assert all(b["rates"]["collision_free"]["rate"] == 1.0 for b in mu3[1:])


def test_sweep_json_theorem_check(explained: SweepReport) -> None:
    check = explained.data["theorem_check"]
    rows = explained.rows
    met = [r for r in rows if r["mu3_met"]]
    assert check["met"]["runs"] + check["not_met"]["runs"] + check["unknown"] == RUNS
    assert check["met"]["runs"] == len(met) and check["unknown"] == 0
    assert check["met"]["count"] == sum(r["collision_free"] for r in met)
    assert check["not_met"]["count"] == sum(r["collision_free"] for r in rows
                                            if r["mu3_met"] is False)
    assert check["met"]["rate"] == 1.0 and check["not_met"]["rate"] < 1.0
    text = explained.table()
    assert "theorem check" in text and "mu3 > v_n^2 / (4 (R_a - r_a))" in text
    assert f"mu3 met the bound{'':11}{check['met']['count']:>4}/{check['met']['runs']}" in text
    diag = explained.data["diagnoses"]
    assert diag["predicted_unreachable"] == sum(r["reachable"] is False for r in rows)
    assert diag["stalled"] == sum(r["stalls"] > 0 for r in rows) and diag["unknown"] == 0
    failing = explained.failing
    assert failing and all(f["mu3_met"] is False for f in failing)
    assert "below the" in text and "needed" in text


def test_sweep_png_is_a_function_of_the_rows(explained: SweepReport, explain: Path,
                                             tmp_path: Path) -> None:
    setup = load(explain).build()
    again = tmp_path / "again.png"
    plot(again, explained.rows, explained.data["scenario"], setup.gains.r_a,
         explained.data["by_parameter"])
    assert again.read_bytes() == (explained.out / "sweep.png").read_bytes()


# ------------------------------------------------------------------ units -------------------


def test_quantile_bins_hand_values() -> None:
    assert quantile_bins([5.0, 1.0, 4.0, 2.0, 3.0, 6.0, 8.0, 7.0], 4) == [
        [1, 3], [4, 2], [0, 5], [7, 6]]
    # equal values never straddle bins: fewer bins, none empty
    assert quantile_bins([1.0, 1.0, 1.0, 2.0, 3.0, 4.0], 3) == [[0, 1, 2], [3], [4, 5]]
    assert quantile_bins([1.0, 1.0, 1.0, 1.0], 2) == [[0, 1, 2, 3]]
    assert quantile_bins([1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 4) == [[0], [1, 2], [3], [4, 5]]
    assert quantile_bins([2.0], 4) == [[0]] and quantile_bins([], 4) == []
    with pytest.raises(ValueError):
        quantile_bins([1.0], 0)


def test_binned_rates_and_wilson_hand_values() -> None:
    assert wilson(2, 8) == pytest.approx((0.071479, 0.590725), abs=1e-6)
    assert wilson(1, 2) == pytest.approx((0.094531, 0.905469), abs=1e-6)
    assert wilson(3, 3) == pytest.approx((0.438503, 1.0), abs=1e-6)
    assert proportion(0, 0) == {"count": 0, "runs": 0, "rate": None, "ci95": None}

    def row(k: int, mu3: float | None, free: bool, met: bool | None) -> dict[str, Any]:
        r = failed_row(k, k, "completed", "x", drawn=None if mu3 is None else {"mu3": mu3})
        r.update(collision_free=free, passed=free, links_lost=0, final_error=0.01,
                 mu3_met=met)
        return r

    rows = [row(0, 0.4, False, False), row(1, 0.9, True, False), row(2, 1.6, True, True),
            row(3, 2.5, True, True), row(4, 2.0, True, True), row(5, 0.1, False, False),
            row(6, None, False, None)]
    binned = by_parameter(rows, tolerance=0.05, bins=3)["mu3"]
    assert binned["missing"] == 1
    assert [(b["low"], b["high"], b["runs"]) for b in binned["bins"]] == [
        (0.1, 0.4, 2), (0.9, 1.6, 2), (2.0, 2.5, 2)]
    free = [b["rates"]["collision_free"] for b in binned["bins"]]
    assert [(f["count"], f["runs"]) for f in free] == [(0, 2), (2, 2), (2, 2)]
    assert free[0]["ci95"] == pytest.approx([0.0, 0.657620], abs=1e-6)
    assert free[1]["ci95"] == pytest.approx([0.342380, 1.0], abs=1e-6)
    assert binned["bins"][0]["rates"]["connectivity_kept"]["count"] == 2
    check = theorem_check(rows)
    assert (check["met"]["count"], check["met"]["runs"]) == (3, 3)
    assert (check["not_met"]["count"], check["not_met"]["runs"]) == (1, 3)
    assert check["not_met"]["ci95"] == pytest.approx(list(wilson(1, 3)))
    assert check["unknown"] == 1
