"""Wind (``disturbances.environment``): a drag force on each box's projected side, after
the actuators, so no actuator limit applies to it.

The air moves at ``wind + gust``, the gust an Ornstein-Uhlenbeck process per world axis
(stationary std, correlation time tau; exact discretisation at dt, started from its
stationary law). On a box at velocity v the force is ``drag * L * |w - v| (w - v)``,
``L = l |sin(a - phi)| + w |cos(a - phi)|`` its side projected across the relative wind
of direction a: it depends on heading and size, so agents feel different forces. Held
over the control step, as the actuation.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sim.pipeline.step import Step
from sim.scenario.disturbances import Environment

__all__ = ["Wind"]


class Wind:
    """The environment's accelerations over ``[t, t + dt)``, in ``Step.push``."""

    def __init__(self, env: Environment, lengths: NDArray[np.float64],
                 widths: NDArray[np.float64], masses: NDArray[np.float64], dt: float,
                 rng: np.random.Generator) -> None:
        self.wind = complex(*env.wind)
        self.drag, self.rng = env.drag, rng
        self.lengths, self.widths, self.masses = lengths, widths, masses
        self.gust = env.gust
        self.g = 0j
        if env.gust is not None:
            self.decay = math.exp(-dt / env.gust.tau)
            self.kick = env.gust.std * math.sqrt(1.0 - self.decay ** 2)
            x, y = rng.standard_normal(2)
            self.g = env.gust.std * complex(x, y)
        self.peak = 0.0

    def __call__(self, s: Step) -> None:
        if s.k and self.gust is not None:
            x, y = self.rng.standard_normal(2)
            self.g = self.decay * self.g + self.kick * complex(x, y)
        rel = (self.wind + self.g) - s.v
        a = np.angle(rel) - s.phi
        side = self.lengths * np.abs(np.sin(a)) + self.widths * np.abs(np.cos(a))
        force = self.drag * side * np.abs(rel) * rel
        s.push = force / self.masses
        self.peak = max(self.peak, float(np.abs(s.push).max(initial=0.0)))

    def summary(self) -> dict[str, Any]:
        return {"peak_accel": self.peak}
