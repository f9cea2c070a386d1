"""sim/sweep/report.py and plot.py: sweep.json, sweep.png, the table, failing runs worst first,
and the progress bar only on a terminal."""

from __future__ import annotations

import json

from sim.sweep import SweepReport, failed_row, wilson
from sim.sweep.execute import progress_bar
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
