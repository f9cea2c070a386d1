"""The control step as a pipeline of stages: the stage list, bit-identity with the loop it
replaced, the engine as a constructor argument, and StepInfo as the step's one output."""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pytest

import sim
from controllers.determinism import state
from controllers.kernels import CompiledController
from sim.core.provenance import versions
from sim.pipeline.engine import REFERENCE
from sim.pipeline.simulation import Simulation
from sim.record.results import trajectory_digest
from sim.scenario import load

DATA = Path(__file__).resolve().parents[2] / "data"
CORE = ["Physics", "Judge", "Sense", "Communicate", "Control", "Actuate"]

#: trajectory_digest of the 1 s trajectories, with numpy and numba at their baseline CPU
#: target (controllers/determinism.py). Taken from the loop before it became a pipeline of
#: stages, which gave the same digests; taken again when the kernels' multiply-adds came to
#: round as numpy's baseline loops do. With no disturbance set they must not change.
DIGESTS = {
    ("tiny.yaml", "paper"): "daa8bc7473df92abf458f646e79203ec093964d07c5a140674a3d884a63854be",
    ("leaders.yaml", "paper"):
        "ee3b4a1b8b2792f5b59df071ec1d6d88b79b3f9ffaccb18dd8936959f36a226f",
    ("compare_swap.yaml", "paper"):
        "8f7b7d2e9968850dd05ce87543bb28f4a8a2b521bef2a3fba152e62b052a1ae1",
    ("compare_swap.yaml", "cbf"):
        "36c180966faa86c5931fa057f6e96207067fecba45aa86ec38cdce0809c48fb7",
    ("hexagon.yaml", "nominal"):
        "d45070e08c7f29a6c729f4eda209249679b067bcacaec9322d7e78c21f4db78c",
}


def short(name: str, kind: str = "paper", seconds: float = 1.0) -> sim.Simulation:
    scenario = load(DATA / name).with_controller(kind)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Simulation(dataclasses.replace(scenario.build(), duration=seconds))


#: The versions the digests were taken with (the lock's).
TAKEN_WITH = {"numpy": "2.4.6", "numba": "0.68.1", "llvmlite": "0.50.0", "pymunk": "7.4.0",
              "scipy": "1.17.1", "daqp": "0.11.0"}
_SAME = state()["limited"] and all(versions()[k] == v for k, v in TAKEN_WITH.items())


@pytest.mark.skipif(not _SAME, reason="digests of the lock's versions at the baseline CPU target")
@pytest.mark.parametrize("case", sorted(DIGESTS), ids=lambda c: f"{c[0]}:{c[1]}")
def test_without_disturbances_the_trajectory_is_bit_identical(case: tuple[str, str]) -> None:
    s = short(*case)
    while not s.done:
        s.step()
    assert trajectory_digest(s.trajectory()) == DIGESTS[case]


def test_the_digest_sees_one_bit() -> None:
    # negative control: the digest changes when one value moves by one ulp
    s = short("tiny.yaml", seconds=0.1)
    while not s.done:
        s.step()
    traj = s.trajectory()
    before = trajectory_digest(traj)
    traj["p"] = traj["p"].copy()
    traj["p"][-1, 0] = np.nextafter(traj["p"][-1, 0].real, np.inf) + 1j * traj["p"][-1, 0].imag
    assert trajectory_digest(traj) != before


def test_without_disturbances_the_pipeline_is_the_six_core_stages() -> None:
    assert short("tiny.yaml").pipeline.names() == CORE


def test_the_engine_is_a_constructor_argument() -> None:
    compiled, reference = short("tiny.yaml"), Simulation(short("tiny.yaml").setup,
                                                          engine=REFERENCE)
    assert type(compiled.controller.law) is CompiledController  # type: ignore[attr-defined]
    assert type(reference.controller.law) is REFERENCE.law  # type: ignore[attr-defined]
    assert type(reference.sensor.proximity) is REFERENCE.proximity
    for _ in range(20):  # the same law (to rounding: the kernels are built for a baseline CPU)
        a, b = compiled.step(), reference.step()
        np.testing.assert_allclose(a.u, b.u, rtol=0, atol=1e-12)


def test_step_info_carries_what_the_recorder_and_video_read() -> None:
    s = short("compare_swap.yaml", seconds=0.2)
    info = s.step()
    assert info.applied is info.u  # nothing between what is wanted and what is done
    assert info.near is info.observation.near  # exact sensing: one measurement
    assert dict(info.events) == {} and info.failed.size == 0
    assert s.recorder.k == 1 and s.recorder.data["tc"][0] == info.t
