"""The CBF filter's rows and the QPs that apply them (docs/controllers.md, "The CBF filter").

Rows are half-planes ``a . u_owner >= b`` on agents' inputs (``a`` complex,
``a . u = Re(conj(a) u)``): soft rows (the barriers), which the least-violation rule of
:mod:`controllers.qp` relaxes when no point meets them, and hard ones (the acceleration and
speed polygons), which always admit ``u = 0``. Decentralized: each agent solves
``min |u_i - u_nom_i|^2`` over its own rows, with half of each agent-pair row (``n . u_i >=
b / 2``, ``-n . u_j >= b / 2``: Wang, Ames and Egerstedt's split for equal acceleration
limits) and the whole of each obstacle row, exactly in numpy. Centralized: one QP per
connected group of agents linked by pair rows, with whole rows, by DAQP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from controllers.qp import dot, satisfied, solve_dense, solve_planar

__all__ = ["BarrierRows", "Filtered", "PairRows", "Rows", "binding", "filter_centralized",
           "filter_decentralized", "speed_polygon", "speed_rows", "split_pairs", "subset"]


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
        return BarrierRows(rows.i, rows.j, rows.b, dot(rows.n, du), o.owner, rows.ok, o.b,
                           dot(o.a, uo))


def split_pairs(pairs: PairRows) -> Rows:
    """Each agent's half of each pairwise constraint: ``n . u_i >= b/2``, ``-n . u_j >= b/2``."""
    half = 0.5 * pairs.b
    return Rows(np.concatenate([pairs.i, pairs.j]), np.concatenate([pairs.n, -pairs.n]),
                np.concatenate([half, half]), np.ones(2 * len(half), bool))


def _polygon(sides: int) -> tuple[NDArray[np.complex128], float]:
    """The edge normals ``e_k`` of the regular polygon of ``sides`` sides inscribed in the
    unit circle (a vertex at angle 0) and its inradius ``cos(pi / sides)``."""
    k = np.arange(sides)
    return np.exp(1j * (2 * np.pi * (k + 0.5) / sides)), math.cos(math.pi / sides)


def speed_polygon(n: int, u_max: float, sides: int) -> Rows:
    """``|u| <= u_max`` as the inscribed regular polygon: hard rows ``-e_k . u >= -c``."""
    e, inradius = _polygon(sides)
    return Rows(np.repeat(np.arange(n, dtype=np.int64), sides), np.tile(-e, n),
                np.full(n * sides, -u_max * inradius), np.zeros(n * sides, bool))


def speed_rows(v: NDArray[np.complex128], dt: float, v_max: float, sides: int,
               agents: NDArray[np.int64], u_max: float | None = None) -> Rows:
    """``|v + dt u| <= v_max`` for ``agents`` as the inscribed polygon, hard rows
    ``-e_k . u >= min((e_k . v - c) / dt, 0)``, ``c = v_max cos(pi / sides)``: an agent
    already faster than the polygon along ``e_k`` may not speed up along it, so ``u = 0``
    always satisfies them (as hard rows must) and they never trade against the barrier.
    With ``u_max``, each row also carries :func:`speed_polygon`'s, which has the same
    normal: the tighter of the two, one row per side instead of two."""
    e, inradius = _polygon(sides)
    va = v[agents]
    ev = dot(e[None, :], va[:, None])
    b = np.minimum((ev - v_max * inradius) / dt, 0.0)
    if u_max is not None:
        b = np.maximum(b, -u_max * inradius)
    return Rows(np.repeat(agents, sides), np.tile(-e, len(agents)), b.ravel(),
                np.zeros(len(agents) * sides, bool))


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
    alone = filter_decentralized(u_nom, subset(own, lone))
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


def subset(rows: Rows, agents: NDArray[np.int64]) -> Rows:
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
    return int(np.count_nonzero(dot(a, x) - b <= 1e-9 * scale))
