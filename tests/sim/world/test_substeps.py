"""A model's held forces step the world in one compiled call (sim.world.substeps.hold): the
same bits as the Python loop of substeps, contacts and their times included."""

from __future__ import annotations

import numpy as np

from controllers.sensing import Rectangles
from sim.world.dynamics import Actuation, Bodies, SubstepHook
from sim.world.dynamics.double_integrator import DoubleIntegrator
from sim.world.space import World


class Hooked(DoubleIntegrator):
    """The double integrator through the Python loop: a substep hook that changes nothing."""

    @property
    def substep(self) -> SubstepHook:
        return self._keep

    def _keep(self, h: float, bodies: Bodies, out: Actuation) -> None:
        pass


def _head_on(model: type[DoubleIntegrator]) -> World:
    p0 = np.array([0j, 1.3 + 0.05j, 3 + 0.4j, 4.1 + 0.4j])
    v0 = np.array([1.0, -1.0, 0.7, -0.9], complex)
    return World(p0, np.array([0.0, 0.1, 0.0, -0.2]), v0, np.full(4, 0.6), np.full(4, 0.3),
                 np.ones(4), Rectangles(), clearance_radius=0.5, dynamics=model)


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint64)


def test_held_forces_step_as_the_python_loop_does_contacts_and_their_times_included() -> None:
    compiled, loop = _head_on(DoubleIntegrator), _head_on(Hooked)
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
