"""sim/sweep/report.py and plot.py: sweep.json, sweep.png, the table, failing runs worst first,
and the progress bar only on a terminal."""

from __future__ import annotations

import json
from pathlib import Path

from sim.batch.execute import progress_bar
from sim.sweep import SweepReport, failed_row, wilson
from sim.sweep.report import aggregate


def test_failing_runs_worst_first() -> None:
    def row(k: int, cf: bool, clr: float | None, status: str = "completed") -> dict:
        r = failed_row(k, 100 + k, status, "x")
        r.update(collision_free=cf, min_clearance=clr)
        return r
    rows = [row(0, True, 0.5), row(1, False, -0.01), row(2, False, 0.02),
            row(3, False, None, "crashed"), row(4, True, 0.1), row(5, False, -0.2, "diverged")]
    rows.append({**row(6, True, 0.3), "passed": True})
    agg = aggregate(rows, 0.05, "f.yaml")
    assert [f["index"] for f in agg["failing"]] == [3, 5, 1, 2, 4, 0]
    assert agg["failing"][0]["command"] == "rectform run f.yaml --seed 103"
    assert agg["rates"]["collision_free"]["count"] == 3
    assert agg["statuses"] == {"completed": 5, "crashed": 1, "diverged": 1}
    clr = agg["distributions"]["min_clearance"]
    assert (clr["n"], clr["no_result"], clr["beyond_audit_radius"]) == (6, 1, 0)


def test_rates_count_only_the_runs_that_ran() -> None:
    # 3 runs ran (one collided), an invalid draw and a crashed worker: the rates are over
    # 3, the two without a result are counted apart, and the sweep still fails.
    ok = {**failed_row(0, 1, "completed", ""), "passed": True, "collision_free": True,
          "links_lost": 0, "final_error": 0.01, "contacts": 0}
    hit = {**ok, "index": 1, "passed": False, "collision_free": False, "contacts": 2}
    rows = [ok, hit, {**ok, "index": 2}, failed_row(3, 4, "invalid", "links[0]: beyond R_m"),
            failed_row(4, 5, "crashed", "worker died")]
    agg = aggregate(rows, 0.05, "f.yaml")
    free, kept = agg["rates"]["collision_free"], agg["rates"]["connectivity_kept"]
    assert (free["count"], free["runs"], kept["count"], kept["runs"]) == (2, 3, 3, 3)
    assert agg["not_ran"] == {"count": 2, "by_status": {"invalid": 1, "crashed": 1}}
    assert [f["index"] for f in agg["failing"]][:2] == [3, 4]
    text = SweepReport({"scenario": "s", "runs": 5, "resumed": 0, "backend": "b",
                        "wall_time": 1.0, "formation_tolerance": 0.05, "audit_radius": 0.6,
                        **agg}, tuple(rows), Path("o")).table()
    assert "2/3" in text and "2 run(s) without a result, in no rate (invalid 1, crashed 1)" in text
    # nothing ran: no rate, no interval
    none = aggregate(rows[3:], 0.05, "f.yaml")
    assert none["rates"]["passed"] == {"count": 0, "runs": 0, "rate": None, "ci95": None}


def test_report_files_and_statistics(pooled: SweepReport, sweep_runs: int) -> None:
    data = json.loads((pooled.out / "sweep.json").read_text())
    assert data == pooled.data and data["runs"] == sweep_runs
    assert (pooled.out / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = pooled.rows
    rates = data["rates"]
    assert rates["collision_free"]["count"] == sum(r["collision_free"] for r in rows)
    assert rates["connectivity_kept"]["count"] == sum(r["links_lost"] == 0 for r in rows)
    assert rates["formation_reached"]["count"] == sum(r["final_error"] < 0.05 for r in rows)
    assert data["formation_tolerance"] == 0.05
    lo, hi = rates["passed"]["ci95"]
    assert (lo, hi) == wilson(rates["passed"]["count"], sweep_runs)
    assert lo <= rates["passed"]["rate"]
    clr = data["distributions"]["min_clearance"]
    measured = [r["min_clearance"] for r in rows if r["min_clearance"] is not None]
    assert clr["min"] == min(measured) and clr["n"] == len(measured)
    assert clr["beyond_audit_radius"] == sweep_runs - len(measured) and clr["no_result"] == 0
    text = pooled.table()
    for label in ("collision-free", "connectivity kept", "formation reached (< 0.05)",
                  "passed", "min clearance", "settle time", "Wilson"):
        assert label in text
    assert pooled.exit_code == (0 if all(r["passed"] for r in rows) else 1)


def test_progress_bar_only_on_a_terminal() -> None:
    assert progress_bar(True, 10, 0, "x") is None  # pytest's stdout is not a terminal
    assert progress_bar(False, 10, 0, "x") is None
