"""Closed-loop runs: every scenario's expect block (CI's collision-free gate), the negative
controls, the pymunk/controllers agreement, determinism, divergence and interruption."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from sim.ci.pytest_plugin import full_run_in_ci
from sim.pipeline.runner import Result, run
from sim.record.summary import without_timings
from sim.scenario import load
from sim.world.space import World

ROOT = Path(__file__).resolve().parents[3]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
HEXAGON = ROOT / "tests" / "data" / "hexagon.yaml"


@cache
def scenario_result(name: str) -> Result:
    return run(ROOT / "scenarios" / f"{name}.yaml")


def short(path: Path, duration: float):
    return dataclasses.replace(load(path).build(), duration=duration)


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_shipped_scenario_states_what_it_must_show(path):
    # The suite runs scenarios/ through rectform's pytest plugin (testpaths), one test per
    # file with an expect: block; a file without one would silently not be checked.
    expect = load(path).expect.model_dump(exclude_defaults=True)
    assert expect, f"{path.name} has no expect: block"


FULL_RUNS = [p for p in SCENARIOS if full_run_in_ci(p)]  # swarm_10000: its own test


@pytest.mark.slow
@pytest.mark.parametrize("path", FULL_RUNS, ids=[p.stem for p in FULL_RUNS])
def test_collision_free_claims_rest_on_pymunk(path):
    s = scenario_result(path.stem).summary
    if not s["collision_free"]:
        pytest.skip("not a collision-free run")
    assert s["contact_count"] == 0
    clr = s["min_clearance"]
    audited = False
    for kind in ("agents", "obstacles"):
        pm, ctl = clr[kind]["pymunk"], clr[kind]["controllers"]
        if pm is not None:
            audited = True
            assert pm > 0 and ctl > 0
            assert pm == pytest.approx(ctl, abs=1e-9)
    if audited:  # some pair came within the audit radius: both measured it, identically
        assert clr["pairs_compared"] > 0
        assert clr["max_disagreement"] < 1e-9


@pytest.mark.slow
def test_avoidance_off_lets_pymunk_see_the_collision():
    on = scenario_result("theorem1_swap").summary
    off = scenario_result("theorem1_swap_no_avoidance").summary
    assert on["contact_count"] == 0
    assert off["contact_count"] >= 1 and not off["collision_free"]
    first = off["contacts"][0]
    assert first["kind"] == "agent-agent" and first["t"] > 0


@pytest.mark.slow
def test_maintenance_off_loses_links_that_maintenance_keeps():
    on = scenario_result("theorem2_connectivity").summary
    off = scenario_result("theorem2_connectivity_no_maintenance").summary
    assert on["links"]["lost"] == 0 and on["links"]["max_distance"] < on["links"]["R_m"]
    assert off["links"]["lost"] >= 1 and off["links"]["max_distance"] >= off["links"]["R_m"]


@pytest.mark.slow
def test_leaders_fix_the_formation():
    res = scenario_result("leader_follower")
    law = res.setup.law
    p_end = res.trajectory["p"][-1]
    target = law.follower_formation(p_end[law.leaders])
    assert np.max(np.abs(p_end[law.followers] - target)) < 0.05


def test_same_seed_same_bytes(tmp_path):
    setup = short(HEXAGON, 3.0)
    run(setup, out=tmp_path / "a")
    run(setup, out=tmp_path / "b")
    a = (tmp_path / "a" / "trajectory.npz").read_bytes()
    b = (tmp_path / "b" / "trajectory.npz").read_bytes()
    assert a == b
    sa, sb = (json.loads((tmp_path / d / "summary.json").read_text()) for d in "ab")
    assert without_timings(sa) == without_timings(sb)
    assert sa["wall_time"] > 0 and sa["controller"]["us_per_agent_step"] > 0
    with np.load(tmp_path / "a" / "trajectory.npz") as z:
        assert {"t", "p", "phi", "v", "p_tilde", "v_tilde", "u", "tc",
                "min_clear_agents", "pm_clear_agents", "max_link_d"} <= set(z.files)
        assert z["tc"].size == 301  # every control step, t = 0 .. 3 s


def test_video_on_or_off_gives_the_same_trajectory(tmp_path):
    setup = short(HEXAGON, 1.0)
    run(setup, out=tmp_path / "plain")
    run(setup, out=tmp_path / "video", video=tmp_path / "v.mp4")
    assert (tmp_path / "v.mp4").stat().st_size > 0
    assert (tmp_path / "v.poster.png").stat().st_size > 0
    assert ((tmp_path / "plain" / "trajectory.npz").read_bytes()
            == (tmp_path / "video" / "trajectory.npz").read_bytes())


def test_non_finite_state_stops_the_run_and_keeps_the_record(tmp_path, monkeypatch):
    real_step = World.step

    def poisoned(self, accel, dt, substeps):
        real_step(self, accel, dt, substeps)
        if self.time > 0.5:
            self.bodies[2].velocity = (float("nan"), 0.0)

    monkeypatch.setattr(World, "step", poisoned)
    res = run(short(HEXAGON, 2.0), out=tmp_path)
    assert res.status == "diverged" and not res.passed
    assert "non-finite state" in res.summary["reason"] and "agent 2" in res.summary["reason"]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "diverged"
    assert 0.45 <= summary["steps"] * 0.01 <= 0.6


def test_interrupt_keeps_partial_results_and_no_partial_video(tmp_path, monkeypatch):
    real_step = World.step

    def interrupted(self, accel, dt, substeps):
        if self.time > 0.3:
            raise KeyboardInterrupt
        real_step(self, accel, dt, substeps)

    monkeypatch.setattr(World, "step", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run(short(HEXAGON, 2.0), out=tmp_path / "out", video=tmp_path / "v.mp4")
    assert not (tmp_path / "v.mp4").exists()
    assert not list(tmp_path.glob("*.mp4")) and not list(tmp_path.glob("*.png"))
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["steps"] > 0


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sim.cli", *args], capture_output=True,
                          text=True, cwd=ROOT, check=False)


def test_cli_exit_codes(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(HEXAGON.read_text().replace("mu3: 5.0", "mu3: -1"))
    out = _cli("run", str(bad), "--no-video")
    assert out.returncode == 2 and "gains.mu3" in out.stderr
    failing = tmp_path / "failing.yaml"
    failing.write_text(HEXAGON.read_text().replace("duration: 60.0", "duration: 1.0"))
    out = _cli("run", str(failing), "--no-video", "--out", str(tmp_path / "o"))
    assert out.returncode == 1 and "formation_error_below failed" in out.stderr
    assert (tmp_path / "o" / "hexagon_swap" / "summary.json").exists()
    out = _cli("validate", str(HEXAGON))
    assert out.returncode == 0 and "alpha" in out.stdout
    out = _cli("schema")
    assert out.returncode == 0 and "properties" in json.loads(out.stdout)


def test_cli_video_size_and_fps_override_the_scenario(tmp_path):
    import imageio.v3 as iio

    short_run = tmp_path / "short.yaml"
    short_run.write_text(HEXAGON.read_text().replace("duration: 60.0", "duration: 1.0"))
    mp4 = tmp_path / "v.mp4"
    out = _cli("run", str(short_run), "--video", str(mp4), "--size", "320x240", "--fps", "12",
               "--no-plot", "--no-progress")
    assert out.returncode == 1, out.stderr  # 1 s is too short to settle; the video is made
    frames = iio.imread(mp4)
    assert frames.shape == (12, 240, 320, 3)
    bad = tmp_path / "bad.mp4"
    out = _cli("run", str(short_run), "--video", str(bad), "--size", "330x240")
    assert out.returncode == 2 and not bad.exists()
    assert "command line: video.size[0]: got 330; allowed: a multiple of 16" in out.stderr
    out = _cli("run", str(short_run), "--no-video", "--size", "640")
    assert out.returncode == 2 and "allowed: WIDTHxHEIGHT" in out.stderr
    out = _cli("run", str(short_run), "--video", str(bad), "--size", "16x32")  # under 64x48
    assert out.returncode == 2 and not bad.exists() and "Traceback" not in out.stderr
    assert "video.size[0]: got 16; allowed: greater than or equal to 64" in out.stderr
    assert "video.size[1]: got 32; allowed: greater than or equal to 48" in out.stderr


@pytest.mark.parametrize(("option", "value", "allowed"), [
    ("--sensitivity", "-1", "from 0 to 1,000"), ("--sensitivity", "1000000000", "from 0 to 1,000"),
    ("--workers", "0", ">= 1"), ("--workers", "two", ">= 1")])
def test_cli_run_refuses_a_count_out_of_range_before_running(capsys, tmp_path, option, value,
                                                              allowed):
    from sim.cli import main
    with pytest.raises(SystemExit) as stop:
        main(["run", str(HEXAGON), "--controls", "--out", str(tmp_path / "o"), option, value])
    assert stop.value.code == 2 and not (tmp_path / "o").exists()
    assert (f"argument {option}: got '{value}'; allowed: an integer {allowed}"
            in capsys.readouterr().err)


@pytest.mark.parametrize("command", ["run", "validate"])
def test_cli_refuses_a_folder_without_scenarios(capsys, tmp_path, command):
    # A CI gate on a mistyped or emptied folder must not pass for having run nothing.
    from sim.cli import main
    empty = tmp_path / "scenarios"
    empty.mkdir()
    (empty / "notes.txt").write_text("not a scenario")
    assert main([command, str(HEXAGON), str(empty)]) == 2
    err = capsys.readouterr().err
    assert f"error: {empty}: a folder without scenarios; allowed: a scenario file" in err
    (empty / "hexagon.yaml").write_text(HEXAGON.read_text())
    assert main(["validate", str(empty)]) == 0  # a folder with one is taken


def test_sim_run_is_the_notebook_entry_point():
    import sim
    res = sim.run(short(HEXAGON, 0.5))
    assert isinstance(res, sim.Result) and res.summary["steps"] == 51


@pytest.mark.parametrize("scenario", [123, b"name: x", None])
def test_sim_run_refuses_what_is_not_a_scenario_naming_what_is(scenario):
    import sim
    with pytest.raises(TypeError, match=r"^scenario: got .*; allowed: a path to a scenario "
                                        r"file, a Scenario \(sim.scenario.loads\) or a Setup$"):
        sim.run(scenario)


def test_cli_bench_json_reports_every_stage():
    # What the figures are made of, not how fast they are (no test times anything).
    out = _cli("bench", "--sizes", "10", "--steps", "3", "--controller-sizes", "--json")
    assert out.returncode == 0, out.stderr
    (row,) = json.loads(out.stdout)["sizes"]
    us = row["us_per_agent_step"]
    assert set(us) == {"state", "controller", "audit", "physics", "recorder", "total",
                       "bare_pymunk", "bare_pymunk_at_rest"}
    assert all(x > 0 for x in us.values())
    assert us["total"] == pytest.approx(
        us["state"] + us["controller"] + us["audit"] + us["physics"] + us["recorder"])
    assert row["ratio_to_bare_pymunk"] == pytest.approx(us["total"] / us["bare_pymunk"])
    assert row["ratio_to_bare_pymunk_at_rest"] == pytest.approx(
        us["total"] / us["bare_pymunk_at_rest"])
