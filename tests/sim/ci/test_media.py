"""A run's record beside its media: written by rectform run, read back, and compared with a
fresh run (bit for bit under the same versions and CPU target, else within tolerances)."""

from __future__ import annotations

import copy
import json
import subprocess
import sys

import pytest

from sim.ci.media import (
    differences,
    make_record,
    media_current,
    perturb,
    read_record,
    record_path,
    same_bits,
)
from sim.cli import main
from sim.pipeline.runner import run
from sim.scenario import load


@pytest.fixture(scope="module")
def tiny(data_dir):
    """tiny's setup and summary, as if run at the baseline CPU target (so that its record
    is compared bit for bit whatever target this suite runs at)."""
    setup = load(data_dir / "tiny.yaml").build()
    summary = copy.deepcopy(run(setup).summary)
    summary["platform"]["determinism"]["limited"] = True
    return setup, summary


def test_a_record_matches_its_own_run_and_not_a_changed_one(tiny):
    setup, summary = tiny
    record = make_record(summary, setup)
    assert differences(summary, record) == []
    moved = copy.deepcopy(summary)
    moved["trajectory_sha256"] = "0" * 64
    [why] = differences(moved, record)
    assert "trajectory digest" in why and "the code changed what it computes" in why


def test_other_versions_compare_the_figures_within_their_tolerances(tiny):
    setup, summary = tiny
    record = make_record(summary, setup)
    other = copy.deepcopy(summary)
    other["versions"]["numpy"] = "0.0.0"
    other["trajectory_sha256"] = "1" * 64
    assert not same_bits(other, record["summary"])
    assert differences(other, record) == []  # bits may differ; the figures agree
    other["formation"]["final_error"] *= 1.02
    other["contact_count"] += 1
    whys = differences(other, record)
    assert any(w.startswith("formation.final_error") for w in whys)
    assert any(w.startswith("contact_count") for w in whys)


def test_a_free_cpu_target_is_not_taken_for_the_same_bits(tiny):
    _, summary = tiny
    other = copy.deepcopy(summary)
    other["platform"]["determinism"]["limited"] = False
    assert not same_bits(other, summary) and same_bits(summary, summary)


def test_a_sensitive_figure_is_not_compared_across_versions(tiny):
    setup, summary = tiny
    err = summary["formation"]["final_error"]
    fake = [copy.deepcopy(summary) for _ in range(2)]
    fake[0]["formation"]["final_error"] = err * 1.1
    fake[1]["formation"]["final_error"] = err * 0.95
    record = make_record(summary, setup, fake)
    assert record["perturbed"]["sensitive"]
    assert record["perturbed"]["final_error_spread"] == pytest.approx(0.15)
    other = copy.deepcopy(summary)
    other["versions"]["numpy"] = "0.0.0"
    other["formation"]["final_error"] = err * 3  # another draw of the deadlock
    assert differences(other, record) == []
    other["contact_count"] += 1  # the counts still are
    assert differences(other, record)
    calm = make_record(summary, setup, [copy.deepcopy(summary)])  # the negative control
    assert not calm["perturbed"]["sensitive"]
    other["contact_count"] -= 1
    assert any(w.startswith("formation.final_error") for w in differences(other, calm))


def test_perturbed_starts_are_seeded_and_tiny(tiny):
    setup, _ = tiny
    a, b = perturb(setup, 1), perturb(setup, 1)
    assert (a.p0 == b.p0).all() and (a.p0 != setup.p0).any()
    assert abs(a.p0 - setup.p0).max() < 1e-11
    assert (perturb(setup, 2).p0 != a.p0).any()


def test_only_changed_draws_a_video_again_only_when_its_record_moved(data_dir, tmp_path,
                                                                      capsys):
    args = ["run", str(data_dir / "tiny.yaml"), "--video-dir", str(tmp_path),
            "--no-progress", "--only-changed", "--sensitivity", "1"]
    assert main(args) == 0
    mp4, rec = tmp_path / "tiny.mp4", record_path(tmp_path / "tiny.mp4")
    record = read_record(rec)
    assert record is not None and len(record["perturbed"]["trajectory_sha256"]) == 1
    stamp = mp4.stat().st_mtime_ns
    capsys.readouterr()
    assert main(args) == 0
    assert "media unchanged" in capsys.readouterr().out
    assert mp4.stat().st_mtime_ns == stamp
    record["summary"]["trajectory_sha256"] = "0" * 64  # the negative control: a stale record,
    record["summary"]["contact_count"] += 1  # seen bit for bit or, at a free target, in a figure
    rec.write_text(json.dumps(record))
    assert main(args) == 0
    assert "media unchanged" not in capsys.readouterr().out
    assert mp4.stat().st_mtime_ns != stamp
    assert read_record(rec)["summary"]["trajectory_sha256"] != "0" * 64


def test_only_changed_simulates_each_scenario_once(data_dir, tmp_path, capsys, monkeypatch):
    import sim.pipeline.runner
    from sim.pipeline.simulation import Simulation

    made: list[str] = []

    class Counted(Simulation):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self.setup.name)

    monkeypatch.setattr(sim.pipeline.runner, "Simulation", Counted)
    scen, vids = tmp_path / "s", tmp_path / "v"
    scen.mkdir()
    text = (data_dir / "tiny.yaml").read_text()
    (scen / "tiny.yaml").write_text(text)
    (scen / "other.yaml").write_text(text.replace("name: tiny", "name: other"))
    args = ["run", str(scen), "--video-dir", str(vids), "--no-progress", "--only-changed",
            "--size", "160x128"]
    assert main(args) == 0
    assert sorted(made) == ["other", "tiny"]  # both drawn, each simulated once
    stamps = {n: (vids / f"{n}.mp4").stat().st_mtime_ns for n in ("tiny", "other")}
    (scen / "other.yaml").write_text(text.replace("name: tiny", "name: other")
                                     .replace("radius: 2.0", "radius: 2.2"))
    made.clear()
    capsys.readouterr()
    assert main(args) == 0
    assert sorted(made) == ["other", "tiny"]  # the edited one too: once, then drawn
    out = capsys.readouterr().out
    assert "tiny: media unchanged" in out and "other: media unchanged" not in out
    assert (vids / "tiny.mp4").stat().st_mtime_ns == stamps["tiny"]
    assert (vids / "other.mp4").stat().st_mtime_ns != stamps["other"]


def test_media_are_not_current_without_their_files(tiny, tmp_path):
    setup, summary = tiny
    video = tmp_path / "tiny.mp4"
    assert not media_current(video, None, summary, setup)


def test_the_plugin_fails_a_scenario_whose_record_is_stale(data_dir, tmp_path):
    scen = tmp_path / "s"
    scen.mkdir()
    (scen / "tiny.yaml").write_text((data_dir / "tiny.yaml").read_text())
    vids = tmp_path / "v"
    assert main(["run", str(scen), "--video-dir", str(vids), "--no-progress"]) == 0

    def pytest_run() -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "pytest", str(scen), "-q",
                               "-p", "no:cacheprovider", "-o", "addopts=",
                               "--rectform-records", str(vids)],
                              capture_output=True, text=True, cwd=tmp_path, timeout=300)

    assert pytest_run().returncode == 0
    rec = vids / "tiny.json"
    data = json.loads(rec.read_text())
    data["summary"]["trajectory_sha256"] = "f" * 64
    data["summary"]["contact_count"] += 1  # stale either way (see above)
    rec.write_text(json.dumps(data))
    proc = pytest_run()
    assert proc.returncode == 1 and "is stale" in proc.stdout
    rec.unlink()
    proc = pytest_run()
    assert proc.returncode == 1 and "no record" in proc.stdout
