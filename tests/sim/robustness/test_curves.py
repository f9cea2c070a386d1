"""rectform robustness: the --vary items, the scenario at each level, the plan, resuming,
robustness.json and the figure."""

from __future__ import annotations

import json

import pytest

from sim.batch.errors import BatchError
from sim.cli import main
from sim.report import write_report
from sim.robustness import curves
from sim.robustness.curves import ROWS_FILE, plan, run_plan
from sim.robustness.grid import RobustnessError, parse_vary, text_at


def test_vary_items_parse_and_disturbance_keys_go_inside_the_block():
    v = parse_vary("comms.latency=0:0.8:17")
    assert v.path == ("disturbances", "comms", "latency")
    assert len(v.levels) == 17 and v.levels[3] == 0.15 and v.levels[-1] == 0.8
    assert parse_vary("gains.alpha=1:2:3").path == ("gains", "alpha")
    for bad in ("comms.latency", "comms.latency=0:1", "=0:1:2", "x=a:1:2", "x=0:1:0",
                "x=0:inf:3", "a..b=0:1:2"):
        with pytest.raises(RobustnessError, match="--vary"):
            parse_vary(bad)


def test_text_at_sets_the_key_and_the_scenario_checks_the_level(data_dir):
    path = data_dir / "tiny.yaml"
    text = path.read_text()
    out, scenario = text_at(text, str(path), parse_vary("comms.latency=0:1:2"), 0.25)
    assert scenario.build().disturbances.comms.latency == 0.25
    assert "latency: 0.25" in out and "disturbances:" not in text
    with pytest.raises(RobustnessError, match=r"comms.latency = -0.5: .*latency"):
        text_at(text, str(path), parse_vary("comms.latency=0:1:2"), -0.5)
    with pytest.raises(RobustnessError, match="not a block"):
        text_at(text, str(path), parse_vary("seed.x=0:1:2"), 1.0)


def _fake_rows(jobs, workers, on_row):
    for j in jobs:
        on_row({"index": j.index, "seed": j.seed, "status": "completed",
                "collision_free": j.index % 2 == 0, "contacts": 0, "links_lost": 0,
                "final_error": 0.01, "passed": True, "series": object()})


def test_plan_runs_only_what_is_missing_and_refuses_another_plan(data_dir, tmp_path,
                                                                 monkeypatch):
    calls = []
    monkeypatch.setattr(curves, "run_jobs",
                        lambda jobs, w, on_row, scheduler: (calls.append(len(jobs)),
                                                            _fake_rows(jobs, w, on_row)))
    p = plan(data_dir / "tiny.yaml", [parse_vary("comms.latency=0:0.2:3")], "paper,nominal", 2)
    assert len(p.jobs) == 12 and p.predicted is not None
    data = run_plan(p, tmp_path)
    rows = (tmp_path / ROWS_FILE).read_text().splitlines()
    assert len(rows) == 12 and "series" not in json.loads(rows[0])
    run_plan(p, tmp_path)
    assert calls == [12]  # the second call found every run done
    cell = data["curves"][0]["controllers"]["paper"][1]
    assert cell["level"] == 0.1 and cell["runs"] == 2
    assert cell["collision_free"]["count"] == 1 and cell["collision_free"]["ci95"][0] > 0
    assert cell["formation_reached"]["rate"] == 1.0
    assert data["curves"][0]["predicted_margin"]["sampled"] is not None
    page = write_report(tmp_path).read_text()
    assert "robustness" in page and "comms.latency: collision-free runs" in page
    assert "1 / 2 [" in page  # the cell above, with its interval
    other = plan(data_dir / "tiny.yaml", [parse_vary("comms.latency=0:0.2:3")], "paper", 2)
    with pytest.raises(RobustnessError, match="another robustness plan"):
        run_plan(other, tmp_path)


def test_a_truncated_line_is_dropped_and_its_run_done_again(data_dir, tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(curves, "run_jobs",
                        lambda jobs, w, on_row, scheduler: (calls.append(len(jobs)),
                                                            _fake_rows(jobs, w, on_row)))
    p = plan(data_dir / "tiny.yaml", [parse_vary("comms.latency=0:0.2:3")], "paper", 1)
    first = run_plan(p, tmp_path)
    path = tmp_path / ROWS_FILE
    text = path.read_text()
    path.write_text(text[: len(text) - 20])  # killed while writing its last row
    said = []
    assert run_plan(p, tmp_path, log=said.append) == first
    assert calls == [3, 1] and "ignored 1 truncated" in said[0]
    assert len(path.read_text().splitlines()) == 3


def test_bad_input_exits_2_naming_it(data_dir, tmp_path, capsys):
    tiny = str(data_dir / "tiny.yaml")
    assert main(["robustness", tiny, "--out", str(tmp_path)]) == 2
    assert "--vary" in capsys.readouterr().err
    assert main(["robustness", tiny, "--vary", "comms.latency=0:1:2", "--runs", "0"]) == 2
    assert "--runs: got 0; allowed: an integer from 1 to 1,000,000" in capsys.readouterr().err
    assert main(["robustness", tiny, "--vary", "comms.latency=0:1:2", "--runs", "1",
                 "--workers", "-1", "--out", str(tmp_path / "w")]) == 2
    assert "--workers: got -1; allowed: an integer >= 1" in capsys.readouterr().err
    # a billion levels or runs fail at once, before the plan fills the memory
    assert main(["robustness", tiny, "--vary", "comms.latency=0:1:1000000000"]) == 2
    assert "COUNT from 1 to 1000" in capsys.readouterr().err
    assert main(["robustness", tiny, "--vary", "comms.latency=0:1:1000", "--vary",
                 "comms.loss=0:0.5:1000", "--runs", "500", "--controllers", "paper,cbf"]) == 2
    assert ("--vary x --controllers x --runs: got 2,000,000 runs; allowed: at most "
            "1,000,000") in capsys.readouterr().err
    assert not (tmp_path / "w").exists()
    assert main(["robustness", tiny, "--vary", "comms.latency=0:1:2",
                 "--controllers", "nope"]) == 2
    assert "nope" in capsys.readouterr().err
    assert main(["robustness", str(tmp_path / "missing.yaml"), "--vary",
                 "comms.latency=0:1:2"]) == 2
    assert "cannot read" in capsys.readouterr().err


@pytest.mark.slow
def test_a_small_grid_runs_end_to_end(data_dir, tmp_path, capsys):
    out = tmp_path / "rb"
    args = ["robustness", str(data_dir / "tiny.yaml"), "--vary", "comms.latency=0:0.1:2",
            "--runs", "1", "--controllers", "paper", "--workers", "1", "--out", str(out)]
    assert main(args) == 0
    data = json.loads((out / "robustness.json").read_text())
    assert [e["runs"] for e in data["curves"][0]["controllers"]["paper"]] == [1, 1]
    assert (out / "robustness.png").stat().st_size > 0
    assert "2 runs" in capsys.readouterr().out


@pytest.mark.slow
def test_a_dask_cluster_gives_the_pool_s_rows(data_dir, tmp_path):
    distributed = pytest.importorskip("distributed")
    p = plan(data_dir / "tiny.yaml", [parse_vary("comms.latency=0:0.1:2")], "paper", 1)
    pooled = run_plan(p, tmp_path / "pool", workers=1)
    with distributed.LocalCluster(n_workers=1, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        dask = run_plan(p, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert dask == pooled
    with pytest.raises(BatchError, match="--scheduler"):
        run_plan(p, tmp_path / "bad", scheduler="foo://host:8786")


def test_contenders_are_named_as_for_compare(data_dir, capsys):
    from controllers.registry import BUILTIN
    p = plan(str(data_dir / "tiny.yaml"), [parse_vary("comms.latency=0:0.1:2")],
             "paper,cbf:braking:centralized,orca:max_neighbors=3", 1)
    got = {(j.kind, tuple(sorted(j.options.items()))) for j in p.jobs}
    braking = {**BUILTIN["cbf"].variants["braking"], "mode": "centralized"}
    assert got == {("paper", ()), ("cbf", tuple(sorted(braking.items()))),
                   ("orca", (("max_neighbors", 3),))}
    assert main(["robustness", str(data_dir / "tiny.yaml"), "--vary", "comms.latency=0:1:2",
                 "--controllers", "paper,cbf:brakes"]) == 2
    assert "cbf has no variant 'brakes'; its variants: braking" in capsys.readouterr().err
