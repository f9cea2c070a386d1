"""ORCA (RVO2, van den Berg et al.) around the formation law, through the ``pyrvo`` package
(the optional extra ``orca``; docs/controllers.md, "ORCA").

Each box is its enclosing disc, radius ``sqrt(l^2 + w^2) / 2 + radius_margin``; static
obstacles go in as their rectangles' polygons. Every control step ORCA's positions and
velocities are overwritten from the measured state (its ``do_step`` integrates its own,
which would drift from pymunk's), the preferred velocity is the formation law's
``v + pref_gain u_f`` clipped to ``max_speed``, and ORCA's new velocity ``v*`` is tracked by
the acceleration that reaches it in one step, ``(v* - v) / dt``, clipped to the actuators'
bound (``u_max``, or ``Task.accel_limit``) and counted when clipped. ORCA's guarantee
assumes ``p+ = p + dt v*``; the hold gives ``p + dt v + c dt^2 u``, so force tracking voids it
(the acceleration-aware form is AVO, van den Berg et al. 2011).
"""

from __future__ import annotations

import copy
import importlib
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controllers.composite import CompositeController
from controllers.paper import NominalController
from controllers.protocol import (
    Controller,
    Inapplicable,
    Observation,
    Report,
    Task,
    parse_options,
    safety_counts,
)

__all__ = ["OrcaController", "OrcaDetail", "OrcaInapplicable", "OrcaOptions", "disc_radii"]


class OrcaInapplicable(Inapplicable):
    """Two agents' discs overlap at the start (``Task.p0``): ORCA has no collision-free
    velocity to give (``orca_inapplicable``); the scenario is refused, not run."""


@dataclass(frozen=True)
class OrcaOptions:
    """Options of the ``orca`` controller; the horizons and neighbour limits default to
    IR-SIM's ORCA behaviour (``irsim/lib/behavior/group_behavior_methods.py``)."""

    neighbor_dist: float = 15.0
    max_neighbors: int = 10
    time_horizon: float = 20.0
    time_horizon_obst: float = 10.0
    max_speed: float = 1.0
    radius_margin: float = 0.1
    pref_gain: float = 1.0
    u_max: float | None = None

    def __post_init__(self) -> None:
        for name in ("neighbor_dist", "time_horizon", "time_horizon_obst", "max_speed",
                     "pref_gain"):
            x = getattr(self, name)
            if not (isinstance(x, int | float) and not isinstance(x, bool)
                    and math.isfinite(x) and x > 0):
                raise ValueError(f"orca option {name} = {x!r}: must be a number > 0")
        x = self.radius_margin
        if not (isinstance(x, int | float) and math.isfinite(x) and x >= 0):
            raise ValueError(f"orca option radius_margin = {x!r}: must be a distance >= 0 (m)")
        if not (isinstance(self.max_neighbors, int) and not isinstance(self.max_neighbors, bool)
                and self.max_neighbors >= 1):
            raise ValueError(f"orca option max_neighbors = {self.max_neighbors!r}: must be an "
                             "integer >= 1")
        u = self.u_max
        if u is not None and not (isinstance(u, int | float) and math.isfinite(u) and u > 0):
            raise ValueError(f"orca option u_max = {u!r}: must be an acceleration > 0 "
                             "(m/s^2) or null")


@dataclass(frozen=True)
class OrcaDetail:
    """:attr:`Report.detail` of the ``orca`` controller: ORCA's velocities ``v_orca`` and
    the agents whose acceleration was ``clipped`` short of reaching them."""

    v_orca: NDArray[np.complex128]
    clipped: NDArray[np.bool_]


def disc_radii(lengths: NDArray[np.float64], widths: NDArray[np.float64],
               margin: float) -> NDArray[np.float64]:
    """Each box's enclosing disc, ``sqrt(l^2 + w^2) / 2``, plus ``margin``."""
    return np.asarray(0.5 * np.hypot(lengths, widths) + margin)


def _corners(c: complex, phi: float, length: float, w: float) -> list[list[float]]:
    """A rectangle's corners, counterclockwise (as RVO2 wants an obstacle's vertices)."""
    e = np.exp(1j * phi)
    pts = [c + e * complex(sx * length / 2, sy * w / 2)
           for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
    return [[p.real, p.imag] for p in pts]


class OrcaController(Controller):
    """The formation law's preferred velocities through ORCA (module docstring).

    Options: :class:`OrcaOptions` as keyword arguments. Messages: the formation law's.
    :attr:`Report.counts`: ``orca_clipped`` (agents whose velocity change needed more than
    the acceleration bound), ``orca_lines`` (ORCA half-planes in force), ``avoid_violations``
    and ``maint_violations``.
    """

    def __init__(self, *, engine: type[CompositeController] = CompositeController,
                 **options: Any) -> None:
        self.options = parse_options(OrcaOptions, "orca", options)
        self.nominal = NominalController(engine=engine)
        self.task: Task | None = None
        self.sim: Any = None

    def reset(self, task: Task) -> None:
        o = self.options
        self.radii = disc_radii(task.lengths, task.widths, o.radius_margin)
        self.bound = (o.u_max if o.u_max is not None else
                      task.accel_limit if task.accel_limit is not None else math.inf)
        self.sim = self._simulator(task)
        if task.p0 is not None:
            self._check_start(np.asarray(task.p0, complex))
        self.nominal.reset(task)
        self.task = task

    def _simulator(self, task: Task) -> Any:
        """RVO2's simulator for ``task``: the obstacles and one agent per box (their
        positions and velocities are written every step)."""
        o = self.options
        sim = importlib.import_module("pyrvo").RVOSimulator()
        sim.set_time_step(task.dt)
        sim.set_agent_defaults(o.neighbor_dist, o.max_neighbors, o.time_horizon,
                               o.time_horizon_obst, float(self.radii.max()), o.max_speed)
        ob = task.obstacles
        for k in range(len(ob.l)):
            sim.add_obstacle(_corners(complex(ob.c[k]), float(ob.phi[k]), float(ob.l[k]),
                                      float(ob.w[k])))
        sim.process_obstacles()
        for i in range(task.n):
            sim.add_agent([0.0, 0.0])
            sim.set_agent_radius(i, float(self.radii[i]))
        return sim

    def __deepcopy__(self, memo: dict[int, Any]) -> OrcaController:
        """A copy with a simulator of its own (RVO2's cannot be copied; every step writes
        its whole state, so a new one for the same task is the same)."""
        new = object.__new__(type(self))
        new.__dict__.update({k: copy.deepcopy(v, memo) for k, v in self.__dict__.items()
                             if k != "sim"})
        new.sim = None if new.task is None else new._simulator(new.task)
        return new

    def broadcast(self) -> dict[str, NDArray[np.complex128]]:
        return self.nominal.broadcast()

    def _check_start(self, p: NDArray[np.complex128]) -> None:
        gap = np.abs(p[:, None] - p[None, :]) - (self.radii[:, None] + self.radii[None, :])
        np.fill_diagonal(gap, np.inf)
        i, j = np.unravel_index(int(np.argmin(gap)), gap.shape)
        if gap[i, j] < 0:
            raise OrcaInapplicable(
                f"orca_inapplicable: the discs of agents {min(i, j)} and {max(i, j)} (radius "
                f"sqrt(l^2 + w^2) / 2 + radius_margin) overlap by {-gap[i, j]:.4g} m at the "
                "start; ORCA needs them apart")

    def velocities(self, p: NDArray[np.complex128], v: NDArray[np.complex128],
                   pref: NDArray[np.complex128]) -> NDArray[np.complex128]:
        """ORCA's new velocities from the state ``p, v`` (written over its own) and the
        preferred velocities."""
        sim = self.sim
        for i in range(len(p)):
            sim.set_agent_position(i, [p[i].real, p[i].imag])
            sim.set_agent_velocity(i, [v[i].real, v[i].imag])
            sim.set_agent_pref_velocity(i, [pref[i].real, pref[i].imag])
        sim.do_step()
        out = np.empty(len(p), complex)
        for i in range(len(p)):
            x = sim.get_agent_velocity(i)
            out[i] = complex(x.x, x.y)
        return out

    def step(self, obs: Observation) -> tuple[NDArray[np.complex128], Report]:
        task = self.task
        if task is None:
            raise RuntimeError("OrcaController.reset(task) must come before step()")
        u_f, _ = self.nominal.control(obs)
        o = self.options
        pref = obs.v + o.pref_gain * u_f
        speed = np.abs(pref)
        fast = speed > o.max_speed
        pref[fast] *= o.max_speed / speed[fast]
        v_new = self.velocities(obs.p, obs.v, pref)
        u = (v_new - obs.v) / obs.dt
        mag = np.abs(u)
        clipped = mag > self.bound
        u[clipped] *= self.bound / mag[clipped]
        lines = sum(self.sim.get_agent_num_orca_lines(i) for i in range(len(u)))
        counts = {"orca_clipped": int(clipped.sum()), "orca_lines": int(lines),
                  **safety_counts(obs.near, task.gains)}
        return u, Report(active=np.abs(v_new - pref) > 1e-12, counts=counts,
                         maxima={"orca_correction": float(np.abs(v_new - pref).max(initial=0.0))},
                         detail=OrcaDetail(v_new, clipped))
