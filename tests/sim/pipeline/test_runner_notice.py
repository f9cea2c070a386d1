"""A run with progress says why its first step is slow (the kernels compile after a fresh
install or an edit), once, and says nothing when that step is quick or progress is off."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import pytest

import sim.pipeline.runner as runner
from sim.pipeline.simulation import Simulation
from sim.scenario import load

ROOT = Path(__file__).resolve().parents[3]
NOTICE = "the first step loads the law's compiled kernels"


@pytest.fixture
def setup():
    s = dataclasses.replace(load(ROOT / "tests" / "data" / "hexagon.yaml").build(),
                            duration=0.05)
    Simulation(s).step()  # the kernels are loaded (or compiled) before the runs below
    return s


@pytest.fixture
def slow_first_step(monkeypatch):
    step = Simulation.step

    def slow(self):
        if self.t == 0.0:
            time.sleep(0.6)
        return step(self)

    monkeypatch.setattr(Simulation, "step", slow)
    monkeypatch.setattr(runner, "SLOW_FIRST_STEP", 0.1)


def test_a_slow_first_step_is_explained_once(setup, slow_first_step, capsys):
    runner.run(setup, progress=True)
    err = capsys.readouterr().err
    assert err.count(NOTICE) == 1
    assert f"{setup.name}: " in err and "compiles them first" in err


def test_no_word_without_progress(setup, slow_first_step, capsys):
    runner.run(setup, progress=False)
    assert NOTICE not in capsys.readouterr().err


def test_no_word_when_the_first_step_is_quick(setup, capsys, monkeypatch):
    monkeypatch.setattr(runner, "SLOW_FIRST_STEP", 0.3)  # the warm first step takes ms
    runner.run(setup, progress=True)
    time.sleep(0.5)  # a timer left running would have fired by now
    assert NOTICE not in capsys.readouterr().err
