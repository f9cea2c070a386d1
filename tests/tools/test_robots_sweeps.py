"""docs/robots.md's measured table comes from the committed rows of
``python -m tools.robots_sweeps store out/robots`` (docs/records/robots.json); both models
start from the same draws, and a seeded sample of the rows runs again to the same rows."""

from __future__ import annotations

import json
import random
import warnings

import numpy as np
import pytest

from controllers.determinism import state
from sim.batch.rows import run_seed
from sim.batch.task import run_task
from sim.scenario import ScenarioWarning, loads
from tools.doc_block import generated_block
from tools.robots_sweeps import BEGIN, DOC, END, KEPT, MODELS, RECORD, RUNS, SWEEPS, table, variant

SAMPLE, SEED = 3, 0


@pytest.fixture(scope="module")
def record():
    return json.loads(RECORD.read_text(encoding="utf-8"))


def test_the_table_is_what_the_rows_give(record):
    block = generated_block(DOC.read_text(encoding="utf-8"), BEGIN, END)
    assert block.strip() == table(record).strip()
    for name in SWEEPS:  # both models of a scenario over the same drawn starts
        sweeps = [s for s in record["sweeps"].values() if s["scenario"] == name]
        assert [s["model"] for s in sweeps] == list(MODELS)
        assert [[r["seed"] for r in s["rows"]] for s in sweeps] == \
            [[run_seed(loads(variant(name, MODELS[0])).seed, k) for k in
              range(len(sweeps[0]["rows"]))]] * 2
    assert record["runs"] == RUNS >= 200


def test_an_edited_row_changes_the_table(record):
    edited = json.loads(json.dumps(record))
    row = next(r for r in next(iter(edited["sweeps"].values()))["rows"]
               if r["status"] == "completed")
    row["collision_free"] = not row["collision_free"]  # the negative control
    assert table(edited) != table(record)


@pytest.mark.parametrize("name", list(SWEEPS))
def test_both_models_start_from_the_same_draws(name):
    seed = run_seed(loads(variant(name, MODELS[0])).seed, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScenarioWarning)
        uni, di = (loads(variant(name, m)).build(seed=seed) for m in MODELS)
    np.testing.assert_array_equal(uni.p0, di.p0)
    np.testing.assert_array_equal(uni.phi0, di.phi0)
    assert uni.dynamics[0].model == "unicycle" and di.dynamics[0].model == "double_integrator"
    speed = di.dynamics[0].max_speed
    assert speed == pytest.approx(min(uni.dynamics[0].max_speed or np.inf,
                                      uni.dynamics[0].max_wheel_speed
                                      * uni.dynamics[0].wheel_radius))


@pytest.mark.slow
@pytest.mark.skipif(not state()["limited"], reason="rows recorded at the baseline CPU target")
def test_a_seeded_sample_of_rows_runs_again_to_the_same_rows(record):
    pick = random.Random(SEED)
    for label, sweep in record["sweeps"].items():
        text = variant(sweep["scenario"], sweep["model"])
        for row in pick.sample(sweep["rows"], SAMPLE):
            again = run_task(text, label, row["index"], row["seed"])
            assert {k: again[k] for k in KEPT} == row, (label, row["index"])
