"""Agents failing mid-run (``disturbances.faults``), after the actuators: ``halt`` brakes
to rest within its ``halt_time`` at a constant deceleration and then cancels any velocity
each step (a static obstacle that resists pushes), ``coast`` applies no force (the world
has no friction: it drifts), ``freeze`` holds the actuation it had before the fault (a
stuck actuator), ``silent`` moves on and stops sending (:mod:`sim.pipeline.network`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from sim.pipeline.step import Step
from sim.scenario.disturbances import Fault

__all__ = ["Faults"]


class Faults:
    """The faults of a run, each striking at the first step at or after its time."""

    def __init__(self, faults: list[Fault], agents: tuple[int, ...], names: tuple[str, ...],
                 dt: float) -> None:
        n = len(names)
        self.faults, self.agents, self.names, self.dt = faults, agents, names, dt
        self.struck: list[float | None] = [None] * len(faults)
        self.failed = np.zeros(n, bool)
        self.last: NDArray[np.complex128] = np.zeros(n, complex)  # actuation before the fault
        self.hold: NDArray[np.complex128] = np.zeros(n, complex)

    def __call__(self, s: Step) -> None:
        assert s.u is not None
        u = s.u
        changed = False
        for q, (f, i) in enumerate(zip(self.faults, self.agents, strict=True)):
            if self.struck[q] is None:
                if s.t < f.at:
                    continue
                self.struck[q] = s.t
                self.failed = self.failed.copy()  # StepInfos keep the mask of their step
                self.failed[i] = True
                self.hold[i] = self.last[i]
            if f.kind == "silent":
                continue
            if not changed:
                u, changed = u.copy(), True
            if f.kind == "coast":
                u[i] = 0.0
            elif f.kind == "freeze":
                u[i] = self.hold[i]
            else:  # halt: v reaches 0 at at + halt_time, then is cancelled every step
                u[i] = -s.v[i] / max(f.at + f.halt_time - s.t, self.dt)
        s.u = u
        self.last = u
        s.failed = self.failed

    def summary(self) -> list[dict[str, Any]]:
        return [{"agent": i, "name": self.names[i], "kind": f.kind, "at": f.at, "struck": t}
                for f, i, t in zip(self.faults, self.agents, self.struck, strict=True)]
