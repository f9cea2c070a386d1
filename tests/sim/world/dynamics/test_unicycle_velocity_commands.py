"""Velocity targets ``(v, omega)`` for differential-drive robots: tracked with the
documented gains under ``max_force`` and ``max_torque``, taken only by the unicycle, and
the angular rates in every observation."""

from __future__ import annotations

import math
import warnings
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from controllers.dynamics import ACCELERATION, SPEED_GAIN, TURN_GAIN, VELOCITY, velocity_command
from controllers.sensing import Rectangles
from sim.pipeline.runner import run
from sim.pipeline.simulation import Simulation
from sim.scenario import ScenarioError, ScenarioWarning, Setup, loads
from sim.world.dynamics.unicycle import Unicycle
from sim.world.space import World

HEXAGON = Path(__file__).resolve().parents[3] / "data" / "hexagon.yaml"
UNICYCLE = {"model": "unicycle", "projection": 0.15, "wheel_radius": 0.05, "wheel_base": 0.3,
            "max_wheel_speed": 12.0}
TARGETS = {"kind": "python", "target": "controllers.examples.velocity_targets:VelocityTargets",
           "options": {"projection": 0.15}}
H, SUBSTEPS = 0.001, 10  # substep (s) and substeps per control step of the world tests


def _world(kind: str, **given: float) -> World:
    figures = {"projection": 0.1, "wheel_radius": 0.05, "wheel_base": 0.3,
               "max_wheel_speed": math.inf, "max_speed": math.inf,
               "max_angular_speed": math.inf, "max_force": math.inf, "max_torque": math.inf}
    limits = {k: np.full(2, given.get(k, v)) for k, v in figures.items()}
    world = World(np.array([0.0, 10.0 + 0j]), np.array([0.0, 1.0]), np.zeros(2, complex),
                  np.full(2, 0.6), np.full(2, 0.3), np.full(2, 2.0), Rectangles(),
                  clearance_radius=0.5, dynamics=partial(Unicycle, limits=limits))
    world.dynamics.accept(kind)
    return world


def _drive(world: World, command: np.ndarray, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    """Forward speeds and angular rates after ``seconds`` under a held ``command``."""
    for _ in range(round(seconds / (H * SUBSTEPS))):
        world.step(command, H * SUBSTEPS, SUBSTEPS)
    s = world.state()
    return (s.v * np.exp(-1j * s.phi)).real, s.omega


def test_velocity_targets_follow_the_documented_first_order_lag() -> None:
    v_star, w_star = np.array([0.4, -0.2]), np.array([1.0, -2.0])
    target = velocity_command(v_star, w_star)
    v, w = _drive(_world(VELOCITY), target, 0.1)
    # per substep v += h k (v* - v): after n substeps v* (1 - (1 - k h)^n); the speed's
    # increment is turned with the box within the substep, hence (omega h)^2
    turn = (np.abs(w_star).max() * H) ** 2
    np.testing.assert_allclose(v, v_star * (1 - (1 - SPEED_GAIN * H) ** 100), rtol=turn)
    np.testing.assert_allclose(w, w_star * (1 - (1 - TURN_GAIN * H) ** 100), rtol=1e-9)
    v, w = _drive(_world(VELOCITY), target, 3.0)  # 30 time constants
    np.testing.assert_allclose(v, v_star, rtol=turn)
    np.testing.assert_allclose(w, w_star, atol=1e-9)
    # negative control: the same numbers read as the projected point's acceleration
    v_a, _ = _drive(_world(ACCELERATION), target, 3.0)
    assert np.abs(v_a - v_star).max() > 0.1


def test_velocity_tracking_stays_under_max_force_and_max_torque() -> None:
    world = _world(VELOCITY, max_force=0.2, max_torque=0.01)  # m = 2 kg
    inertia = world.dynamics.fleet.moments
    v, w = _drive(world, velocity_command(np.array([0.4, 0.4]), np.array([1.0, 1.0])), 1.0)
    # the lag asks 10 x 0.4 x 2 = 8 N and far more torque than allowed: both held at the
    # bound for the whole second (the speed to the turn's (omega h)^2, as above)
    assert np.all(v <= 0.2 / 2.0 * 1.0)
    np.testing.assert_allclose(v, 0.2 / 2.0 * 1.0, rtol=(w.max() * H) ** 2)
    np.testing.assert_allclose(w, 0.01 / inertia * 1.0, rtol=1e-9)


def test_velocity_targets_respect_the_wheel_limit() -> None:
    world = _world(VELOCITY, max_wheel_speed=8.0)  # 0.4 m/s straight ahead at most
    _drive(world, velocity_command(np.array([1.0, 0.0]), np.array([0.0, 10.0])), 2.0)
    summary = world.dynamics.summary()  # the wheels each substep moved with
    assert summary["max_wheel_speed_reached"] <= 8.0 * (1 + 1e-12)
    assert summary["wheel_saturated"]["agent_substeps"] > 0


def _doc(dynamics: object = UNICYCLE, controller: object = TARGETS, **extra: object) -> str:
    doc = yaml.safe_load(HEXAGON.read_text())
    doc["timing"]["duration"] = 2.0
    doc.pop("expect", None)
    doc["dynamics"] = dynamics
    if controller is not None:
        doc["controller"] = controller
    doc.update(extra)
    return yaml.safe_dump(doc)


def _quiet_build(text: str) -> Setup[Any]:
    with warnings.catch_warnings():  # the hexagon settles in longer than these runs
        warnings.simplefilter("ignore", ScenarioWarning)
        return loads(text).build()


def test_a_velocity_commanding_controller_drives_a_unicycle_fleet() -> None:
    setup = _quiet_build(_doc())
    targets = run(setup)
    law = run(_quiet_build(_doc(controller=None)))
    assert targets.summary["status"] == "completed" and targets.summary["collision_free"]
    traj = targets.trajectory
    assert np.abs(traj["omega"]).max() > 0.1  # they turn
    # the recorded command is the targets: forward speeds within the wheels' 0.6 m/s
    assert 0.05 < np.abs(traj["u"].real).max()
    assert targets.summary["dynamics"]["max_wheel_speed_reached"] <= 12.0 * (1 + 1e-12)
    assert targets.summary["trajectory_sha256"] != law.summary["trajectory_sha256"]


def test_the_observation_carries_the_angular_rates() -> None:
    sim = Simulation(_quiet_build(_doc(controller=None)))
    for _ in range(30):
        sim.step()
    st = sim.observe()
    assert st.observation is not None
    np.testing.assert_array_equal(st.observation.omega, st.omega)
    assert np.abs(st.omega).max() > 0.01


@pytest.mark.parametrize(("dynamics", "extra", "field", "allowed"), [
    ({"model": "double_integrator"}, {}, "controller",
     "allowed for dynamics model double_integrator: acceleration"),
    (UNICYCLE, {"disturbances": {"actuation": {"max_accel": 1.0}}},
     "disturbances.actuation.max_accel", "an acceleration limit only for a controller"),
])
def test_velocity_targets_where_they_do_not_apply_are_refused(
        dynamics: object, extra: dict[str, object], field: str, allowed: str) -> None:
    with pytest.raises(ScenarioError, match=allowed) as info:
        _quiet_build(_doc(dynamics, **extra))
    assert field in str(info.value)
