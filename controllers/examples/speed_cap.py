"""The formation law with a speed cap: an example of a user controller (docs/controllers.md)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from controllers.paper import NominalController
from controllers.protocol import Controller, Observation, Report, Task


class SpeedCap(Controller):
    """Eq. (4) (the ``nominal`` controller), braking any agent that would exceed ``v_max``.

    Parameters
    ----------
    v_max : float
        Largest speed (m/s) an agent may reach at the end of a control step.
    """

    def __init__(self, v_max: float = 0.5) -> None:
        if not (isinstance(v_max, int | float) and v_max > 0):
            raise ValueError(f"speed_cap option v_max = {v_max!r}: must be a speed > 0 (m/s)")
        self.v_max = float(v_max)
        self.law = NominalController()

    def reset(self, task: Task) -> None:
        self.law.reset(task)

    def broadcast(self) -> dict[str, NDArray[np.complex128]]:
        return self.law.broadcast()  # the formation law's p~ and v~

    def step(self, obs: Observation) -> tuple[NDArray[np.complex128], Report]:
        a, report = self.law.step(obs)
        v_next = obs.v + a * obs.dt  # velocity after holding a for one step
        speed = np.abs(v_next)
        over = speed > self.v_max
        # Just enough acceleration to end the step at v_max, in the same direction.
        a[over] = (v_next[over] * (self.v_max / speed[over]) - obs.v[over]) / obs.dt
        counts = {**report.counts, "capped": int(over.sum())}  # keep the law's counts
        return a, Report(active=over, counts=counts)
