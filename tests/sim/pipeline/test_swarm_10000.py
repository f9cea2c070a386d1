"""The shipped 10,000-agent scenario: it builds (sparse checks, its sigma_3) and runs one
simulated second with the full law and pymunk's audit (its full run is skipped by CI's
scenario collection; docs/performance.md has its figures)."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from sim.diagnose.prediction import SlowSettlingWarning
from sim.pipeline.simulation import Simulation
from sim.scenario import load

SWARM = Path(__file__).parents[3] / "scenarios" / "swarm_10000.yaml"


@pytest.mark.slow
def test_swarm_10000_builds_and_runs_one_simulated_second():
    setup = load(SWARM).build()
    law = setup.law
    assert law.n == 10_000 and not law.dense
    assert law.spectrum.sigma_low == pytest.approx(0.0161, rel=0.01)
    assert law.spectrum.resolved
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SlowSettlingWarning)  # its slowest mode: documented
        sim = Simulation(setup)
    try:
        for _ in range(round(1.0 / setup.dt)):
            sim.step()
        assert not sim.world.contacts
    finally:
        sim.close()
