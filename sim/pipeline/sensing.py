"""What the sensors report instead of the true state (``disturbances.sensing``).

Before the Sense stage: ``SensingDelay`` (the state ``k`` steps ago; the initial one until
then) and ``PoseNoise`` (Gaussian noise on each sensed position, per world axis, and on
each sensed heading, per agent and step); every relative position, distance and normal is
then computed from these poses. After it: ``HeadingBias`` (agent i's relative positions
in a frame rotated by its fixed compass error theta_i) and ``Dropout`` (a sensed
neighbour missing for a step: its last sensed relative position is held). Each agent's own
state in the observation stays exact.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from controllers.protocol import Measurement
from sim.pipeline.noise import added
from sim.pipeline.step import Step

__all__ = ["Dropout", "HeadingBias", "PoseNoise", "SensingDelay"]


class SensingDelay:
    """The sensors see the state of ``k`` steps ago (the initial state until then)."""

    def __init__(self, k: int) -> None:
        self.k = k
        self.past: list[tuple[NDArray[Any], NDArray[Any], NDArray[Any]]] = []

    def __call__(self, s: Step) -> None:
        self.past.append((s.seen_p, s.seen_phi, s.seen_v))
        if len(self.past) > self.k + 1:
            del self.past[0]
        s.seen_p, s.seen_phi, s.seen_v = self.past[0]

    def summary(self) -> dict[str, Any]:
        return {"latency_steps": self.k}


class PoseNoise:
    """Gaussian noise on the sensed positions (m, per world axis) and headings (rad)."""

    def __init__(self, std: float, heading_std: float, n: int,
                 rng: np.random.Generator) -> None:
        self.std, self.heading_std, self.n, self.rng = std, heading_std, n, rng

    def __call__(self, s: Step) -> None:
        x, y, h = self.rng.standard_normal((3, self.n))
        if self.std:
            s.seen_p = added(s.seen_p, self.std, x, y)
        if self.heading_std:
            s.seen_phi = s.seen_phi + self.heading_std * h

    def summary(self) -> dict[str, Any]:
        return {}


class HeadingBias:
    """Agent i's relative positions in its frame, rotated by its compass error theta_i."""

    def __init__(self, theta: NDArray[np.float64], observers: NDArray[np.int64]) -> None:
        self.theta = theta
        self.rotation = np.exp(-1j * theta)[observers]

    def __call__(self, s: Step) -> None:
        m = s.measured
        assert m is not None
        s.measured = Measurement(m.near, m.sensed * self.rotation, m.near_dv)

    def summary(self) -> dict[str, Any]:
        return {"theta": self.theta.tolist()}


class Dropout:
    """Each sensing row is missing for a step with probability ``p``; its last value is
    held (nothing drops at the first step)."""

    def __init__(self, p: float, rows: int, rng: np.random.Generator) -> None:
        self.p, self.rows, self.rng = p, rows, rng
        self.last: NDArray[np.complex128] | None = None
        self.count = 0

    def __call__(self, s: Step) -> None:
        m = s.measured
        assert m is not None
        missing = self.rng.random(self.rows) < self.p
        sensed = m.sensed
        if self.last is not None:
            hit = int(np.count_nonzero(missing))
            s.events["dropouts"] = hit
            if hit:
                self.count += hit
                sensed = np.where(missing, self.last, sensed)
                s.measured = Measurement(m.near, sensed, m.near_dv)
        self.last = sensed

    def summary(self) -> dict[str, Any]:
        return {"dropouts": self.count}
