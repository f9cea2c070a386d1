"""The formation law as velocity targets of differential-drive robots: an example of a
controller that commands ``(v, omega)`` (docs/robots.md, "Commands").

This is how the Robotarium drives its unicycles: a single-integrator velocity ``w`` of the
point ``d`` ahead of the centre maps to ``v = Re(e^{-i theta} w)``,
``omega = Im(e^{-i theta} w) / d`` (the near-identity diffeomorphism). Here ``w`` is the
velocity the law's acceleration would give the projected point by the end of the step.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from controllers.dynamics import VELOCITY, velocity_command
from controllers.paper import PaperController
from controllers.protocol import Controller, Observation, Report, Task


class VelocityTargets(Controller):
    """Eq. (3-6) (the ``paper`` controller) on the projected points, returned as velocity
    targets.

    Parameters
    ----------
    projection : float
        ``d`` (m): the ``dynamics.projection`` of the fleet.
    """

    command = VELOCITY

    def __init__(self, projection: float = 0.1) -> None:
        if not (isinstance(projection, int | float) and projection > 0):
            raise ValueError(f"velocity_targets option projection = {projection!r}: must be "
                             "a distance > 0 (m)")
        self.d = float(projection)
        self.law = PaperController()

    def reset(self, task: Task) -> None:
        self.law.reset(task)

    def broadcast(self) -> dict[str, NDArray[np.complex128]]:
        return self.law.broadcast()  # the formation law's p~ and v~

    def step(self, obs: Observation) -> tuple[NDArray[np.complex128], Report]:
        a, report = self.law.step(obs)
        w = (obs.v + a * obs.dt) * np.exp(-1j * obs.phi)  # the point's velocity, body frame
        return velocity_command(w.real, w.imag / self.d), report
