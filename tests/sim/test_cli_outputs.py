"""An output folder that cannot be written is refused (exit 2) before anything runs."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from sim.cli import main
from sim.core.io import unwritable


def test_unwritable_says_why_and_creates_nothing(tmp_path: Path) -> None:
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    assert unwritable(tmp_path) is None
    assert unwritable(tmp_path / "new" / "deeper") is None
    assert not (tmp_path / "new").exists()  # checked, not created
    assert unwritable(blocker / "out") == f"{blocker} is not a folder"
    if os.geteuid() != 0:  # root writes anywhere: the mode test needs a plain user
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        assert unwritable(locked / "out") == f"{locked} is not writable"


@pytest.mark.parametrize(("command", "option"), [
    (["run", "{scenario}", "--no-video", "--out", "{bad}"], "--out"),
    (["run", "{scenario}", "--no-video", "--junit", "{bad}/junit.xml"], "--junit"),
    (["run", "{scenario}", "--video-dir", "{bad}"], "--video-dir"),
    (["run", "{scenario}", "--video", "{bad}/x.mp4"], "--video"),
    (["sweep", "{scenario}", "--runs", "2", "--out", "{bad}"], "--out"),
    (["compare", "{scenario}", "--out", "{bad}"], "--out"),
    (["render", "{scenario}", "--video", "{bad}/x.mp4"], "--video"),
])
def test_unwritable_outputs_exit_2_before_any_run(tmp_path, data_dir, capsys, monkeypatch,
                                                  command, option):
    import sim.pipeline.runner

    def never(*args, **kwargs):  # a run would be a failure of the check
        raise AssertionError("a run started")

    monkeypatch.setattr(sim.pipeline.runner, "simulate", never)
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    bad = blocker / "out"
    argv = [a.format(scenario=data_dir / "tiny.yaml", bad=bad) for a in command]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {option} {bad}")
    assert f"({blocker} is not a folder); allowed: a folder that can be created" in err
