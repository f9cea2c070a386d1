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
   :func:`controllers.dynamics.projected_wrench` for the held acceleration (or, for
   :data:`~controllers.dynamics.VELOCITY` targets, from
   :func:`controllers.dynamics.tracking_wrench`), clipped to ``max_force`` and
   ``max_torque``.

chipmunk's step then moves the positions with these velocities (so a substep without a
contact moves each box along its heading), applies the wrench, and solves the contacts: a
contact may still push a box sideways and turn it within that substep, and the next hook
removes the sideways part. pymunk's contacts remain the judge of collisions.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numba.extending import register_jitable
from numpy.typing import NDArray

from controllers.dynamics import (
    UNICYCLE,
    VELOCITY,
    projected_point,
    projected_wrench,
    tracking_wrench,
)
from controllers.kernels.cache import cached_njit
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
        first = self.moving is None
        moving = self.u if self.moving is None else self.moving  # unread when first
        f = self.fleet
        heading, v, omega, force, torque, slip, over, wheel = _drive(
            s.phi, s.v, s.omega, moving, first, self.u, self.kind == VELOCITY, f.masses,
            f.moments, self.d, self.r, self.base, self.max_wheel, self.max_speed,
            self.max_omega, self.max_force, self.max_torque)
        bodies.set_velocities(v, omega)
        out.set(force, torque)
        self.moving = heading
        self.substeps += 1
        self.max_slip = max(self.max_slip, slip)
        self.max_wheel_seen = max(self.max_wheel_seen, wheel)
        if over:
            self.saturated_substeps += 1
            self.saturated_agent_substeps += over

    def summary(self) -> dict[str, Any]:
        return {"wheel_saturated": {"substeps": self.saturated_substeps,
                                    "agent_substeps": self.saturated_agent_substeps,
                                    "fraction": self.saturated_substeps / max(self.substeps, 1)},
                "max_wheel_speed_reached": self.max_wheel_seen,
                "max_lateral_slip": self.max_slip}


_wrench = register_jitable(projected_wrench)
_track = register_jitable(tracking_wrench)


@cached_njit
def _drive(phi: _F, v: _C, omega: _F, moving: _C, first: bool, u: _C, track: bool, m: _F,
           inertia: _F,
           d: _F, r: _F, base: _F, max_wheel: _F, max_speed: _F, max_omega: _F,
           max_force: _F, max_torque: _F) -> tuple[_C, _C, _F, _C, _F, float, int, float]:
    """One substep's pass over every agent (module docstring, steps 1-3): the headings,
    the velocities and angular velocities to write, the world-frame forces and torques,
    and the largest lateral slip (m/s), the count of agents whose wheels were scaled and
    the fastest wheel (rad/s). ``moving`` is the headings of the last pass (unread when
    ``first``: the bodies have not moved under the model yet); ``track``: ``u`` holds
    velocity targets, not the projected point's acceleration."""
    n = len(phi)
    heading = np.exp(1j * phi)
    if first:
        moving = heading
    forward, w = np.empty(n), np.empty(n)
    slip, over, fastest = 0.0, 0, 0.0
    for k in range(n):
        along = moving[k].conjugate() * v[k]
        slip = max(slip, abs(along.imag))
        fk, wk = along.real, omega[k]
        half = 0.5 * base[k] * wk
        wheel = max(abs(fk + half), abs(fk - half)) / r[k]
        if wheel > max_wheel[k]:
            fk, wk = fk * (max_wheel[k] / wheel), wk * (max_wheel[k] / wheel)
            over += 1
        fk = min(max(fk, -max_speed[k]), max_speed[k])
        wk = min(max(wk, -max_omega[k]), max_omega[k])
        half = 0.5 * base[k] * wk
        fastest = max(fastest, max(abs(fk + half), abs(fk - half)) / r[k])
        forward[k], w[k] = fk, wk
    if track:
        force, torque = _track(u, forward, w, m, inertia)
    else:
        force, torque = _wrench(u, heading, forward, w, m, inertia, d)
    force = np.minimum(np.maximum(force, -max_force), max_force)
    torque = np.minimum(np.maximum(torque, -max_torque), max_torque)
    return heading, heading * forward, w, heading * force, torque, slip, over, fastest
