"""The control step as a pipeline of stages: the stage list, bit-identity with the loop it
replaced, the engine as a constructor argument, and StepInfo as the step's one output."""

from __future__ import annotations

import dataclasses
import hashlib
import warnings
from pathlib import Path

import numpy as np
import pytest

import sim
from controllers.kernels import CompiledController
from sim.pipeline.engine import REFERENCE
from sim.pipeline.simulation import Simulation
from sim.scenario import load

DATA = Path(__file__).resolve().parents[1] / "data"
CORE = ["Physics", "Judge", "Sense", "Communicate", "Control", "Actuate"]

#: sha256 of the 1 s trajectories (all arrays, sorted keys, dtype, shape, bytes) of the loop
#: before it became a pipeline of stages; with no disturbance set they must not change.
DIGESTS = {
    ("tiny.yaml", "paper"): "1410f8c86dd9e426beee5e16b5c3419510df90f181b6e9f217d283f6b2933247",
    ("leaders.yaml", "paper"):
        "870e54c3dea61588fa7f8355d9a494b8a7999952b8b55392313d5f9a225cf6f2",
    ("compare_swap.yaml", "paper"):
        "33c58e22aabc2df2747fbef52e9bd6892e3803fdf0a93ada64934a82afee40f5",
    ("compare_swap.yaml", "cbf"):
        "8820b68dd6bb133063382201e1e553a0abd064cb032dd9ecd7bf5f8e517d4632",
    ("hexagon.yaml", "nominal"):
        "0e8c392d284efc4ead28b71c2c4383d118c3240fd642960ef09296280b486a64",
}


def digest(traj: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for key in sorted(traj):
        a = np.ascontiguousarray(traj[key])
        h.update(key.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def short(name: str, kind: str = "paper", seconds: float = 1.0) -> sim.Simulation:
    scenario = load(DATA / name).with_controller(kind)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Simulation(dataclasses.replace(scenario.build(), duration=seconds))


@pytest.mark.parametrize("case", sorted(DIGESTS), ids=lambda c: f"{c[0]}:{c[1]}")
def test_without_disturbances_the_trajectory_is_bit_identical(case: tuple[str, str]) -> None:
    s = short(*case)
    while not s.done:
        s.step()
    assert digest(s.trajectory()) == DIGESTS[case]


def test_the_digest_sees_one_bit() -> None:
    # negative control: the digest changes when one value moves by one ulp
    s = short("tiny.yaml", seconds=0.1)
    while not s.done:
        s.step()
    traj = s.trajectory()
    before = digest(traj)
    traj["p"] = traj["p"].copy()
    traj["p"][-1, 0] = np.nextafter(traj["p"][-1, 0].real, np.inf) + 1j * traj["p"][-1, 0].imag
    assert digest(traj) != before


def test_without_disturbances_the_pipeline_is_the_six_core_stages() -> None:
    assert short("tiny.yaml").pipeline.names() == CORE


def test_the_engine_is_a_constructor_argument() -> None:
    compiled, reference = short("tiny.yaml"), Simulation(short("tiny.yaml").setup,
                                                          engine=REFERENCE)
    assert type(compiled.controller.law) is CompiledController  # type: ignore[attr-defined]
    assert type(reference.controller.law) is REFERENCE.law  # type: ignore[attr-defined]
    assert type(reference.sensor.proximity) is REFERENCE.proximity
    for _ in range(20):
        a, b = compiled.step(), reference.step()
        np.testing.assert_array_equal(a.u, b.u)


def test_step_info_carries_what_the_recorder_and_video_read() -> None:
    s = short("compare_swap.yaml", seconds=0.2)
    info = s.step()
    assert info.applied is info.u  # nothing between what is wanted and what is done
    assert info.near is info.observation.near  # exact sensing: one measurement
    assert dict(info.events) == {} and info.failed.size == 0
    assert s.recorder.k == 1 and s.recorder.data["tc"][0] == info.t
