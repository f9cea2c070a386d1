"""Wind (``disturbances.environment``): a drag force on each box's projected side, after
the actuators, so no actuator limit applies to it.

The air moves at ``wind + gust``, the gust an Ornstein-Uhlenbeck process per world axis
(stationary std, correlation time tau; exact discretisation at dt, started from its
stationary law). On a box at velocity v the force is ``drag * L * |w - v| (w - v)``,
``L = l |sin(a - phi)| + w |cos(a - phi)|`` its side projected across the relative wind
of direction a: it depends on heading and size, so agents feel different forces. Held
over the control step, as the actuation.

The drag is :func:`drag`, numpy's calls, and :func:`_drag`, the same operations in one
compiled loop, which the stage calls where numpy's ``arctan2``, ``sin`` and ``cos`` are the C
library's (``barrier.LIBM``): the same bits (:mod:`controllers.kernels.arith`), without a
dozen numpy calls on n values each.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controllers.kernels import barrier
from controllers.kernels.arith import cabs, cdiv_real, cmul
from controllers.kernels.cache import cached_njit
from sim.pipeline.step import Step
from sim.scenario.disturbances import Environment

__all__ = ["Wind", "drag"]

_F = NDArray[np.float64]
_C = NDArray[np.complex128]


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
        air = self.wind + self.g
        if barrier.LIBM:
            s.push, peak = _drag(air, s.v, s.phi, self.lengths, self.widths, self.masses,
                                 self.drag)
        else:
            s.push = drag(air, s.v, s.phi, self.lengths, self.widths, self.masses, self.drag)
            peak = np.abs(s.push).max(initial=0.0)
        self.peak = max(self.peak, float(peak))

    def summary(self) -> dict[str, Any]:
        return {"peak_accel": self.peak}


def drag(air: complex, v: _C, phi: _F, lengths: _F, widths: _F, masses: _F,
         coefficient: float) -> _C:
    """Each box's acceleration from the drag of air moving at ``air`` (m/s)."""
    rel = air - v
    a = np.angle(rel) - phi
    side = lengths * np.abs(np.sin(a)) + widths * np.abs(np.cos(a))
    force = coefficient * side * np.abs(rel) * rel
    return force / masses


@cached_njit
def _drag(air: complex, v: np.ndarray, phi: np.ndarray, lengths: np.ndarray,
          widths: np.ndarray, masses: np.ndarray, coefficient: float) -> tuple:
    """:func:`drag`, and the largest ``|push|`` (0 for no agent, NaN if any is NaN, as
    numpy's ``max(initial=0.0)``)."""
    n = len(v)
    push = np.empty(n, np.complex128)
    peak = 0.0
    for q in range(n):
        re, im = air.real - v[q].real, air.imag - v[q].imag
        a = math.atan2(im, re) - phi[q]
        side = lengths[q] * abs(math.sin(a)) + widths[q] * abs(math.cos(a))
        fr, fi = cmul((coefficient * side) * cabs(re, im), 0.0, re, im)
        pr, pi = cdiv_real(fr, fi, masses[q])
        push[q] = complex(pr, pi)
        m = cabs(pr, pi)
        if m > peak or m != m:  # NaN stays
            peak = m
    return push, peak
