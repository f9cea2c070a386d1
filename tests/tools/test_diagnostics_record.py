"""docs/diagnostics.md's confusion tables come from the committed per-run rows of
``python -m tools.diagnostics --write --rows docs/records/diagnostics.json``; a seeded
sample of those rows runs again to the same rows."""

from __future__ import annotations

import json
import random

import pytest

from controllers.determinism import state
from sim.batch.task import Task
from tools.diagnostics import BEGIN, DOC, END, TUNE, family, tables, tune, tune_horizon, work
from tools.doc_block import generated_block

SAMPLE, SEED = 5, 0


@pytest.fixture(scope="module")
def rows(root):
    return json.loads((root / "docs" / "records" / "diagnostics.json").read_text())


def tuned(rows) -> tuple[float, float]:
    tuning = [r for r in rows if r.get("reached") is not None and r["index"] < TUNE]
    return tune(tuning), tune_horizon(tuning)


def test_the_tables_are_what_the_rows_give(rows):
    text = tables(rows, *tuned(rows))
    block = generated_block(DOC.read_text(encoding="utf-8"), BEGIN, END)
    assert block.strip() == text.strip()


def test_an_edited_row_changes_the_tables(rows):
    factor, horizon = tuned(rows)
    edited = [dict(r) for r in rows]
    held = next(r for r in edited if r["index"] >= TUNE and r.get("reached") is not None)
    held["reached"] = not held["reached"]  # the negative control
    assert tables(edited, factor, horizon) != tables(rows, factor, horizon)


@pytest.mark.slow
@pytest.mark.skipif(not state()["limited"], reason="rows recorded at the baseline CPU target")
def test_a_seeded_sample_of_rows_runs_again_to_the_same_rows(rows):
    for row in random.Random(SEED).sample(rows, SAMPLE):
        k = int(row["index"])
        again = json.loads(json.dumps(work(Task(family(k), f"family[{k}]", k, k))))
        assert again == row, k
