"""``rectform benchmark`` end to end on one small cell: its files, JUnit, gate, resume after
an interrupt, refusals of unknown names, and plug-ins that raise, return NaN or the wrong
shape (each episode an error, the others go on, exit 1), beside a PettingZoo policy."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from sim.benchmark.leaderboard import LEADERBOARD_FILE
from sim.benchmark.runner import ROW_KEYS, ROWS_FILE
from sim.cli import main

ROOT = Path(__file__).resolve().parents[3]


def _rows(out: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in (out / ROWS_FILE).read_text().splitlines()]


def test_the_run_writes_the_leaderboard_rows_tables_and_figure(board: Path) -> None:
    data = json.loads((board / LEADERBOARD_FILE).read_text())
    assert data["suite"]["name"] == "formation-v1" and len(data["suite"]["manifest_sha256"]) == 64
    assert data["rectform"]["versions"]["rectform"]
    assert list(data["controllers"]) == ["paper", "nominal"]
    for entry in data["controllers"].values():
        assert entry["episodes"] == 1 and entry["complete"] is True
        assert set(entry["by_family"]) == {"swap"} and entry["success"]["ci95"] is not None
    rows = _rows(board)
    assert [list(r) for r in rows] == [list(ROW_KEYS)] * 2
    assert all(len(r["trajectory_sha256"]) == 64 for r in rows)
    assert "rectform run episodes/paper/swap/ideal/double_integrator/0.yaml" in rows[0]["command"]
    assert "| `paper` |" in (board / "leaderboard.md").read_text()
    assert (board / "benchmark.png").stat().st_size > 10_000


def test_junit_holds_one_testcase_per_episode(board: Path) -> None:
    root = ET.parse(board / "junit.xml").getroot()
    cases = root.findall(".//testcase")
    assert [c.get("name") for c in cases] == ["swap/ideal/double_integrator/0"] * 2
    rows = {r["controller"]: r for r in _rows(board)}
    for case in cases:
        label = case.get("classname", "").split(".", 1)[1]
        assert (case.find("failure") is None) == rows[label]["success"]


def test_the_gate_exits_1_when_a_controller_misses_it(board: Path, cell: list[str],
                                                     capsys) -> None:
    # the rows are there: nothing is run again, only judged
    args = ["benchmark", "--controllers", "paper,nominal", *cell, "--out", str(board)]
    assert main([*args, "--gate", "score>=0"]) == 0
    assert main([*args, "--gate", "success>=1.01"]) == 1
    assert "gate success>=1.01" in capsys.readouterr().out
    assert main([*args, "--gate", "speed>=1"]) == 2
    assert "allowed: success, collision_free" in capsys.readouterr().err


def test_a_rerun_after_an_interrupt_runs_only_the_missing_episode(
        board: Path, cell: list[str], tmp_path: Path, capsys) -> None:
    out = tmp_path / "resumed"
    out.mkdir()
    for name in ("suite.json", ROWS_FILE):
        (out / name).write_bytes((board / name).read_bytes())
    text = (out / ROWS_FILE).read_text()
    cut = text.index("\n") + 1 + 40  # the second row cut short, as a kill leaves it
    (out / ROWS_FILE).write_text(text[:cut])
    capsys.readouterr()
    main(["benchmark", "--controllers", "paper,nominal", *cell, "--out", str(out)])
    said = capsys.readouterr()
    assert "1 of 2 episodes to run (1 done" in said.out
    assert "ignored 1 damaged line" in said.err + said.out
    assert [r["trajectory_sha256"] for r in _rows(out)] == [
        r["trajectory_sha256"] for r in _rows(board)]


@pytest.mark.parametrize(("args", "named"), [
    (["--families", "swapp"], "family: got 'swapp'; allowed: swap"),
    (["--tiers", "calm"], "tier: got 'calm'; allowed: ideal, realistic, harsh"),
    (["--robots", "drone"], "robot: got 'drone'; allowed: double_integrator, unicycle"),
    (["--suite", "formation-v0"], "suite: got 'formation-v0'; allowed: formation-v1"),
    (["--controllers", "papr"], "unknown controller 'papr'; allowed: paper, cbf"),
    (["--controllers", "no_such_module:X"], "cannot import 'no_such_module'"),
    (["--seeds", "first"], "--seeds: got 'first'"),
])
def test_an_unknown_name_exits_2_naming_it_and_what_exists(tmp_path: Path, capsys,
                                                           args: list[str], named: str) -> None:
    assert main(["benchmark", "--no-progress", "--out", str(tmp_path), *args]) == 2
    assert named in capsys.readouterr().err
    assert not (tmp_path / ROWS_FILE).exists()


PLUGINS = '''
import numpy as np
from controllers.paper import NominalController


class Raises(NominalController):
    def step(self, obs):
        raise RuntimeError("the plug-in gave up")


class Nan(NominalController):
    def step(self, obs):
        a, report = super().step(obs)
        return a * np.nan, report


class Shape(NominalController):
    def step(self, obs):
        a, report = super().step(obs)
        return a[:-1], report


def still(observation):
    """A policy that never moves: it brakes to rest."""
    return -np.asarray(observation["velocity"]) / 0.033
'''


def test_broken_plug_ins_are_errors_beside_a_policy_that_never_moves(
        tmp_path: Path, cell: list[str]) -> None:
    (tmp_path / "bench_plugins.py").write_text(textwrap.dedent(PLUGINS))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(tmp_path)])}
    out = tmp_path / "out"
    names = "bench_plugins:Raises,bench_plugins:Nan,bench_plugins:Shape,policy:bench_plugins:still"
    res = subprocess.run([sys.executable, "-m", "sim.cli", "benchmark", "--controllers", names,
                          *cell, "--out", str(out)], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 1, res.stderr
    rows = {r["controller"]: r for r in _rows(out)}
    assert "the plug-in gave up" in rows["bench_plugins:Raises"]["reason"]
    assert "non-finite control" in rows["bench_plugins:Nan"]["reason"]
    assert "shape" in rows["bench_plugins:Shape"]["reason"]
    for label in ("bench_plugins:Raises", "bench_plugins:Nan", "bench_plugins:Shape"):
        assert rows[label]["status"] == "error" and rows[label]["score"] == 0.0
        assert f"FAILED {label}: incomplete" in res.stdout
    still = rows["policy:bench_plugins:still"]
    # scored the same way: it ran to the end, touched nothing, and scores 0 (never formed)
    assert still["status"] == "completed" and still["contacts"] == 0
    assert still["formed"] is False and still["score"] == 0.0 and still["command"] is None
    data = json.loads((out / LEADERBOARD_FILE).read_text())
    assert data["controllers"]["policy:bench_plugins:still"]["complete"] is True
    sha = data["controllers"]["bench_plugins:Raises"]["controller"]["module_sha256"]
    assert len(sha) == 64
    # the plug-in is recorded by its module: once the module changes, --verify says so
    verify = [sys.executable, "-m", "sim.cli", "benchmark", "--verify", str(out), "--sample", "1"]
    same = subprocess.run(verify, cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300)
    assert same.returncode == 0 and "verified" in same.stdout, same.stdout + same.stderr
    with (tmp_path / "bench_plugins.py").open("a") as f:
        f.write("# edited\n")
    moved = subprocess.run(verify, cwd=tmp_path, env=env, capture_output=True, text=True,
                           timeout=300)
    assert moved.returncode == 1
    assert f"plug-in bench_plugins:Raises: module SHA-256 {sha[:12]} recorded" in moved.stdout


def test_the_html_report_has_a_section_for_the_leaderboard(board: Path, tmp_path: Path) -> None:
    import shutil
    out = tmp_path / "report"
    shutil.copytree(board, out)
    assert main(["report", str(out)]) == 0
    page = (out / "index.html").read_text()
    assert "<h2>benchmark formation-v1 v1: 1 episodes per controller" in page
    assert "<td>paper</td>" in page and 'src="benchmark.png"' in page


def test_ctrl_c_keeps_the_finished_episodes_and_the_rerun_finishes(
        tmp_path: Path, cell: list[str],
        interruptible: Callable[..., subprocess.Popen[str]]) -> None:
    import signal
    import time
    out = tmp_path / "out"
    args = [sys.executable, "-m", "sim.cli", "benchmark", "--controllers", "paper,nominal,cbf",
            *cell, "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = interruptible(args, cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    rows = out / ROWS_FILE
    deadline = time.monotonic() + 240
    while not (rows.exists() and rows.read_text().count("\n") >= 1):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    kept = rows.read_text().count("\n")
    assert proc.returncode == 130 and 1 <= kept < 3, err
    assert "rerun the same command to resume" in err
    res = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode in (0, 1), res.stderr
    assert f"{3 - kept} of 3 episodes to run ({kept} done" in res.stdout
    assert len(_rows(out)) == 3


def test_a_start_the_controller_refuses_is_inapplicable_not_an_error(tmp_path: Path) -> None:
    # ORCA's enclosing discs of the crossing's thin boxes overlap at the start
    out = tmp_path / "out"
    code = main(["benchmark", "--controllers", "orca", "--families", "crossing", "--tiers",
                 "ideal", "--robots", "double_integrator", "--seeds", "0", "--no-progress",
                 "--workers", "1", "--out", str(out), "--junit", str(out / "junit.xml")])
    assert code == 0
    (row,) = _rows(out)
    assert row["status"] == "inapplicable" and "orca_inapplicable" in row["reason"]
    assert row["score"] == 0.0 and row["success"] is False
    data = json.loads((out / LEADERBOARD_FILE).read_text())
    assert data["controllers"]["orca"]["complete"] is True
    failure = ET.parse(out / "junit.xml").getroot().find(".//failure")
    assert failure is not None and "inapplicable" in failure.get("message", "")


@pytest.mark.slow
def test_a_dask_cluster_gives_the_pool_s_episodes(board: Path, cell: list[str],
                                                  tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    out = tmp_path / "dask"
    with distributed.LocalCluster(n_workers=1, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        args = [a for a in cell if a not in ("--workers", "1")]
        main(["benchmark", "--controllers", "paper,nominal", *args, "--out", str(out),
              "--scheduler", cluster.scheduler_address])
    assert [r["trajectory_sha256"] for r in _rows(out)] == [
        r["trajectory_sha256"] for r in _rows(board)]


def test_the_exported_file_replays_the_row_bit_for_bit(board: Path, cell: list[str],
                                                       tmp_path: Path) -> None:
    row = _rows(board)[0]
    assert row["controller"] == "paper"
    assert main(["benchmark", "--controllers", "paper", *cell,
                 "--export", str(tmp_path / "episodes")]) == 0
    scenario = tmp_path / "episodes" / "paper" / f"{row['episode_id']}.yaml"
    assert "controller: {kind: paper}" in scenario.read_text()
    out = tmp_path / "run"
    main(["run", str(scenario), "--no-video", "--no-progress", "--out", str(out)])
    (summary,) = out.glob("*/summary.json")
    assert json.loads(summary.read_text())["trajectory_sha256"] == row["trajectory_sha256"]
