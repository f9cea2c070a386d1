"""A control-barrier-function safety filter on exact rectangles, around the formation law.

The nominal input is the formation law's ``u_f`` (eq. 4, leaders tracking their references:
:class:`~controllers.paper.NominalController`). For every agent pair and agent-obstacle pair
within the sensing radius, ``h = sd - r_safe`` with the signed distance ``sd`` and its
gradient ``n`` (docs/paper.md §2). The agents are double integrators, so ``h`` has relative
degree 2; with ``psi_1 = dh/dt + a1 h`` and ``d psi_1 / dt + a2 psi_1 >= 0``::

    n . (u_i - u_j) >= -k1 n . (v_i - v_j) - k0 h,    k1 = a1 + a2,  k0 = a1 a2

(against an obstacle ``u_j = v_j = 0``). The exact second derivative of ``sd`` adds
``dv^T H dv`` with ``H = 0`` on an edge of the Minkowski difference and ``(I - n n^T) / sd``
at a vertex, positive semidefinite for separated boxes: dropping it only makes the
constraint stricter. Headings are held fixed (rotation is not controlled).

The rows go to one QP per agent (decentralized, the default: half of each pair row each)
or per connected group of agents (centralized: whole rows), :mod:`controllers.filtering`.
An optional limit ``|u| <= u_max`` is the inscribed regular polygon with ``u_max_sides``
sides, a hard constraint; infeasible QPs get the least-violation solution of
:mod:`controllers.qp` and are counted. ``barrier: braking`` swaps the barrier for
:mod:`controllers.braking`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib.util import find_spec
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controllers.braking import brake_bound, entry_speed, least_closing, stopping_distance
from controllers.composite import CompositeController, Diagnostics
from controllers.filtering import (
    BarrierRows,
    PairRows,
    Rows,
    binding,
    filter_centralized,
    filter_decentralized,
    speed_polygon,
    speed_rows,
    split_pairs,
    subset,
)
from controllers.paper import NominalController
from controllers.protocol import (
    Controller,
    EntryRule,
    Observation,
    Report,
    Task,
    parse_options,
    safety_counts,
)
from controllers.qp import dot

__all__ = ["CbfController", "CbfDetail", "CbfOptions", "barrier_rows", "entry_speed_limit",
           "full_brake"]

MODES = ("decentralized", "centralized")
BARRIERS = ("hocbf", "braking")


@dataclass(frozen=True)
class CbfOptions:
    """Options of the ``cbf`` controller (the scenario's ``controller.options``).

    Attributes
    ----------
    a1, a2 : float
        Rates (1/s) of the two class-K functions: ``k1 = a1 + a2``, ``k0 = a1 a2``. A pair
        that enters the sensing radius ``R`` closing at more than ``a1 (R - r_safe)`` starts
        outside the safe set of ``psi_1`` and is only pushed back into it.
    r_safe : float or None
        Smallest allowed agent-agent signed distance (m); None = the scenario's ``r_a``.
    r_safe_obstacle : float or None
        The same against obstacles; None = ``r_safe``.
    u_max : float or None
        Acceleration limit (m/s^2); None = none.
    u_max_sides : int
        Sides of the polygon inscribed in ``|u| = u_max`` that stands for the limit.
    mode : str
        ``"decentralized"`` or ``"centralized"`` (needs the ``daqp`` package).
    sensing_radius : float, "auto" or None
        Signed distance (m) below which a pair gets a barrier row (the ``R`` above); None =
        the scenario's ``R_a``. Its own parameter: the audit radius only decides what
        pymunk measures. ``"auto"`` (``barrier: braking`` with ``v_max``): the least radius
        at which a pair closing at ``2 v_max`` enters inside the safe set, plus one step's
        travel (:meth:`CbfController.sensing_radius`).
    barrier : str
        ``"hocbf"``: the second-order barrier on ``h = sd - r_safe`` (module docstring);
        ``"braking"``: the braking-distance barrier of :mod:`controllers.braking` (needs
        ``u_max``).
    v_max : float or None
        Speed limit (m/s): hard rows ``|v + dt u| <= v_max`` (the inscribed polygon of
        ``u_max_sides`` sides, :func:`speed_rows`); None = none.
    brake_share : float
        Under ``barrier: braking``, the share of its braking bound an agent budgets for
        each pair (0 < share <= 1): a pair's barrier plans with ``brake_share (a_i +
        a_j)``. At 1/2 (the default) either agent alone can stop a pair at its barrier's
        edge, so an agent squeezed between two neighbours leaves each pair to the agent
        beyond it; at 1 every agent must brake for every pair at once. The fallback
        brakes at the whole bound.
    """

    a1: float = 2.0
    a2: float = 2.0
    r_safe: float | None = None
    r_safe_obstacle: float | None = None
    u_max: float | None = None
    u_max_sides: int = 16
    mode: str = "decentralized"
    sensing_radius: float | str | None = None
    barrier: str = "hocbf"
    v_max: float | None = None
    brake_share: float = 0.5

    def __post_init__(self) -> None:
        def bad(name: str, allowed: str) -> ValueError:
            return ValueError(f"cbf option {name} = {getattr(self, name)!r}: {allowed}")

        for name in ("a1", "a2"):
            x = getattr(self, name)
            if not (isinstance(x, int | float) and math.isfinite(x) and x > 0):
                raise bad(name, "must be a number > 0 (1/s)")
        if self.barrier not in BARRIERS:
            raise bad("barrier", f"must be one of {', '.join(BARRIERS)}")
        x = self.sensing_radius
        if x == "auto":
            if self.barrier != "braking" or self.v_max is None:
                raise bad("sensing_radius", "'auto' needs barrier: braking and v_max")
        elif x is not None and not (isinstance(x, int | float) and not isinstance(x, bool)
                                    and math.isfinite(x) and x > 0):
            raise bad("sensing_radius", "must be a distance > 0 (m), 'auto' or null")
        if self.v_max is not None and not (isinstance(self.v_max, int | float)
                                           and math.isfinite(self.v_max) and self.v_max > 0):
            raise bad("v_max", "must be a speed > 0 (m/s) or null")
        for name in ("r_safe", "r_safe_obstacle"):
            x = getattr(self, name)
            if x is not None and not (isinstance(x, int | float) and math.isfinite(x)
                                      and x >= 0):
                raise bad(name, "must be a distance >= 0 (m) or null")
        if self.u_max is not None and not (isinstance(self.u_max, int | float)
                                           and math.isfinite(self.u_max) and self.u_max > 0):
            raise bad("u_max", "must be an acceleration > 0 (m/s^2) or null")
        x = self.brake_share
        if not (isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
                and 0 < x <= 1):
            raise bad("brake_share", "must be a number in (0, 1]")
        if not (isinstance(self.u_max_sides, int) and self.u_max_sides >= 3):
            raise bad("u_max_sides", "must be an integer >= 3")
        if self.mode not in MODES:
            raise bad("mode", f"must be one of {', '.join(MODES)}")
        if self.barrier == "braking" and self.u_max is None:
            raise bad("u_max", "barrier: braking needs an acceleration bound u_max > 0 "
                      "(m/s^2), the deceleration it plans with")


@dataclass(frozen=True)
class CbfDetail:
    """:attr:`Report.detail` of the ``cbf`` controller.

    Attributes
    ----------
    u_nom : ndarray of complex, (n,)
        The formation law's input before the filter.
    slack : ndarray of float, (n,)
        Relaxation of each agent's QP (centralized: of its group's QP); 0 where feasible.
    infeasible : ndarray of bool, (n,)
        Agents whose QP (or group QP) was infeasible.
    nominal : Diagnostics
        The formation law's diagnostics.
    pairs : PairRows
        Each pair's barrier row (with a leader: the whole row).
    u : ndarray of complex, (n,)
        The input applied.
    """

    u_nom: NDArray[np.complex128]
    slack: NDArray[np.float64]
    infeasible: NDArray[np.bool_]
    nominal: Diagnostics
    pairs: PairRows
    u: NDArray[np.complex128]

    def achieved_rows(self) -> BarrierRows:
        """Each pair's row with what :attr:`u` gave it (computed when asked: the failure
        causes ask at an event, not every step)."""
        return BarrierRows.achieved(self.pairs, self.u)


def entry_speed_limit(a1: float, radius: float, r_safe: float) -> float:
    """The largest closing speed at which a pair can enter the sensing radius inside the
    safe set of ``psi_1 = dh/dt + a1 h`` (module docstring).

    At entry ``h = radius - r_safe`` and ``dh/dt = -v``: ``psi_1 >= 0`` needs
    ``v <= a1 (radius - r_safe)``. A pair entering faster starts outside it; the filter
    then only drives ``psi_1`` back up at rate ``a2``, which does not keep ``h >= 0``.

    Parameters
    ----------
    a1 : float
        Rate of the first class-K function (1/s).
    radius, r_safe : float
        Sensing radius and smallest allowed signed distance (m).

    Returns
    -------
    float
        The speed (m/s).
    """
    return a1 * (radius - r_safe)


def barrier_rows(obs: Observation, r_safe: float, r_safe_obstacle: float, k1: float,
                 k0: float, radius: float) -> PairRows:
    """The second-order CBF constraints of every pair closer than ``radius`` (the sensing
    radius)."""
    near = obs.near
    sel = near.sd < radius
    n, dv = near.n[sel], obs.near_dv[sel]
    b = -k1 * dot(n, dv) - k0 * (near.sd[sel] - r_safe)
    osel = near.osd < radius
    oi, on = near.oi[osel], near.on[osel]
    vo = obs.v[oi]
    ob = -k1 * dot(on, vo) - k0 * (near.osd[osel] - r_safe_obstacle)
    return PairRows(near.i[sel], near.j[sel], n, b,
                    Rows(oi, on, ob, np.ones(len(oi), bool)), near.ok[osel])


def full_brake(v: NDArray[np.complex128], brake: float, dt: float) -> NDArray[np.complex128]:
    """The maximal-braking input: against the velocity, at ``brake`` (m/s^2) or just
    enough to stop within the step."""
    speed = np.abs(v)
    scale = np.minimum(brake, speed / dt) / np.maximum(speed, 1e-300)
    return np.asarray(-v * scale)


class CbfController(Controller):
    """The formation law's ``u_f`` through a CBF-QP safety filter (module docstring).

    Options: :class:`CbfOptions` as keyword arguments. Messages: those of the formation
    law (``p_tilde``, ``v_tilde``). :attr:`Report.counts`: ``qp_infeasible`` (agent QPs,
    or group QPs when centralized, without a feasible point), ``qp_<status>`` for a group
    QP DAQP failed on otherwise (``qp_cycling``, ``qp_iteration_limit``, ...:
    :data:`~controllers.qp.DAQP_STATUS`; present when it happened), ``qp_filtered`` (agents whose
    input the filter changed), ``qp_active`` (rows binding or violated at the solution:
    agents' halves of pair rows, whole pair rows when centralized), ``qp_solved`` (QPs
    that needed solving), ``avoid_violations`` and ``maint_violations``
    (:func:`~controllers.protocol.safety_counts`);
    :attr:`Report.maxima`: ``qp_slack`` (largest relaxation, m/s^2) and ``qp_correction``
    (largest ``|u - u_nom|``, m/s^2); :attr:`Report.detail`: :class:`CbfDetail`.
    """

    def __init__(self, *, engine: type[CompositeController] = CompositeController,
                 **options: Any) -> None:
        self.options = parse_options(CbfOptions, "cbf", options)
        if self.options.mode == "centralized" and find_spec("daqp") is None:
            raise ValueError("cbf option mode = 'centralized' needs the daqp package: "
                             "pip install 'rectform[qp]'")
        self.nominal = NominalController(engine=engine)  # engine: as PaperController's
        self.task: Task | None = None

    def _bounds(self, task: Task) -> tuple[float, float, float, float]:
        """``r_safe``, ``r_safe_obstacle`` and, under ``barrier: braking``, each agent's
        braking bound (:func:`~controllers.braking.brake_bound`) and the share of it the
        barrier plans with for each pair (``brake_share`` of it; both 0 otherwise)."""
        o = self.options
        r_safe = task.gains.r_a if o.r_safe is None else float(o.r_safe)
        r_obs = r_safe if o.r_safe_obstacle is None else float(o.r_safe_obstacle)
        brake = (brake_bound(o.u_max, o.u_max_sides, task.accel_limit)
                 if o.barrier == "braking" and o.u_max is not None else 0.0)
        return r_safe, r_obs, brake, o.brake_share * brake

    def _radius_needed(self, task: Task) -> float | None:
        """Under ``barrier: braking`` with ``v_max``: the least sensing radius at which a
        pair closing at ``2 v_max`` (an obstacle: ``v_max``) enters inside the safe set,
        one step's travel before it is first seen; None otherwise."""
        o = self.options
        if o.barrier != "braking" or o.v_max is None:
            return None
        r_safe, r_obs, _, plan = self._bounds(task)
        v, dt, m = float(o.v_max), task.dt, task.substeps
        pair = r_safe + float(stopping_distance(2 * v, 2 * plan, dt, m)) + 2 * v * dt
        return max(pair, r_obs + float(stopping_distance(v, plan, dt, m)) + v * dt)

    def sensing_radius(self, task: Task) -> float:
        o = self.options
        if o.sensing_radius == "auto":
            needed = self._radius_needed(task)
            assert needed is not None  # CbfOptions: auto needs braking and v_max
            return needed
        return float(task.gains.R_a if o.sensing_radius is None else o.sensing_radius)

    def reset(self, task: Task) -> None:
        o = self.options
        radius = self.sensing_radius(task)
        if radius > task.radius:
            raise ValueError(f"cbf option sensing_radius = {radius:g} m: the task observes "
                             f"pairs only below {task.radius:g} m (Task.report_radius)")
        r_safe, r_obs, brake, plan = self._bounds(task)
        for name, r in (("r_safe", r_safe), ("r_safe_obstacle", r_obs)):
            if not r < radius:
                raise ValueError(f"cbf option {name} = {r:g} must be below the sensing radius "
                                 f"{radius:g} m (option sensing_radius, default R_a)")
        needed = self._radius_needed(task)
        if needed is not None and radius < needed:
            raise ValueError(f"cbf option sensing_radius = {radius:g} m is too small for "
                             f"v_max = {o.v_max:g} m/s under barrier: braking (planning with "
                             f"{plan:g} m/s^2 each): a pair must be seen from {needed:.4g} m "
                             "on (or sensing_radius: auto)")
        self.radius, self.r_safe, self.r_safe_obstacle = radius, r_safe, r_obs
        self.brake, self.plan = brake, plan
        self.k1, self.k0 = o.a1 + o.a2, o.a1 * o.a2
        self.limit = (speed_polygon(task.n, o.u_max, o.u_max_sides) if o.u_max is not None
                      else Rows(np.zeros(0, np.int64), np.zeros(0, complex), np.zeros(0),
                                np.zeros(0, bool)))
        self.nominal.reset(task)
        self.task = task

    def entry_rule(self) -> EntryRule | None:
        """A pair entering the sensing radius faster than :func:`entry_speed_limit` (under
        ``barrier: braking``, :func:`~controllers.braking.entry_speed`) starts outside the
        barrier's safe set."""
        t = self.task
        if t is None:
            return None
        radius = self.radius
        if self.options.barrier == "braking":
            return EntryRule("entry_speed_above_cbf", radius,
                             entry_speed(radius - self.r_safe, 2 * self.plan, t.dt,
                                         t.substeps),
                             entry_speed(radius - self.r_safe_obstacle, self.plan, t.dt,
                                         t.substeps))
        a1 = self.options.a1
        return EntryRule("entry_speed_above_cbf", radius,
                         entry_speed_limit(a1, radius, self.r_safe),
                         entry_speed_limit(a1, radius, self.r_safe_obstacle))

    def broadcast(self) -> dict[str, NDArray[np.complex128]]:
        return self.nominal.broadcast()

    def step(self, obs: Observation) -> tuple[NDArray[np.complex128], Report]:
        task = self.task
        if task is None:
            raise RuntimeError("CbfController.reset(task) must come before step()")
        u_nom, diag = self.nominal.control(obs)
        braking = self.options.barrier == "braking"
        if braking:
            pairs, own, every = self._braking_rows(obs, u_nom, task)
        else:
            pairs = every = barrier_rows(obs, self.r_safe, self.r_safe_obstacle, self.k1,
                                         self.k0, self.radius)
            own = Rows.concat(pairs.obstacles, self.limit)
        if self.options.mode == "centralized":
            f = filter_centralized(u_nom, pairs, own)
            active = (binding(pairs.n, pairs.b, f.u[pairs.i] - f.u[pairs.j])
                      + binding(own.a, own.b, f.u[own.owner]))
        else:
            rows = Rows.concat(split_pairs(pairs), own)
            f = filter_decentralized(u_nom, rows)
            active = binding(rows.a, rows.b, f.u[rows.owner])
        u = f.u
        fallback: dict[str, int] = {}
        if braking:  # no point satisfies the rows: the stated fallback, maximal braking
            u = u.copy()
            stop = np.flatnonzero(f.infeasible)
            u[stop] = full_brake(obs.v[stop], self.brake, obs.dt)
            fallback = {"qp_braked": len(stop)}
        changed = u != u_nom
        # each status under its own name: a DAQP cycle is no proof of infeasibility
        failures = {f"qp_{k}": c for k, c in f.statuses.items() if k != "infeasible"}
        counts = {"qp_infeasible": f.statuses.get("infeasible", 0), **failures, **fallback,
                  "qp_filtered": int(changed.sum()),
                  "qp_active": active, "qp_solved": f.solved,
                  **safety_counts(obs.near, task.gains)}
        maxima = {"qp_slack": float(f.slack.max(initial=0.0)),
                  "qp_correction": float(np.abs(u - u_nom).max(initial=0.0))}
        return u, Report(active=changed, counts=counts, maxima=maxima,
                         detail=CbfDetail(u_nom, f.slack, f.infeasible, diag, every, u))

    def _braking_rows(self, obs: Observation, u_nom: NDArray[np.complex128], task: Task
                      ) -> tuple[PairRows, Rows, PairRows]:
        """The braking barrier's pair rows between followers, each follower's own rows:
        obstacles, a pair with a leader (which does not filter: the follower takes the whole
        row, the leader's nominal input on the right), ``u_max`` and ``v_max``; and every
        pair's row, those with a leader included."""
        near, lead = obs.near, task.law.is_leader
        sel = near.sd < self.radius
        i, j, n, dv = near.i[sel], near.j[sel], near.n[sel], obs.near_dv[sel]
        li, lj = lead[i], lead[j]
        keep = ~(li & lj)
        i, j, n, dv, li, lj = i[keep], j[keep], n[keep], dv[keep], li[keep], lj[keep]
        rate = dot(n, dv)
        sides = np.where(li | lj, 1.0, 2.0)  # how many of the two brake
        b = least_closing(near.sd[sel][keep], rate, self.r_safe, sides * self.plan, obs.dt,
                          task.substeps, sides * self.brake)
        both = ~(li | lj)
        follower, leader = np.where(lj, i, j), np.where(lj, j, i)
        sign = np.where(lj, 1.0, -1.0)  # the follower's side of n . (u_i - u_j) >= b
        one = ~both
        nl = n[one] * sign[one]
        ul = u_nom[leader[one]]
        led = Rows(follower[one], nl, b[one] + dot(nl, ul),
                   np.ones(int(one.sum()), bool))
        osel = (near.osd < self.radius) & ~lead[near.oi]
        oi, on = near.oi[osel], near.on[osel]
        vo = obs.v[oi]
        ob = least_closing(near.osd[osel], dot(on, vo),
                           self.r_safe_obstacle, self.plan, obs.dt, task.substeps,
                           self.brake)
        obstacles = Rows(oi, on, ob, np.ones(len(oi), bool))
        o, followers = self.options, np.flatnonzero(~lead)
        limits = (subset(self.limit, followers) if o.v_max is None else
                  speed_rows(obs.v, obs.dt, float(o.v_max), o.u_max_sides, followers, o.u_max))
        own = [obstacles, led, limits]
        ok = near.ok[osel]
        return (PairRows(i[both], j[both], n[both], b[both], obstacles, ok),
                Rows.concat(*own), PairRows(i, j, n, b, obstacles, ok))
