"""A control step's substeps in one compiled call: held forces (sim.world.substeps.hold) and
the unicycle's own loop (Unicycle.run_substeps) give the same bits as the world's Python
loop of substeps, contacts and their times included."""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import pytest

from controllers.sensing import Rectangles
from sim.world.dynamics import Actuation, Bodies, SubstepHook
from sim.world.dynamics.base import Dynamics
from sim.world.dynamics.double_integrator import DoubleIntegrator
from sim.world.dynamics.unicycle import Unicycle
from sim.world.space import World


class Hooked(DoubleIntegrator):
    """The double integrator through the Python loop: a substep hook that changes nothing."""

    @property
    def substep(self) -> SubstepHook:
        return self._keep

    def _keep(self, h: float, bodies: Bodies, out: Actuation) -> None:
        pass


class Looped(Unicycle):
    """The unicycle through the world's Python loop of its substep hook."""

    def run_substeps(self, *args: object) -> bool:
        return False


_LIMITS = {"projection": 0.1, "wheel_radius": 0.05, "wheel_base": 0.3, "max_wheel_speed": 30.0,
           "max_speed": math.inf, "max_angular_speed": math.inf, "max_force": math.inf,
           "max_torque": math.inf}


def _head_on(model: type[Dynamics]) -> World:
    p0 = np.array([0j, 1.3 + 0.05j, 3 + 0.4j, 4.1 + 0.4j])
    v0 = np.array([1.0, -1.0, 0.7, -0.9], complex)
    phi0 = np.array([0.0, 0.1, 0.0, -0.2])
    if issubclass(model, Unicycle):
        v0 = np.abs(v0) * np.exp(1j * (phi0 + np.array([0.0, np.pi, 0.0, np.pi])))
        phi0 = phi0 + np.array([0.0, np.pi, 0.0, np.pi])
    dynamics = partial(model, limits={k: np.full(4, x) for k, x in _LIMITS.items()})
    return World(p0, phi0, v0, np.full(4, 0.6), np.full(4, 0.3), np.ones(4), Rectangles(),
                 clearance_radius=0.5, dynamics=dynamics)


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint64)


@pytest.mark.parametrize(("model", "looped"), [(DoubleIntegrator, Hooked), (Unicycle, Looped)],
                         ids=["held forces", "unicycle"])
def test_one_call_steps_as_the_python_loop_does_contacts_and_their_times_included(
        model: type[Dynamics], looped: type[Dynamics]) -> None:
    compiled, loop = _head_on(model), _head_on(looped)
    u = np.array([0.5, -0.25j, 0.1 + 0.1j, -0.3])
    for _ in range(60):
        for w in (compiled, loop):
            w.step(u, 0.01, 10)
    assert compiled.contacts == loop.contacts
    assert compiled.time == loop.time
    for a, b in zip(compiled.state(), loop.state(), strict=True):
        np.testing.assert_array_equal(_bits(a), _bits(b))
    # The contacts begin inside a step's compiled call, at a substep after its first:
    # a time stamp that ignored which substep was running would be off.
    assert compiled.contacts
    steps = np.array([c.t for c in compiled.contacts]) / 0.01
    assert np.any(np.abs(steps - np.round(steps)) > 0.05)
