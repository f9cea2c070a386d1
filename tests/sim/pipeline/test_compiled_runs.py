"""The shipped scenarios run the same on the compiled kernels as on the numpy reference:
same contacts, same clearances (controllers' and pymunk's), same trajectory."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from controllers.sensing import Proximity
from sim.ci.pytest_plugin import full_run_in_ci
from sim.pipeline.engine import COMPILED, REFERENCE
from sim.pipeline.simulation import Simulation

# the shipped scenarios CI runs in full (swarm_10000 has its own one-second test)
SCENARIOS = [p for p in sorted((Path(__file__).resolve().parents[3] / "scenarios").glob("*.yaml"))
             if full_run_in_ci(p)]


def _run(path: Path, steps: int | None, reference: bool) -> Simulation:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = Simulation(path, engine=REFERENCE if reference else COMPILED)
    assert isinstance(sim.sensor.proximity, Proximity)
    k = 0
    while not sim.done and (steps is None or k < steps):
        sim.step()
        k += 1
    return sim


def _same(path: Path, steps: int | None) -> None:
    ref = _run(path, steps, True)
    fast = _run(path, steps, False)
    assert type(ref.sensor.proximity) is Proximity
    assert type(fast.sensor.proximity) is not Proximity  # the compiled one really ran
    assert fast.world.contacts == ref.world.contacts
    a, b = ref.trajectory(), fast.trajectory()
    for key in ("p", "phi", "v", "u", "min_clear_agents", "min_clear_obstacles",
                "pm_clear_agents", "pm_clear_obstacles", "max_link_d"):
        np.testing.assert_array_equal(b[key], a[key], err_msg=key)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_first_second_matches_the_reference(path: Path) -> None:
    _same(path, 100)


@pytest.mark.slow
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_whole_run_matches_the_reference(path: Path) -> None:
    _same(path, None)
