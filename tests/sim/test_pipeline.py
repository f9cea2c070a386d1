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
#: before it became a pipeline of stages (numpy and numba at their baseline CPU target,
#: controllers/determinism.py); with no disturbance set they must not change.
DIGESTS = {
    ("tiny.yaml", "paper"): "44ac8c412e12757f525fa34078a884e016736963bc9281ca956f5fc8727f35ca",
    ("leaders.yaml", "paper"):
        "c28fd12f995c924162040665e9cb790f1c50f6ef6b23df8a4456e3e1440c60f6",
    ("compare_swap.yaml", "paper"):
        "c632a5cbdf06cf581e6390d22f55020808827fdb03726b8c3a630b7527b553c2",
    ("compare_swap.yaml", "cbf"):
        "a155a5ea2146c3b8f8cdb1cd1e86e5fec6debd28468ff42242d3301c05a75ff5",
    ("hexagon.yaml", "nominal"):
        "80f993662e38232549e70400d4518315dd6fa274b15d47cc07dc79e0cae14e2a",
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
