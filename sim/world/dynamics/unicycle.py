"""The differential-drive box (:data:`controllers.dynamics.UNICYCLE`): it moves only along
its heading, its wheels saturate, and the controller drives its projected point.

Before every substep the hook reads the bodies once, then one compiled pass (:func:`drive`)
writes into the actuation records what the world then hands pymunk in one transfer:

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
from numba.extending import register_jitable
from numpy.typing import NDArray

from controllers.dynamics import UNICYCLE, projected_point, projected_wrench
from controllers.kernels.cache import cached_njit
from sim.world.dynamics.base import Actuation, Bodies, Dynamics, Fleet, State, SubstepHook
from sim.world.records import read_state

__all__ = ["Unicycle"]

_C = NDArray[np.complex128]
_F = NDArray[np.float64]


class Unicycle(Dynamics):
    """Differential-drive boxes; ``limits`` holds the per-agent figures of the
    ``dynamics:`` block (``sim.scenario.dynamics.limits``)."""

    model = UNICYCLE
    torques = True
    velocities = True

    def __init__(self, fleet: Fleet, limits: Mapping[str, _F] | None = None) -> None:
        super().__init__(fleet, limits)
        lim = self.limits
        self.d = lim["projection"]
        # One row per figure, in drive()'s order: one argument for all of them.
        self._figures = np.array([fleet.masses, fleet.moments, self.d, lim["wheel_radius"],
                                  lim["wheel_base"], lim["max_wheel_speed"], lim["max_speed"],
                                  lim["max_angular_speed"], lim["max_force"],
                                  lim["max_torque"]], float)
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
        return projected_point(state.p, np.exp(1j * state.phi), state.v, state.omega, self.d)

    def _drive(self, h: float, bodies: Bodies, out: Actuation) -> None:
        drive(bodies.records(), bodies.rows, bodies.layout, out.records, out.columns,
              self._figures, self.u, self._moving, self._tally)

    def summary(self) -> dict[str, Any]:
        substeps, saturated, agent_substeps, slip, wheel = self._tally
        return {"wheel_saturated": {"substeps": int(saturated),
                                    "agent_substeps": int(agent_substeps),
                                    "fraction": saturated / max(substeps, 1.0)},
                "max_wheel_speed_reached": float(wheel),
                "max_lateral_slip": float(slip)}


_wrench = register_jitable(projected_wrench)


@cached_njit
def drive(records: _F, rows: NDArray[np.int64], layout: NDArray[np.int64], out: _F,
          columns: NDArray[np.int64], figures: _F, u: _C, moving: _C, tally: _F) -> None:
    """One substep's pass over every agent (module docstring, steps 1-3).

    Reads the state from the flat batch ``records`` (``layout``: stride, then the columns
    of position, angle, velocity, angular velocity) and writes the velocities, angular
    velocities, world-frame forces and torques into the rows ``rows`` of ``out``
    (``columns``: force, torque, velocity; the angular velocity follows the velocity).
    ``figures`` holds, one row each, the masses, moments, projections, wheel radii, wheel
    bases and the limits on wheel speed, speed, angular speed, force and torque. ``moving``
    is rewritten with the headings (unread on the first pass, before the bodies moved under
    the model); ``tally`` gains one substep, the substep if a wheel was scaled, the count of
    agents whose wheels were, and keeps the largest lateral slip (m/s) and the fastest
    wheel (rad/s).
    """
    _, phi, v, omega = read_state(records, layout[0], rows, layout[1], layout[2], layout[3],
                                  layout[4])
    m, inertia, d, r, base = figures[0], figures[1], figures[2], figures[3], figures[4]
    max_wheel, max_speed, max_omega = figures[5], figures[6], figures[7]
    max_force, max_torque = figures[8], figures[9]
    n = len(phi)
    heading = np.exp(1j * phi)
    first = tally[0] == 0.0
    forward, w = np.empty(n), np.empty(n)
    slip, over, fastest = tally[3], 0, tally[4]
    for k in range(n):
        along = (heading[k] if first else moving[k]).conjugate() * v[k]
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
    force, torque = _wrench(u, heading, forward, w, m, inertia, d)
    force = np.minimum(np.maximum(force, -max_force), max_force)
    torque = np.minimum(np.maximum(torque, -max_torque), max_torque)
    velocity, force = heading * forward, heading * force
    fx, tau, vel = columns[0], columns[1], columns[2]
    for k in range(n):
        row = rows[k]
        out[row, vel], out[row, vel + 1], out[row, vel + 2] = (velocity[k].real,
                                                               velocity[k].imag, w[k])
        out[row, fx], out[row, fx + 1], out[row, tau] = force[k].real, force[k].imag, torque[k]
        moving[k] = heading[k]
    tally[0] += 1.0
    if over:
        tally[1] += 1.0
        tally[2] += over
    tally[3], tally[4] = slip, fastest
