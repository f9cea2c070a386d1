"""docs/comparison.md's contender figures: the sweep of elongated boxes comes from committed
records of at least 200 dense random starts; the braking target is read from the records,
and a feasible run with a contact turns it to "no"."""

from __future__ import annotations

import copy
import json

import pytest

from sim.scenario import load
from tools.figures import comparison, contenders
from tools.figures.blocks import Records

SWEPT = 200  # random starts of the contenders swept in full


@pytest.fixture(scope="module")
def records(root):
    return Records.load(root)


def test_every_sweep_file_has_a_record_of_dense_random_elongated_boxes(root, records):
    names = sorted(f.stem for f in (root / contenders.SWEEPS).glob("*.yaml"))
    assert names and sorted(records.sweeps) == names
    for name, data in records.sweeps.items():
        sc = load(root / data["source"])
        length, width = sc.agents.size
        assert length >= 4 * width, name  # elongated: aspect 4:1 or more
        assert sc.agents.generator == "random"
        assert data["runs"] >= SWEPT and len(set(data["seeds"])) == data["runs"]
        full = [label for label in data["order"]
                if data["controllers"][label]["runs"] == data["runs"]]
        assert {"paper", "orca", "nominal", "cbf:braking:centralized"} <= set(full), name
        for entry in data["controllers"].values():
            seeds = [r["seed"] for r in entry["rows"]]
            assert seeds == data["seeds"][:len(seeds)]  # the same starts for everyone
            assert all(r["us_per_agent_step"] is None or r["us_per_agent_step"] > 0
                       for r in entry["rows"])


def _part(tmp_path, name, labels, seeds):
    rows = [{"seed": s, "us_per_agent_step": 1.0, "sensor_us_per_agent_step": 0.5}
            for s in seeds]
    data = {"scenario": "s", "seeds": seeds, "runs": len(seeds), "problems": [],
            "wall_time": 1.0, "controllers": {
                label: {"runs": len(seeds), "rows": copy.deepcopy(rows),
                        "distributions": {"us_per_agent_step": {"median": 1.0}}}
                for label in labels}}
    path = tmp_path / name / "compare.json"
    path.parent.mkdir()
    path.write_text(json.dumps(data))
    return path


def test_parts_merge_into_one_record_in_order_and_keep_the_controller_time(tmp_path):
    a = _part(tmp_path, "a", ["paper", "orca"], [1, 2, 3])
    b = _part(tmp_path, "b", ["cbf"], [1, 2])  # a slow contender on the first seeds
    out = json.loads(contenders.store_merged([a, b], tmp_path).read_text())
    assert out["order"] == ["paper", "orca", "cbf"] and out["seeds"] == [1, 2, 3]
    row = out["controllers"]["cbf"]["rows"][0]
    assert row["us_per_agent_step"] == 1.0 and "sensor_us_per_agent_step" not in row
    with pytest.raises(ValueError, match="not the first"):
        contenders.store_merged([a, _part(tmp_path, "c", ["cbf"], [2, 3])], tmp_path)
    with pytest.raises(ValueError, match="already in an earlier part"):
        contenders.store_merged([a, _part(tmp_path, "d", ["orca"], [1])], tmp_path)


def _groups(records):
    return {"shipped scenarios": records.compared, "examples": records.examples,
            "sweeps": records.sweeps}


def test_a_feasible_braking_run_with_a_contact_fails_the_target(records):
    groups = copy.deepcopy(_groups(records))
    data = next(iter(groups["shipped scenarios"].values()))
    row = data["controllers"]["cbf:braking:centralized"]["rows"][0]
    row.update(status="completed", qp_infeasible=0, contacts=3)  # the negative control
    lines = contenders.braking_target(groups).splitlines()
    line = next(x for x in lines if x.startswith("| shipped scenarios | cbf:braking:centralized"))
    assert "| no |" in line and f"seed {row['seed']}: 3" in line


def test_a_differential_drive_run_is_outside_the_claim(records):
    groups = copy.deepcopy(_groups(records))
    data = next(iter(groups["shipped scenarios"].values()))
    row = data["controllers"]["cbf:braking:centralized"]["rows"][0]
    row.update(status="completed", qp_infeasible=0, contacts=3)
    row["wheel_saturation"] = None  # a double integrator's run: the negative control

    def line() -> list[str]:
        text = contenders.braking_target(groups).splitlines()
        return next(x for x in text if x.startswith(
            "| shipped scenarios | cbf:braking:centralized")).split(" | ")

    held = line()
    row["wheel_saturation"] = 0.1  # the same run by turning boxes
    apart = line()
    assert f"seed {row['seed']}: 3" in held[7] and f"seed {row['seed']}: 3" not in apart[7]
    assert int(apart[3]) == int(held[3]) + 1  # counted apart
    assert apart[8] == held[8]  # and still in the contacts of all runs


def test_the_target_reads_the_recorded_runs(records):
    text = contenders.braking_target(_groups(records))
    for label in ("cbf:braking", "cbf:braking:centralized"):
        assert f"| shipped scenarios | {label} |" in text
    assert "QPs of cbf:braking:centralized feasible as posed in the sweep" in text


@pytest.mark.slow
def test_a_sampled_sweep_row_runs_again_to_its_trajectory(root, records):
    data = records.sweeps["elongated_boxes"]
    picked = comparison.sample({"elongated_boxes": data}, 2, 0)
    for _, label, row in picked:
        if row["status"] != "completed":
            continue
        assert comparison.rerun_row(root, data, label, row) == []


def test_the_least_clearance_is_that_of_the_runs_whose_qps_stayed_feasible(records):
    groups = copy.deepcopy(_groups(records))
    rows = [r for data in groups["sweeps"].values()
            for r in data["controllers"]["cbf:braking:centralized"]["rows"]]

    def cell() -> str:
        text = contenders.braking_target(groups).splitlines()
        return next(x for x in text if x.startswith(
            "| sweeps | cbf:braking:centralized")).split(" | ")[-1].rstrip(" |")

    before = cell()
    bad = next(r for r in rows if r["qp_infeasible"])
    bad["min_clearance"] = -1.0  # a run with infeasible QPs does not count
    assert cell() == before
    good = next(r for r in rows if r["status"] == "completed" and not r["qp_infeasible"])
    good["min_clearance"] = 0.0123  # one whose QPs stayed feasible does
    assert cell() == "0.0123 m"
