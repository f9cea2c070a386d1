"""``pytest -m "not slow"`` runs no shipped scenario in full: the guard of tests/conftest.py
fails a test that does, and lets a shortened run or a test's own scenario through."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pytest

from sim.pipeline.simulation import Simulation
from sim.scenario import load


@pytest.fixture
def shipped_scenarios(tmp_path: Path, data_dir: Path) -> Path:
    # tiny.yaml (1 s) stands in for the shipped scenarios of this module's tests
    folder = tmp_path / "scenarios"
    folder.mkdir()
    shutil.copy(data_dir / "tiny.yaml", folder / "tiny.yaml")
    return folder


def _finish(sim: Simulation) -> None:
    while not sim.done:
        sim.step()
    sim.result()


def test_a_full_run_of_a_shipped_scenario_fails_a_unit_test(shipped_scenarios):
    with pytest.raises(pytest.fail.Exception, match=r"tiny\.yaml ran in full .* not marked slow"):
        _finish(Simulation(shipped_scenarios / "tiny.yaml"))


def test_a_shortened_run_or_a_test_scenario_passes(shipped_scenarios, data_dir):
    # negative controls: half the run of the shipped file, the whole run of a test's own
    setup = load(shipped_scenarios / "tiny.yaml").build()
    _finish(Simulation(dataclasses.replace(setup, duration=0.5)))
    _finish(Simulation(data_dir / "tiny.yaml"))
