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

Decentralized (default): each agent solves ``min |u_i - u_nom_i|^2`` over its own rows,
taking half of each agent-pair constraint (``n . u_i >= b / 2``, ``-n . u_j >= b / 2``: the
two halves sum to the pairwise constraint, Wang, Ames and Egerstedt's split for equal
acceleration limits) and the whole of each obstacle constraint. Centralized: one QP over
the agents of each connected group of constrained pairs (the QP separates across groups),
with the whole pairwise constraints. An optional limit ``|u| <= u_max`` is the inscribed
regular polygon with ``u_max_sides`` sides, a hard constraint; infeasible QPs get the
least-violation solution of :mod:`controllers.qp` and are counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib.util import find_spec
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controllers.braking import brake_bound, entry_speed, least_closing, stopping_distance
from controllers.composite import CompositeController, Diagnostics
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
from controllers.qp import satisfied, solve_dense, solve_planar

__all__ = ["BarrierRows", "CbfController", "CbfDetail", "CbfOptions", "Filtered", "PairRows",
           "Rows", "barrier_rows", "binding", "entry_speed_limit", "filter_centralized",
           "filter_decentralized", "full_brake", "speed_polygon", "speed_rows", "split_pairs"]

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
class Rows:
    """Constraints ``a . u_owner >= b`` (``a`` complex, ``a . u = Re(conj(a) u)``)."""

    owner: NDArray[np.int64]
    a: NDArray[np.complex128]
    b: NDArray[np.float64]
    soft: NDArray[np.bool_]

    @staticmethod
    def concat(*parts: Rows) -> Rows:
        return Rows(*(np.concatenate([getattr(r, f) for r in parts])
                      for f in ("owner", "a", "b", "soft")))


@dataclass(frozen=True)
class PairRows:
    """Pairwise constraints ``n . (u_i - u_j) >= b`` and obstacle rows ``n . u_oi >= ob``
    (``ok``: the obstacle of each)."""

    i: NDArray[np.int64]
    j: NDArray[np.int64]
    n: NDArray[np.complex128]
    b: NDArray[np.float64]
    obstacles: Rows
    ok: NDArray[np.int64]


@dataclass(frozen=True)
class BarrierRows:
    """The barrier's row of each pair at one step and what the input applied gave it: agent
    pairs ``(i, j)`` with ``b`` and ``w = n . (u_i - u_j)``, agents against obstacles ``(oi,
    ok)`` with ``ob`` and ``ow = n . u_oi`` (m/s^2; met where ``w >= b``). A pair with a
    leader is here with its whole row, the leader's input in ``w``."""

    i: NDArray[np.int64]
    j: NDArray[np.int64]
    b: NDArray[np.float64]
    w: NDArray[np.float64]
    oi: NDArray[np.int64]
    ok: NDArray[np.int64]
    ob: NDArray[np.float64]
    ow: NDArray[np.float64]

    @staticmethod
    def achieved(rows: PairRows, u: NDArray[np.complex128]) -> BarrierRows:
        """``rows`` with what ``u`` gives each."""
        du, o = u[rows.i] - u[rows.j], rows.obstacles
        uo = u[o.owner]
        return BarrierRows(rows.i, rows.j, rows.b, rows.n.real * du.real + rows.n.imag * du.imag,
                           o.owner, rows.ok, o.b, o.a.real * uo.real + o.a.imag * uo.imag)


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
    rows : BarrierRows
        Each pair's barrier row and what the input applied gave it.
    """

    u_nom: NDArray[np.complex128]
    slack: NDArray[np.float64]
    infeasible: NDArray[np.bool_]
    nominal: Diagnostics
    rows: BarrierRows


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
    b = -k1 * (n.real * dv.real + n.imag * dv.imag) - k0 * (near.sd[sel] - r_safe)
    osel = near.osd < radius
    oi, on = near.oi[osel], near.on[osel]
    vo = obs.v[oi]
    ob = -k1 * (on.real * vo.real + on.imag * vo.imag) - k0 * (near.osd[osel] - r_safe_obstacle)
    return PairRows(near.i[sel], near.j[sel], n, b,
                    Rows(oi, on, ob, np.ones(len(oi), bool)), near.ok[osel])


def split_pairs(pairs: PairRows) -> Rows:
    """Each agent's half of each pairwise constraint: ``n . u_i >= b/2``, ``-n . u_j >= b/2``."""
    half = 0.5 * pairs.b
    return Rows(np.concatenate([pairs.i, pairs.j]), np.concatenate([pairs.n, -pairs.n]),
                np.concatenate([half, half]), np.ones(2 * len(half), bool))


def speed_polygon(n: int, u_max: float, sides: int) -> Rows:
    """``|u| <= u_max`` as the inscribed regular polygon: hard rows ``-e_k . u >= -c``."""
    k = np.arange(sides)
    e = np.exp(1j * (2 * np.pi * (k + 0.5) / sides))  # edge normals; a vertex at angle 0
    c = u_max * math.cos(math.pi / sides)
    return Rows(np.repeat(np.arange(n, dtype=np.int64), sides), np.tile(-e, n),
                np.full(n * sides, -c), np.zeros(n * sides, bool))


def speed_rows(v: NDArray[np.complex128], dt: float, v_max: float, sides: int,
               agents: NDArray[np.int64], u_max: float | None = None) -> Rows:
    """``|v + dt u| <= v_max`` for ``agents`` as the inscribed polygon, hard rows
    ``-e_k . u >= min((e_k . v - c) / dt, 0)``, ``c = v_max cos(pi / sides)``: an agent
    already faster than the polygon along ``e_k`` may not speed up along it, so ``u = 0``
    always satisfies them (as hard rows must) and they never trade against the barrier.
    With ``u_max``, each row also carries :func:`speed_polygon`'s, which has the same
    normal: the tighter of the two, one row per side instead of two."""
    k = np.arange(sides)
    e = np.exp(1j * (2 * np.pi * (k + 0.5) / sides))
    va = v[agents]
    ev = e[None, :].real * va[:, None].real + e[None, :].imag * va[:, None].imag
    c = v_max * math.cos(math.pi / sides)
    b = np.minimum((ev - c) / dt, 0.0)
    if u_max is not None:
        b = np.maximum(b, -u_max * math.cos(math.pi / sides))
    return Rows(np.repeat(agents, sides), np.tile(-e, len(agents)), b.ravel(),
                np.zeros(len(agents) * sides, bool))


def full_brake(v: NDArray[np.complex128], brake: float, dt: float) -> NDArray[np.complex128]:
    """The maximal-braking input: against the velocity, at ``brake`` (m/s^2) or just
    enough to stop within the step."""
    speed = np.abs(v)
    scale = np.minimum(brake, speed / dt) / np.maximum(speed, 1e-300)
    return np.asarray(-v * scale)


def _padded(rows: Rows, agents: NDArray[np.int64]
            ) -> tuple[NDArray[np.complex128], NDArray[np.float64], NDArray[np.bool_]]:
    """The rows of ``agents`` (sorted ids) as (K, m) arrays, padded with ``b = -inf``."""
    mine = np.flatnonzero(np.isin(rows.owner, agents))
    order = mine[np.argsort(rows.owner[mine], kind="stable")]
    owner = rows.owner[order]
    slot = np.searchsorted(agents, owner)
    count = np.bincount(slot, minlength=len(agents))
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    col = np.arange(len(order)) - start[slot]
    m = int(count.max(initial=0))
    a = np.zeros((len(agents), m), complex)
    b = np.full((len(agents), m), -np.inf)
    soft = np.ones((len(agents), m), bool)
    a[slot, col], b[slot, col], soft[slot, col] = rows.a[order], rows.b[order], rows.soft[order]
    return a, b, soft


@dataclass(frozen=True)
class Filtered:
    """Result of a filter: ``u``, ``slack`` and ``infeasible`` (not solved as posed) per
    agent, QPs solved, QPs not solved as posed (agent QPs, or group QPs when centralized),
    and those by status (``"infeasible"``, or a DAQP failure such as ``"cycling"``:
    :data:`~controllers.qp.DAQP_STATUS`; the ones solved as posed are not listed)."""

    u: NDArray[np.complex128]
    slack: NDArray[np.float64]
    infeasible: NDArray[np.bool_]
    solved: int
    failed: int
    statuses: dict[str, int] = field(default_factory=dict)


def filter_decentralized(u_nom: NDArray[np.complex128], rows: Rows) -> Filtered:
    """Each agent's QP over its own rows; agents none of whose rows u_nom violates keep it."""
    n = len(u_nom)
    u, slack, infeasible = u_nom.copy(), np.zeros(n), np.zeros(n, bool)
    bad = ~satisfied(rows.a, rows.b, u_nom[rows.owner])
    agents = np.unique(rows.owner[bad])
    if len(agents):
        a, b, soft = _padded(rows, agents)
        sol = solve_planar(u_nom[agents], a, b, soft)
        u[agents], slack[agents], infeasible[agents] = sol.u, sol.slack, sol.infeasible
    failed = int(infeasible.sum())  # the planar QPs are exact: only infeasibility fails them
    return Filtered(u, slack, infeasible, len(agents), failed,
                    {"infeasible": failed} if failed else {})


def filter_centralized(u_nom: NDArray[np.complex128], pairs: PairRows, own: Rows) -> Filtered:
    """One QP per connected group of agents linked by pair rows, with whole pair rows.

    ``own`` holds the single-agent rows (obstacles, the acceleration limit). Groups whose
    rows u_nom satisfies keep it; a lone agent's QP is planar and solved exactly.
    """
    from scipy.sparse import coo_matrix  # imported here: `rectform validate` starts faster
    from scipy.sparse.csgraph import connected_components

    n = len(u_nom)
    bad_pair = ~satisfied(pairs.n, pairs.b, u_nom[pairs.i] - u_nom[pairs.j])
    bad_own = ~satisfied(own.a, own.b, u_nom[own.owner])
    graph = coo_matrix((np.ones(len(pairs.i)), (pairs.i, pairs.j)), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    groups = np.unique(np.concatenate([label[pairs.i[bad_pair]], label[own.owner[bad_own]]]))
    size = np.bincount(label, minlength=n)
    lone = np.flatnonzero(np.isin(label, groups[size[groups] == 1]))
    alone = filter_decentralized(u_nom, _subset(own, lone))
    u, slack, infeasible = alone.u, alone.slack, alone.infeasible
    failed, statuses = alone.failed, dict(alone.statuses)
    for g in groups[size[groups] > 1]:
        members = np.flatnonzero(label == g)
        x, s, status = _group_qp(u_nom, pairs, own, members)
        u[members], slack[members], infeasible[members] = x, s, status != "optimal"
        if status != "optimal":
            failed += 1
            statuses[status] = statuses.get(status, 0) + 1
    return Filtered(u, slack, infeasible, len(groups), failed, statuses)


def _subset(rows: Rows, agents: NDArray[np.int64]) -> Rows:
    keep = np.isin(rows.owner, agents)
    return Rows(rows.owner[keep], rows.a[keep], rows.b[keep], rows.soft[keep])


def _group_qp(u_nom: NDArray[np.complex128], pairs: PairRows, own: Rows,
              members: NDArray[np.int64]) -> tuple[NDArray[np.complex128], float, str]:
    """The dense QP of one group: variables ``x, y`` of each member, in member order."""
    col = np.full(len(u_nom), -1)
    col[members] = np.arange(len(members))
    pk = np.flatnonzero(col[pairs.i] >= 0)
    ok = np.flatnonzero(col[own.owner] >= 0)
    A = np.zeros((len(pk) + len(ok), 2 * len(members)))
    r = np.arange(len(pk))
    ci, cj, nv = 2 * col[pairs.i[pk]], 2 * col[pairs.j[pk]], pairs.n[pk]
    A[r, ci], A[r, ci + 1], A[r, cj], A[r, cj + 1] = nv.real, nv.imag, -nv.real, -nv.imag
    r = len(pk) + np.arange(len(ok))
    co, av = 2 * col[own.owner[ok]], own.a[ok]
    A[r, co], A[r, co + 1] = av.real, av.imag
    b = np.concatenate([pairs.b[pk], own.b[ok]])
    soft = np.concatenate([np.ones(len(pk), bool), own.soft[ok]])
    un = u_nom[members]
    x, s, status = solve_dense(np.column_stack([un.real, un.imag]).ravel(), A, b, soft)
    return x[0::2] + 1j * x[1::2], s, status


def binding(a: NDArray[np.complex128], b: NDArray[np.float64], x: NDArray[np.complex128]
            ) -> int:
    """Rows ``a . x >= b`` binding (within 1e-9, relative) or violated."""
    scale = 1.0 + np.abs(b) + np.abs(a) * np.abs(x)
    return int(np.count_nonzero((a.real * x.real + a.imag * x.imag) - b <= 1e-9 * scale))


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
                         detail=CbfDetail(u_nom, f.slack, f.infeasible, diag,
                                          BarrierRows.achieved(every, u)))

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
        rate = n.real * dv.real + n.imag * dv.imag
        sides = np.where(li | lj, 1.0, 2.0)  # how many of the two brake
        b = least_closing(near.sd[sel][keep], rate, self.r_safe, sides * self.plan, obs.dt,
                          task.substeps, sides * self.brake)
        both = ~(li | lj)
        follower, leader = np.where(lj, i, j), np.where(lj, j, i)
        sign = np.where(lj, 1.0, -1.0)  # the follower's side of n . (u_i - u_j) >= b
        one = ~both
        nl = n[one] * sign[one]
        ul = u_nom[leader[one]]
        led = Rows(follower[one], nl, b[one] + (nl.real * ul.real + nl.imag * ul.imag),
                   np.ones(int(one.sum()), bool))
        osel = (near.osd < self.radius) & ~lead[near.oi]
        oi, on = near.oi[osel], near.on[osel]
        vo = obs.v[oi]
        ob = least_closing(near.osd[osel], on.real * vo.real + on.imag * vo.imag,
                           self.r_safe_obstacle, self.plan, obs.dt, task.substeps,
                           self.brake)
        obstacles = Rows(oi, on, ob, np.ones(len(oi), bool))
        o, followers = self.options, np.flatnonzero(~lead)
        limits = (_subset(self.limit, followers) if o.v_max is None else
                  speed_rows(obs.v, obs.dt, float(o.v_max), o.u_max_sides, followers, o.u_max))
        own = [obstacles, led, limits]
        ok = near.ok[osel]
        return (PairRows(i[both], j[both], n[both], b[both], obstacles, ok),
                Rows.concat(*own), PairRows(i, j, n, b, obstacles, ok))
