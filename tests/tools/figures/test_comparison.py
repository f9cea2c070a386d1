"""docs/comparison.md's tables come from committed records of rectform compare runs; a
seeded sample of their rows re-runs to the same trajectories."""

from __future__ import annotations

import copy

import pytest

from sim.ci.pytest_plugin import full_run_in_ci
from tools.figures import comparison
from tools.figures.blocks import Records

SAMPLE, SEED, CHEAP = 5, 0, 12  # rows re-run, the sample's seed, agents of a cheap scenario
#: The contenders of ``make comparison`` (its CONTENDERS), and those every record has.
CONTENDERS = ["paper", "cbf", "cbf:centralized", "cbf:braking", "cbf:braking:centralized",
              "orca", "nominal"]
EVERYWHERE = {"paper", "cbf", "orca", "nominal"}


@pytest.fixture(scope="module")
def records(root):
    return Records.load(root)


def test_every_shipped_scenario_has_a_comparison_record(root, records):
    full = [n for n in records.by_name if full_run_in_ci(root / "scenarios" / f"{n}.yaml")]
    assert list(records.compared) == full
    for data in records.compared.values():
        assert EVERYWHERE <= set(data["controllers"]) <= set(CONTENDERS)
        assert data["order"] == [c for c in CONTENDERS if c in data["controllers"]]
        for entry in data["controllers"].values():
            assert all(len(r["trajectory_sha256"]) == 64 for r in entry["rows"]
                       if r["status"] != "inapplicable")  # ORCA's not-run rows have none
            assert "us_per_agent_step" not in entry["distributions"]  # no timings


@pytest.mark.slow
def test_a_seeded_sample_of_rows_runs_again_to_the_same_trajectories(root, records):
    cheap = [name for name, rec in records.by_name.items()
             if rec["summary"]["parameters"]["n"] <= CHEAP]
    picked = comparison.sample(records.compared, SAMPLE, SEED, cheap)
    assert len(picked) == SAMPLE
    for name, label, row in picked:
        assert comparison.rerun_row(root, records.compared[name], label, row) == []


@pytest.mark.slow  # it re-runs a shipped scenario in full, as the check above does
def test_a_row_whose_trajectory_moved_is_named(root, records):
    name = next(n for n, r in records.by_name.items() if r["summary"]["parameters"]["n"] <= 6)
    data = copy.deepcopy(records.compared[name])
    row = data["controllers"]["nominal"]["rows"][0]
    row["trajectory_sha256"] = "0" * 64  # the negative control, seen bit for bit ...
    row["contacts"] += 1  # ... or, where the bits may differ, in its figures
    whys = comparison.rerun_row(root, data, "nominal", row)
    assert whys and all(f"{name} under nominal" in w for w in whys)


def test_every_example_has_a_record_under_the_contenders(root, records):
    names = sorted(f.stem for f in (root / comparison.EXAMPLES).glob("*.yaml"))
    assert names and sorted(records.examples) == names
    for data in records.examples.values():
        assert EVERYWHERE | {"cbf:centralized", "cbf:braking:centralized"} <= set(
            data["controllers"]) <= set(CONTENDERS)
        assert sorted(data["order"]) == sorted(data["controllers"])
        assert data["controllers"]["cbf:centralized"]["controller"]["options"] == {
            "mode": "centralized"}
        for entry in data["controllers"].values():
            f = entry["failures"]
            if f is None:  # no run: ORCA could not start
                assert entry["statuses"] == {"inapplicable": entry["runs"]}
                continue
            assert f["events"] == entry["totals"]["contacts"] + entry["totals"]["links_lost"]


def test_the_examples_claim_nothing(root):
    from sim.scenario import load
    for f in sorted((root / comparison.EXAMPLES).glob("*.yaml")):
        assert load(f).expect.model_dump(exclude_defaults=True) == {}, f.name


@pytest.mark.slow
def test_the_explained_cbf_run_of_an_example_runs_again_to_its_record(root, records):
    # the trajectory, and what docs/comparison.md's tables say of it: its failures block
    import sim
    from sim.ci.media import same_bits
    from sim.core.io import jsonable
    from sim.core.provenance import provenance
    from sim.scenario import load

    data = records.examples["long_boxes_crossing"]
    row = data["controllers"]["cbf"]["rows"][0]
    scenario = load(root / data["source"]).with_controller("cbf", None, {})
    summary = sim.run(scenario.build(seed=int(row["seed"]))).summary
    if not same_bits(provenance(), data):
        pytest.skip("other versions or CPU target than the record's: the bits may differ")
    assert summary["trajectory_sha256"] == row["trajectory_sha256"]
    assert jsonable(summary["failures"]) == row["failures"]
