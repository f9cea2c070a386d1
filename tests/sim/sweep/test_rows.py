"""sim/batch/rows.py: the run seeds, a row from a run's summary, reading runs.jsonl back."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from sim.pipeline.runner import run
from sim.scenario import load
from sim.sweep import ROW_KEYS, failed_row, read_rows, row_from_summary, run_seed


def test_run_seed_rule(small: Path) -> None:
    base = load(small).seed
    assert run_seed(base, 3) == int(np.random.SeedSequence([base, 3]).generate_state(1)[0])
    seeds = [run_seed(base, k) for k in range(1000)]
    assert seeds == [run_seed(base, k) for k in range(1000)]
    assert len(set(seeds)) == 1000 and all(0 <= s < 2**32 for s in seeds)
    assert run_seed(base + 1, 0) != run_seed(base, 0)


def test_row_from_summary_fields(small: Path, sequential: list[dict[str, Any]],
                                 no_wall: Callable[..., list[dict[str, Any]]]) -> None:
    seed = run_seed(load(small).seed, 0)
    s = run(small, seed=seed).summary
    row = row_from_summary(0, seed, s)
    assert tuple(row) == ROW_KEYS
    assert no_wall([row]) == no_wall(sequential[:1])  # a run is deterministic
    assert row["passed"] is s["passed"] and row["collision_free"] is s["collision_free"]
    assert row["contacts"] == s["contact_count"] and row["links_lost"] == s["links"]["lost"]
    assert row["final_error"] == s["formation"]["final_error"]
    assert row["min_clearance"] == min(s["min_clearance"]["agents"]["pymunk"],
                                       s["min_clearance"]["obstacles"]["pymunk"]
                                       or np.inf)
    bad = failed_row(4, 9, "error", "boom")
    assert tuple(bad) == ROW_KEYS and bad["passed"] is False and bad["contacts"] is None


def test_read_rows_tolerates_damage(tmp_path: Path) -> None:
    p = tmp_path / "runs.jsonl"
    good = failed_row(0, run_seed(5, 0), "error", "x")
    p.write_text(json.dumps(good) + "\nnot json\n" + json.dumps({"index": 1}) + "\n"
                 + json.dumps(good) + "\n{\"index\": 2, ")
    rows, dropped = read_rows(p)
    assert list(rows) == [0] and dropped == 4
    assert read_rows(tmp_path / "none.jsonl") == ({}, 0)
