"""What the actuators make of the controller's accelerations (``disturbances.actuation``),
in this order: gain error, noise, rate limit, saturation, delay. Each stage replaces
``Step.u``; the controller's own ``Step.a`` is untouched.

The limits' arithmetic is one compiled call each (:func:`_rate_limited`,
:func:`_saturated`), the same operations as their numpy forms (:func:`rate_limited`,
:func:`saturated`, the readable reference) in the same order, so the same bits
(:mod:`controllers.kernels.arith`): at 100 agents a handful of numpy calls cost more than
the arithmetic. The noise is :func:`sim.pipeline.noise.added`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from controllers.dynamics import HoldMap
from controllers.kernels.arith import cabs, cmul
from controllers.kernels.cache import cached_njit
from sim.pipeline.noise import added
from sim.pipeline.step import Step

__all__ = ["ActuationDelay", "ActuatorNoise", "GainError", "RateLimit", "Saturation",
           "SpeedLimit", "rate_limited", "saturated"]

_C = NDArray[np.complex128]


class GainError:
    """Each agent's actuation is multiplied by ``1 + gain_noise * N(0, 1)``, drawn once."""

    def __init__(self, gain_noise: float, n: int, rng: np.random.Generator) -> None:
        self.factor = 1.0 + gain_noise * rng.standard_normal(n)

    def __call__(self, s: Step) -> None:
        assert s.u is not None
        s.u = s.u * self.factor

    def summary(self) -> dict[str, Any]:
        return {"gain": self.factor.tolist()}


class ActuatorNoise:
    """Gaussian noise per world axis (m/s^2), drawn per control step and held over it."""

    def __init__(self, std: float, n: int, rng: np.random.Generator) -> None:
        self.std, self.n, self.rng = std, n, rng

    def __call__(self, s: Step) -> None:
        assert s.u is not None
        x, y = self.rng.standard_normal((2, self.n))
        s.u = added(s.u, self.std, x, y)

    def summary(self) -> dict[str, Any]:
        return {}


class _Counted:
    """A limit that counts the steps and agent-steps in which it acted."""

    event = ""

    def __init__(self) -> None:
        self.steps = self.agent_steps = self.total = 0

    def _count(self, s: Step, hit: int) -> None:
        self.total += 1
        if hit:
            self.steps += 1
            self.agent_steps += hit
        s.events[self.event] = hit

    def summary(self) -> dict[str, Any]:
        return {self.event: {"steps": self.steps, "agent_steps": self.agent_steps,
                             "fraction": self.steps / max(self.total, 1)}}


class RateLimit(_Counted):
    """The actuation changes by at most ``rate_limit * dt`` per step (it starts from 0)."""

    event = "rate_limited"

    def __init__(self, rate: float, dt: float, n: int) -> None:
        super().__init__()
        self.step = rate * dt
        self.prev: NDArray[np.complex128] = np.zeros(n, complex)

    def __call__(self, s: Step) -> None:
        assert s.u is not None
        s.u, hit = _rate_limited(s.u, self.prev, self.step)
        self.prev = s.u
        self._count(s, hit)


class Saturation(_Counted):
    """``|u|`` is clipped to ``max_accel`` (the direction kept)."""

    event = "saturated"

    def __init__(self, max_accel: float) -> None:
        super().__init__()
        self.max = max_accel

    def __call__(self, s: Step) -> None:
        assert s.u is not None
        s.u, hit = _saturated(s.u, self.max)
        self._count(s, hit)


class SpeedLimit(_Counted):
    """The double integrator's ``dynamics.max_speed``: where the held actuation would take
    ``|v|`` above it by the end of the step (``v+`` of :class:`HoldMap`), it is replaced by
    the one that reaches the limit in the same direction. It acts after every actuation
    disturbance, on what the robot applies."""

    event = "speed_limited"

    def __init__(self, max_speed: NDArray[np.float64], dt: float) -> None:
        super().__init__()
        self.max, self.hold = max_speed, HoldMap(dt)

    def __call__(self, s: Step) -> None:
        assert s.u is not None
        ahead = self.hold.velocity(s.v, s.u)
        m = np.abs(ahead)
        over = m > self.max
        hit = int(np.count_nonzero(over))
        if hit:
            reach = ahead * (self.max / np.where(over, m, 1.0))
            s.u = np.where(over, (reach - s.v) / self.hold.dt, s.u)
        self._count(s, hit)


class ActuationDelay:
    """The actuation of ``k`` steps ago is applied (0 before the first one arrives)."""

    def __init__(self, k: int, n: int) -> None:
        self.k = k
        self.buffer = np.zeros((k, n), complex)

    def __call__(self, s: Step) -> None:
        assert s.u is not None
        slot = s.k % self.k
        out = self.buffer[slot].copy()
        self.buffer[slot] = s.u
        s.u = out

    def summary(self) -> dict[str, Any]:
        return {"latency_steps": self.k}


def rate_limited(u: _C, prev: _C, step: float) -> tuple[_C, int]:
    """``u`` changed from ``prev`` by at most ``step`` (``|u - prev|``), and how many agents
    that limited (``u`` itself where none)."""
    d = u - prev
    m = np.abs(d)
    over = m > step
    hit = int(np.count_nonzero(over))
    if hit:
        u = prev + np.where(over, d * (step / np.where(over, m, 1.0)), d)
    return u, hit


def saturated(u: _C, most: float) -> tuple[_C, int]:
    """``u`` with ``|u|`` clipped to ``most`` (the direction kept), and how many agents that
    clipped (``u`` itself where none)."""
    m = np.abs(u)
    over = m > most
    hit = int(np.count_nonzero(over))
    if hit:
        u = np.where(over, u * (most / np.where(over, m, 1.0)), u)
    return u, hit


@cached_njit
def _rate_limited(u: np.ndarray, prev: np.ndarray, step: float) -> tuple:
    """:func:`rate_limited`, compiled."""
    n = len(u)
    out = np.empty(n, np.complex128)
    hit = 0
    for q in range(n):
        dr, di = u[q].real - prev[q].real, u[q].imag - prev[q].imag
        m = cabs(dr, di)
        if m > step:
            dr, di = cmul(dr, di, step / m, 0.0)
            hit += 1
        out[q] = complex(prev[q].real + dr, prev[q].imag + di)
    return (out, hit) if hit else (u, 0)


@cached_njit
def _saturated(u: np.ndarray, most: float) -> tuple:
    """:func:`saturated`, compiled."""
    n = len(u)
    out = u.copy()
    hit = 0
    for q in range(n):
        m = cabs(u[q].real, u[q].imag)
        if m > most:
            re, im = cmul(u[q].real, u[q].imag, most / m, 0.0)
            out[q] = complex(re, im)
            hit += 1
    return (out, hit) if hit else (u, 0)
