"""docs/diagnostics.md's speed-check table comes from the committed per-run rows of
``python -m tools.speed_measure --write --rows docs/records/speed.json``; a seeded
sample of those rows runs again to the same rows."""

from __future__ import annotations

import json
import random

import pytest

from controllers.determinism import state
from sim.batch.task import Task
from tools.doc_block import generated_block
from tools.speed_measure import BEGIN, DOC, END, family, table, work

SAMPLE, SEED = 3, 0


@pytest.fixture(scope="module")
def rows(root):
    return json.loads((root / "docs" / "records" / "speed.json").read_text())


def test_the_table_is_what_the_rows_give(rows):
    block = generated_block(DOC.read_text(encoding="utf-8"), BEGIN, END)
    assert block.strip() == table(rows).strip()


def test_an_edited_row_changes_the_table(rows):
    edited = [dict(r) for r in rows]
    edited[0]["warned"] = not edited[0]["warned"]  # the negative control
    assert table(edited) != table(rows)


@pytest.mark.slow
@pytest.mark.skipif(not state()["limited"], reason="rows recorded at the baseline CPU target")
def test_a_seeded_sample_of_rows_runs_again_to_the_same_rows(rows):
    for row in random.Random(SEED).sample(rows, SAMPLE):
        k = int(row["index"])
        again = json.loads(json.dumps(work(Task(family(k), f"speed[{k}]", k, k))))
        assert again == row, k
