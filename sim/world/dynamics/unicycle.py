"""The differential-drive box (:data:`controllers.dynamics.UNICYCLE`): it moves only along
its heading, its wheels saturate, and the controller drives its projected point.

Before every substep one compiled pass (:func:`drive`) goes through the agents' bodies in
place (:mod:`sim.world.cpbody`): it reads each heading, velocity and angular velocity, and
writes the velocity and angular velocity that chipmunk's step then moves the body with, and
the force and torque it then applies:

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

from collections.abc import Callable, Mapping
from typing import Any, cast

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
from sim.world import cpbody as cp
from sim.world.dynamics.base import Actuation, Bodies, Dynamics, Fleet, State, SubstepHook
from sim.world.substeps import SPACE_STEP, space_step

__all__ = ["Unicycle"]

_C = NDArray[np.complex128]
_F = NDArray[np.float64]


class Unicycle(Dynamics):
    """Differential-drive boxes; ``limits`` holds the per-agent figures of the
    ``dynamics:`` block (``sim.scenario.dynamics.limits``)."""

    model = UNICYCLE
    applies_wrench = True

    def __init__(self, fleet: Fleet, limits: Mapping[str, _F] | None = None) -> None:
        super().__init__(fleet, limits)
        lim = self.limits
        self.d = lim["projection"]
        # One row per agent, one column per figure in drive()'s order: one argument for all.
        self._figures = np.array([fleet.masses, fleet.moments, self.d, lim["wheel_radius"],
                                  lim["wheel_base"], lim["max_wheel_speed"], lim["max_speed"],
                                  lim["max_angular_speed"], lim["max_force"],
                                  lim["max_torque"]], float).T.copy()
        n = len(self.d)
        self.u: _C = np.zeros(n, complex)
        self._moving: _C = np.zeros(n, complex)  # e^{i theta} the bodies last moved along
        # substeps, substeps with a wheel scaled, agent-substeps so, largest slip, fastest
        # wheel: drive() adds to them in place.
        self._tally = np.zeros(5)

    def command(self, u: _C, out: Actuation) -> None:
        # Held: the wrench is recomputed before every substep.
        self.u = np.ascontiguousarray(u, np.complex128)

    @property
    def substep(self) -> SubstepHook:
        return self._drive

    def controlled(self, state: State) -> tuple[_C, _C]:
        return project(state.p, state.phi, state.v, state.omega, self.d)

    def _drive(self, h: float, bodies: Bodies, out: Actuation) -> None:
        drive(bodies.addresses, self._figures, self.u, self.kind == VELOCITY, self._moving,
              self._tally)

    def run_substeps(self, space: int, h: float, substeps: int, bodies: Bodies,
                     substep: NDArray[np.int64]) -> bool:
        drive_substeps(SPACE_STEP, space, h, substeps, substep, bodies.addresses,
                       self._figures, self.u, self.kind == VELOCITY, self._moving,
                       self._tally)
        return True

    def summary(self) -> dict[str, Any]:
        substeps, saturated, agent_substeps, slip, wheel = self._tally
        return {"wheel_saturated": {"substeps": int(saturated),
                                    "agent_substeps": int(agent_substeps),
                                    "fraction": float(saturated / max(substeps, 1.0))},
                "max_wheel_speed_reached": float(wheel),
                "max_lateral_slip": float(slip)}


# The numpy forms, compiled as they are and called on one agent's scalars.
_point: Callable[..., tuple[complex, complex]] = cast(Any, register_jitable(projected_point))
_wrench: Callable[..., tuple[float, float]] = cast(Any, register_jitable(projected_wrench))
_track: Callable[..., tuple[float, float]] = cast(Any, register_jitable(tracking_wrench))


@cached_njit
def project(p: _C, phi: _F, v: _C, omega: _F, d: _F) -> tuple[_C, _C]:
    """:func:`controllers.dynamics.projected_point` of every agent, heading
    ``np.exp(1j phi)``: the numpy form compiled, agent by agent. It rounds as numpy's array
    operations do, their multiply-adds fused or not (``controllers.kernels.arith``): in
    each complex product one factor has a zero part, so every multiply-add adds an exact
    zero (its test compares the bits)."""
    n = len(p)
    point, velocity = np.empty(n, np.complex128), np.empty(n, np.complex128)
    for k in range(n):
        point[k], velocity[k] = _point(p[k], np.exp(1j * phi[k]), v[k], omega[k], d[k])
    return point, velocity


@cached_njit
def drive(bodies: NDArray[np.uintp], figures: _F, u: _C, track: bool, moving: _C,
          tally: _F) -> None:
    """One substep's pass over every agent (module docstring, steps 1-3), one agent at a
    time.

    ``bodies`` are the agents' ``cpBody`` addresses (:func:`sim.world.cpbody.addresses`):
    the pass reads each heading (chipmunk's own ``cos``, ``sin`` of the angle), velocity
    and angular velocity there, and writes the velocity, the angular velocity, the
    world-frame force and the torque back. ``figures`` holds, one row each, the masses,
    moments, projections, wheel radii, wheel bases and the limits on wheel speed, speed,
    angular speed, force and torque; ``track``: ``u`` holds
    :data:`~controllers.dynamics.VELOCITY` targets, not the projected point's acceleration.
    ``moving`` is rewritten with the headings (unread on the first pass, before the bodies
    moved under the model); ``tally`` gains one substep, the substep if a wheel was scaled,
    the count of agents whose wheels were, and keeps the largest lateral slip (m/s) and the
    fastest wheel (rad/s).
    """
    first = tally[0] == 0.0
    slip, over, fastest = tally[3], 0, tally[4]
    for k in range(len(bodies)):
        body = cp.words(bodies[k])
        x, y = body[cp.VELOCITY], body[cp.VELOCITY + 1]
        v = complex(x + (0.0 * y - 0.0), 0.0 + y)  # as numpy forms x + 1j * y
        heading = complex(body[cp.ROTATION], body[cp.ROTATION + 1])  # np.exp(1j * angle)
        # 1. The slip: the velocity along and across the heading it last moved with.
        along = (heading if first else moving[k]).conjugate() * v
        slip = max(slip, abs(along.imag))
        forward, omega = along.real, body[cp.ANGULAR_VELOCITY]
        # 2. The wheels' limits.
        radius, base, max_wheel = figures[k, 3], figures[k, 4], figures[k, 5]
        half = 0.5 * base * omega
        wheel = max(abs(forward + half), abs(forward - half)) / radius
        scaled = wheel > max_wheel
        if scaled:
            forward, omega = forward * (max_wheel / wheel), omega * (max_wheel / wheel)
            over += 1
        limited = (min(max(forward, -figures[k, 6]), figures[k, 6]),
                   min(max(omega, -figures[k, 7]), figures[k, 7]))
        if scaled or limited != (forward, omega):  # else the wheels turn as computed
            forward, omega = limited
            half = 0.5 * base * omega
            wheel = max(abs(forward + half), abs(forward - half)) / radius
        fastest = max(fastest, wheel)
        # 3. The wrench of the projected point's acceleration (or of the velocity targets),
        # within its bounds.
        if track:
            force, torque = _track(u[k], forward, omega, figures[k, 0], figures[k, 1])
        else:
            force, torque = _wrench(u[k], heading, forward, omega, figures[k, 0],
                                    figures[k, 1], figures[k, 2])
        force = min(max(force, -figures[k, 8]), figures[k, 8])
        torque = min(max(torque, -figures[k, 9]), figures[k, 9])
        velocity, push = heading * forward, heading * force
        body[cp.VELOCITY], body[cp.VELOCITY + 1] = velocity.real, velocity.imag
        body[cp.ANGULAR_VELOCITY] = omega
        body[cp.FORCE], body[cp.FORCE + 1], body[cp.TORQUE] = push.real, push.imag, torque
        moving[k] = heading
    tally[0] += 1.0
    if over:
        tally[1] += 1.0
        tally[2] += over
    tally[3], tally[4] = slip, fastest


@cached_njit
def drive_substeps(step: int, space: int, h: float, substeps: int, substep: NDArray[np.int64],
                   bodies: NDArray[np.uintp], figures: _F, u: _C, track: bool, moving: _C,
                   tally: _F) -> None:
    """A control step's substeps in one call (``Dynamics.run_substeps``): before each,
    :func:`drive`, then chipmunk's step (``step`` is
    :data:`sim.world.substeps.SPACE_STEP`, ``space`` the world's ``cpSpace``)."""
    for k in range(substeps):
        substep[0] = k
        drive(bodies, figures, u, track, moving, tally)
        space_step(np.uintp(step), np.uintp(space), h)
