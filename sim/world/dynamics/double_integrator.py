"""The double integrator of eq. (2): ``F = m u`` at the centre, no torque, held over the
control step (:data:`controllers.dynamics.DOUBLE_INTEGRATOR`)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from controllers.dynamics import DOUBLE_INTEGRATOR
from sim.world.dynamics.base import Actuation, Dynamics

__all__ = ["DoubleIntegrator"]


class DoubleIntegrator(Dynamics):
    """One force write per control step: the acceleration is held over the substeps, which
    is what :class:`controllers.dynamics.HoldMap` samples exactly."""

    model = DOUBLE_INTEGRATOR

    def command(self, u: NDArray[np.complex128], out: Actuation) -> None:
        out.set(self.fleet.masses * u)  # eq. (2): m p'' = F
