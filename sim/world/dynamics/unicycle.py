"""The differential-drive box (:data:`controllers.dynamics.UNICYCLE`): it moves only along
its heading, its wheels saturate, and the controller drives its projected point.

Before every substep the hook reads the bodies once, then writes them once:

1. **No lateral slip.** The velocity is split along the heading the bodies last moved with
   (``e_prev``): without a contact it lies along it to rounding, since the force acted along
   it, and its lateral part is the slip a contact's impulse gave (recorded: the largest in
   m/s). The forward part is turned onto the current heading (the wheels roll; the lateral
   constraint does no work) and the lateral part dropped (the wheels do not slide).
2. **Wheel limits.** The wheel speeds ``(v +- omega b / 2) / r`` are scaled together to at
   most ``max_wheel_speed`` (the turn's curvature kept), then ``v`` to ``max_speed`` and
   ``omega`` to ``max_angular_speed``; each substep in which an agent's wheels were scaled
   is counted.
3. **The law on the projected point.** ``F`` along the heading and ``tau`` from
   :func:`controllers.dynamics.projected_wrench` for the held acceleration, clipped to
   ``max_force`` and ``max_torque``.

chipmunk's step then moves the positions with these velocities (so a substep without a
contact moves each box along its heading), applies the wrench, and solves the contacts: a
contact may still push a box sideways and turn it within that substep, and the next hook
removes the sideways part. pymunk's contacts remain the judge of collisions.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controllers.dynamics import UNICYCLE, projected_point, projected_wrench
from sim.world.dynamics.base import Actuation, Bodies, Dynamics, Fleet, State, SubstepHook

__all__ = ["Unicycle"]

_C = NDArray[np.complex128]
_F = NDArray[np.float64]


class Unicycle(Dynamics):
    """Differential-drive boxes; ``limits`` holds the per-agent figures of the
    ``dynamics:`` block (``sim.scenario.dynamics.limits``)."""

    model = UNICYCLE
    torques = True

    def __init__(self, fleet: Fleet, limits: Mapping[str, _F] | None = None) -> None:
        super().__init__(fleet, limits)
        lim = self.limits
        self.d = lim["projection"]
        self.r, self.base = lim["wheel_radius"], lim["wheel_base"]
        self.max_wheel, self.max_speed = lim["max_wheel_speed"], lim["max_speed"]
        self.max_omega = lim["max_angular_speed"]
        self.max_force, self.max_torque = lim["max_force"], lim["max_torque"]
        self.u: _C = np.zeros(len(self.d), complex)
        self.moving: _C | None = None  # e^{i theta} the bodies last moved along
        self.substeps = self.saturated_substeps = self.saturated_agent_substeps = 0
        self.max_slip = self.max_wheel_seen = 0.0

    def command(self, u: _C, out: Actuation) -> None:
        self.u = u  # held; the wrench is recomputed before every substep

    @property
    def substep(self) -> SubstepHook:
        return self._drive

    def controlled(self, state: State) -> tuple[_C, _C]:
        return projected_point(state.p, np.exp(1j * state.phi), state.v, state.omega, self.d)

    def _drive(self, h: float, bodies: Bodies, out: Actuation) -> None:
        s = bodies.read()
        heading = np.exp(1j * s.phi)
        moving = heading if self.moving is None else self.moving
        along = moving.conj() * s.v
        forward, omega = along.real, s.omega
        self.max_slip = max(self.max_slip, float(np.abs(along.imag).max(initial=0.0)))
        wheel = self._wheels(forward, omega)
        over = wheel > self.max_wheel
        if over.any():
            scale = np.where(over, self.max_wheel / np.where(over, wheel, 1.0), 1.0)
            forward, omega = forward * scale, omega * scale
            self.saturated_substeps += 1
            self.saturated_agent_substeps += int(np.count_nonzero(over))
        forward = np.clip(forward, -self.max_speed, self.max_speed)
        omega = np.clip(omega, -self.max_omega, self.max_omega)
        self.max_wheel_seen = max(self.max_wheel_seen,
                                  float(self._wheels(forward, omega).max(initial=0.0)))
        bodies.set_velocities(heading * forward, omega)
        self.moving = heading
        self.substeps += 1
        f = self.fleet
        force, torque = projected_wrench(self.u, heading, forward, omega, f.masses, f.moments,
                                         self.d)
        out.set(heading * np.clip(force, -self.max_force, self.max_force),
                np.clip(torque, -self.max_torque, self.max_torque))

    def _wheels(self, forward: _F, omega: _F) -> _F:
        """The faster wheel's speed, ``max |v +- omega b / 2| / r`` (rad/s)."""
        half = 0.5 * self.base * omega
        return np.maximum(np.abs(forward + half), np.abs(forward - half)) / self.r

    def summary(self) -> dict[str, Any]:
        return {"wheel_saturated": {"substeps": self.saturated_substeps,
                                    "agent_substeps": self.saturated_agent_substeps,
                                    "fraction": self.saturated_substeps / max(self.substeps, 1)},
                "max_wheel_speed_reached": self.max_wheel_seen,
                "max_lateral_slip": self.max_slip}
