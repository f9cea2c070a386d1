"""Formation maneuvering law, eq. (4) (docs/paper.md §3), vectorized and per agent.

Per agent ``i`` (docs/paper.md §3, with the sign that makes the loop converge)::

    dv~_i = sum_{j in M_i} a_ij (v~_j - v~_i)
    dp~_i = sum_{j in N_i+} s_ij (p_i - p_j) - alpha p~_i
    u_if  = -(sum_{j in N_i+} conj(s_ij)) p~_i + sum_{j in N_i-} conj(s_ji) p~_j + v~_i - v_i

Agent ``i`` needs its own ``p, v, p~, v~``, the relative positions ``p_j - p_i`` of its
sensing in-neighbours, the ``v~_j`` of its communication neighbours and one message
``conj(s_ji) p~_j`` from each agent ``j`` that senses it (:class:`LocalAgent`).

Leader-follower mode (beyond the paper): ``leaders`` follow prescribed trajectories via
:func:`leader_tracking`; their rows of ``u_f``, ``dp~`` and ``dv~`` are 0, the caller holds
their ``v~`` at the reference velocity and their ``p~`` at 0. Leaders' own sensing rows are
ignored (their weights ``s`` are 0, so ``L_s`` has zero leader rows); followers converge to
``-L_ff^-1 L_fl p_l``, stable iff ``alpha (1 + alpha) > lambda_max(L_ff^H L_ff)``.

Pure numpy + scipy: no simulator imports.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controllers.graph import (
    GraphError,
    as_edges,
    explain_two_roots,
    segment_sum,
    unique_edges,
)
from controllers.laplacian import (
    alpha_from_sigma,
    check_formation,
    communication_laplacian,
    complex_weights,
    left_null_vector,
    sensing_laplacian,
    sparse_communication_laplacian,
    sparse_sensing_laplacian,
)
from controllers.spectrum import DENSE_MAX, Spectrum, SpectrumError, spectrum
from controllers.traversal import adjacency, reachable

__all__ = [
    "AUTO_ALPHA_FACTOR",
    "FormationLaw",
    "Heard",
    "LocalAgent",
    "formation_rates",
    "leader_tracking",
    "local_rates",
]

#: ``alpha="auto"`` is this multiple of the stability bound (docs/paper.md §3: 1.5-2x
#: converges well).
AUTO_ALPHA_FACTOR = 1.5


def _sorted_edges(edges: NDArray[np.int64], n: int) -> NDArray[np.int64]:
    """Permutation sorting edge rows lexicographically."""
    return np.argsort(edges[:, 0] * n + edges[:, 1], kind="stable")


def _readonly(x: NDArray) -> NDArray:
    x = np.ascontiguousarray(x)
    x.setflags(write=False)
    return x


def _undirected_closure(edges: NDArray[np.int64], n: int) -> NDArray[np.int64]:
    return unique_edges(np.concatenate([edges, edges[:, ::-1]]), n)


@dataclass(frozen=True, eq=False)
class FormationLaw:
    """Everything eq. (4) needs, validated (use :meth:`build`).

    Attributes
    ----------
    n : int
        Number of agents.
    beta : ndarray of complex, (n,)
        Desired formation (distinct points).
    sensing : ndarray of int64, (E, 2)
        Sensing rows ``(i, j)``: ``i`` senses ``j``; sorted lexicographically.
    s : ndarray of complex, (E,)
        Complex weights, ``sum_j s_ij (beta_j - beta_i) = 0`` per agent (0 on leader rows).
    comm : ndarray of int64, (C, 2)
        Communication rows ``(i, j)``: ``j`` in ``M_i``; sorted lexicographically.
    a : ndarray of float, (C,)
        Positive communication weights.
    alpha : float
        Gain of ``p~``; above :attr:`alpha_bound`.
    leaders : ndarray of int64
        Sorted leader ids; empty = leaderless.
    """

    n: int
    beta: NDArray[np.complex128]
    sensing: NDArray[np.int64]
    s: NDArray[np.complex128]
    comm: NDArray[np.int64]
    a: NDArray[np.float64]
    alpha: float
    leaders: NDArray[np.int64]

    # -- derived quantities ------------------------------------------------------------

    @cached_property
    def L_s(self) -> NDArray[np.complex128]:
        """Sensing Laplacian ``diag(sum_j s_ij) - [s_ij]``."""
        return _readonly(sensing_laplacian(self.n, self.sensing, self.s))

    @cached_property
    def L_c(self) -> NDArray[np.float64]:
        """Communication Laplacian ``diag(sum_j a_ij) - [a_ij]``."""
        return _readonly(communication_laplacian(self.n, self.comm, self.a))

    @property
    def dense(self) -> bool:
        """Up to :data:`~controllers.spectrum.DENSE_MAX` agents the checks and solves use the
        dense matrices (the reference), above it the sparse ones."""
        return self.n <= DENSE_MAX

    @cached_property
    def sparse_L_s(self) -> Any:
        """:attr:`L_s` as a scipy CSC matrix."""
        return sparse_sensing_laplacian(self.n, self.sensing, self.s)

    @cached_property
    def sparse_L_c(self) -> Any:
        """:attr:`L_c` as a scipy CSC matrix."""
        return sparse_communication_laplacian(self.n, self.comm, self.a)

    @cached_property
    def spectrum(self) -> Spectrum:
        """``sigma_3(L_s)`` (leaderless) or ``sigma_min(L_ff)`` (leader-follower) and the
        upper bound on ``sigma_max`` (:mod:`controllers.spectrum`)."""
        if self.leaders.size:
            return spectrum(self.L_ff if self.dense else self._sparse_ff())
        return spectrum(self.L_s if self.dense else self.sparse_L_s, self._kernel_basis())

    @cached_property
    def consensus_weights(self) -> NDArray[np.float64]:
        """``c`` with ``c^T L_c = 0``, ``c^T 1 = 1``: ``v~`` converges to ``c^T v~(0)``."""
        return _readonly(left_null_vector(self.L_c if self.dense else self.sparse_L_c))

    def _kernel_basis(self) -> NDArray[np.complex128]:
        return np.column_stack([np.ones(self.n), self.beta])

    def _sparse_ff(self) -> Any:
        f = self.followers
        return self.sparse_L_s[f][:, f].tocsc()

    @cached_property
    def is_leader(self) -> NDArray[np.bool_]:
        """Boolean mask of the leaders."""
        mask = np.zeros(self.n, bool)
        mask[self.leaders] = True
        return _readonly(mask)

    @cached_property
    def followers(self) -> NDArray[np.int64]:
        """Ids of the non-leaders (all agents when leaderless)."""
        return _readonly(np.flatnonzero(~self.is_leader))

    @cached_property
    def L_ff(self) -> NDArray[np.complex128]:
        """Follower rows and columns of ``L_s``."""
        f = self.followers
        return _readonly(self.L_s[np.ix_(f, f)])

    @cached_property
    def L_fl(self) -> NDArray[np.complex128]:
        """Follower rows, leader columns of ``L_s``."""
        return _readonly(self.L_s[np.ix_(self.followers, self.leaders)])

    @cached_property
    def alpha_bound(self) -> float:
        """Stability bound on alpha: of ``L_s`` (leaderless) or ``L_ff`` (leader-follower),
        from the upper bound on ``sigma_max`` (exact on the dense path)."""
        return alpha_from_sigma(self.spectrum.sigma_max)

    @cached_property
    def sum_conj_s(self) -> NDArray[np.complex128]:
        """``sum_{j in N_i+} conj(s_ij)`` per agent."""
        return _readonly(segment_sum(self.sensing[:, 0], self.s.conj(), self.n))

    def follower_formation(self, p_leaders: ArrayLike) -> NDArray[np.complex128]:
        """Followers' limit ``-L_ff^-1 L_fl p_l`` for stationary leaders at ``p_leaders``."""
        p_l = np.asarray(p_leaders, np.complex128).ravel()
        if self.dense:
            return np.asarray(np.linalg.solve(self.L_ff, -self.L_fl @ p_l), np.complex128)
        from scipy.sparse.linalg import splu

        L = self.sparse_L_s
        rhs = -(L[self.followers][:, self.leaders] @ p_l)
        return np.asarray(splu(self._sparse_ff(), permc_spec="COLAMD").solve(rhs),
                          np.complex128)

    # -- construction ------------------------------------------------------------------

    @classmethod
    def build(
        cls,
        beta: ArrayLike,
        sensing: ArrayLike,
        *,
        comm: ArrayLike | None = None,
        a: ArrayLike | None = None,
        alpha: float | Literal["auto"] = "auto",
        leaders: Sequence[int] | ArrayLike = (),
        rng: np.random.Generator | None = None,
        normalise: bool = True,
    ) -> FormationLaw:
        """Validate the inputs and build the law.

        Parameters
        ----------
        beta : array_like
            ``(n,)`` complex desired formation, distinct points.
        sensing : array_like
            ``(E, 2)`` sensing rows ``(i, j)`` (any order; stored sorted).
        comm, a : array_like, optional
            ``(C, 2)`` communication rows and ``(C,)`` positive weights. Default: the
            undirected closure of the sensing graph with ``a = 1``; ``a`` defaults to 1.
        alpha : float or "auto"
            Must exceed :attr:`alpha_bound`; ``"auto"`` = ``AUTO_ALPHA_FACTOR`` x bound
            (1.0 if the bound is 0).
        leaders : sequence of int
            Leader ids (at least 2) for leader-follower mode; empty = leaderless.
        rng : numpy.random.Generator, optional
            For the weights of agents with more than 2 in-neighbours
            (:func:`~controllers.laplacian.complex_weights`).
        normalise : bool
            Normalise each weight row to ``sum_j |s_ij| = 1``.

        Raises
        ------
        ValueError
            Shapes, ids out of range, self loops, duplicate edges, bad weights, alpha at
            or below the bound (the message prints the bound and the auto value).
        GraphError
            Coincident beta points, an agent with one in-neighbour, a sensing graph that
            is not 2-rooted or a kernel of ``L_s`` other than ``span{1, beta}``
            (leaderless), a singular ``L_ff`` (leader-follower), or a communication graph
            without velocity consensus.
        """
        beta = _as_beta(beta)
        n = beta.size
        sens = as_edges(n, sensing, "sensing")
        sens = sens[_sorted_edges(sens, n)]
        lead = _as_leaders(leaders, n)

        # weights: all rows (leaderless) or follower rows only (leaders' rows are ignored)
        s = np.zeros(len(sens), np.complex128)
        is_lead = np.isin(sens[:, 0], lead)
        s[~is_lead] = complex_weights(beta, sens[~is_lead], rng, normalise=normalise)
        com, aw = _communication(n, sens, comm, a)

        law = cls(
            n=n,
            beta=_readonly(beta.copy()),
            sensing=_readonly(sens),
            s=_readonly(s),
            comm=_readonly(com),
            a=_readonly(aw),
            alpha=float("nan"),
            leaders=_readonly(lead),
        )

        if lead.size == 0:
            found = check_formation(n, sens, law.L_s if law.dense else law.sparse_L_s, beta)
            object.__setattr__(law, "spectrum", found)  # the cached property, computed
            law.consensus_weights  # noqa: B018  raises unless velocity consensus
        else:
            _check_leader_follower(law)
        value = _checked_alpha(alpha, law.alpha_bound)
        object.__setattr__(law, "alpha", value)
        return law


def _as_beta(beta: ArrayLike) -> NDArray[np.complex128]:
    out = np.asarray(beta, np.complex128)
    if out.ndim != 1:
        raise ValueError(f"beta must be 1-D (one complex point per agent), got {out.shape}")
    if not np.all(np.isfinite(out)):
        raise ValueError("beta must be finite")
    if out.size < 2:
        raise ValueError(f"a formation needs at least 2 agents, got n = {out.size}")
    return out


def _as_leaders(leaders: Sequence[int] | ArrayLike, n: int) -> NDArray[np.int64]:
    """Sorted leader ids (empty = leaderless), at least 2 and at least one follower."""
    lead = np.asarray(leaders).ravel()
    if lead.size and not np.issubdtype(lead.dtype, np.integer):
        raise ValueError(f"leaders must be integer node ids, got {lead.tolist()}")
    lead = lead.astype(np.int64)
    if lead.size:
        if np.any((lead < 0) | (lead >= n)):
            raise ValueError(f"leaders {lead.tolist()} must be node ids in [0, {n})")
        if np.unique(lead).size != lead.size:
            raise ValueError(f"leaders {lead.tolist()} contain duplicates")
        if lead.size < 2:
            raise GraphError(
                "leader-follower mode needs at least 2 leaders (they fix scale, rotation "
                f"and translation); got {lead.tolist()}"
            )
        if lead.size >= n:
            raise ValueError("leader-follower mode needs at least one follower")
        lead = np.sort(lead)
    return lead


def _communication(n: int, sens: NDArray[np.int64], comm: ArrayLike | None,
                   a: ArrayLike | None) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Communication rows and weights, sorted (default: the sensing graph's undirected
    closure with a = 1)."""
    if comm is None:
        if a is not None:
            raise ValueError("a given without comm")
        com = _undirected_closure(sens, n)
        return com, np.ones(len(com))
    com = as_edges(n, comm, "communication")
    aw = np.ones(len(com)) if a is None else np.asarray(a, float).ravel()
    if aw.size != len(com):
        raise ValueError(f"{aw.size} communication weights for {len(com)} edges")
    bad = np.flatnonzero(~np.isfinite(aw) | (aw <= 0))
    if bad.size:
        raise ValueError(
            f"communication weight a[{bad[0]}] = {aw[bad[0]]} must be finite and > 0"
        )
    order = _sorted_edges(com, n)
    return com[order], aw[order]


def _checked_alpha(alpha: float | Literal["auto"], bound: float) -> float:
    """``alpha`` above the stability bound (docs/paper.md §3); "auto" = the factor x bound."""
    auto = AUTO_ALPHA_FACTOR * bound if bound > 0 else 1.0
    if isinstance(alpha, str):
        if alpha != "auto":
            raise ValueError(f"alpha must be a number or 'auto', got {alpha!r}")
        return auto
    value = float(alpha)
    if not np.isfinite(value) or value <= bound or value <= 0:
        raise ValueError(
            f"alpha = {value:g} must exceed the stability bound {bound:.6f} = "
            "(sqrt(1 + 4 lambda_max(L^H L)) - 1) / 2 (docs/paper.md §3); "
            "alpha='auto' gives "
            f"{auto:.6f}"
        )
    return value


def _check_leader_follower(law: FormationLaw) -> None:
    """L_ff nonsingular (``sigma_min`` above the threshold of
    :func:`~controllers.spectrum.kernel_threshold`) and every follower hears a leader
    (communication: then the follower block of ``L_c`` is nonsingular)."""
    n, lead = law.n, law.leaders
    try:
        spec = law.spectrum
    except SpectrumError as e:
        raise GraphError(f"sigma_min(L_ff) could not be resolved: {e}") from None
    if not spec.resolved:
        rows = law.sensing[~law.is_leader[law.sensing[:, 0]]]
        why = explain_two_roots(n, rows, roots=[int(x) for x in lead])
        cause = f"; {why}" if why else ""
        raise GraphError(
            f"L_ff (follower rows and columns of L_s) is singular to working precision "
            f"(sigma_min = {spec.sigma_low:.3g}, threshold max(n, 100) eps sigma_max = "
            f"{spec.threshold:.3g}): the leaders {{{', '.join(map(str, lead))}}} do not pin "
            f"the followers{cause}; use a denser or better-conditioned sensing graph"
        )
    # followers that no leader reaches through the communication graph (i hears j: j -> i)
    heard = reachable(adjacency(n, law.comm[:, 1], law.comm[:, 0]), lead.tolist(), -1)
    lost = np.flatnonzero(~heard)
    if lost.size:
        who = (
            f"follower {lost[0]} has"
            if lost.size == 1
            else f"followers {', '.join(map(str, lost))} have"
        )
        raise GraphError(
            f"{who} no communication path from a leader, so v~ never learns the reference "
            "velocity; add communication edges"
        )


# ---------------------------------------------------------------------------------------
# Vectorized law
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Heard:
    """What eq. (4) takes from the other agents at one step, one value per edge of the law.

    Attributes
    ----------
    sensed : ndarray of complex, (E,)
        ``p_j - p_i`` as agent i senses it, per sensing row ``(i, j)``.
    p_tilde : ndarray of complex, (E,)
        ``p~_i`` as agent j last heard it, per sensing row ``(i, j)`` (the message
        ``conj(s_ij) p~_i`` travels from i to j).
    v_tilde : ndarray of complex, (Ec,)
        ``v~_j`` as agent i last heard it, per communication row ``(i, j)``.
    """

    sensed: NDArray[np.complex128]
    p_tilde: NDArray[np.complex128]
    v_tilde: NDArray[np.complex128]


def formation_rates(
    law: FormationLaw,
    p: ArrayLike,
    v: ArrayLike,
    p_tilde: ArrayLike,
    v_tilde: ArrayLike,
    heard: Heard | None = None,
) -> tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.complex128]]:
    """Eq. (4) for all agents at once: ``(u_f, dp~/dt, dv~/dt)``, each complex ``(n,)``.

    Vectorized over the edge arrays (``np.bincount``). In leader-follower mode the leaders'
    rows are 0. ``heard`` is what each agent sensed and heard of the others; None takes it
    from ``p`` and the states themselves (exact sensing, instant messages: the same bits).
    """
    p, v, pt, vt = (np.asarray(x, np.complex128) for x in (p, v, p_tilde, v_tilde))
    n = law.n
    i, j = law.sensing[:, 0], law.sensing[:, 1]
    ci, cj = law.comm[:, 0], law.comm[:, 1]
    s = law.s
    if heard is None:
        rel, pt_heard, vt_heard = p[i] - p[j], pt[i], vt[cj]
    else:  # -(p_j - p_i) is p_i - p_j exactly
        rel, pt_heard, vt_heard = -heard.sensed, heard.p_tilde, heard.v_tilde
    dvt = segment_sum(ci, law.a * (vt_heard - vt[ci]), n)  # eq. (4), v~ consensus
    dpt = segment_sum(i, s * rel, n) - law.alpha * pt  # eq. (4), p~
    messages = segment_sum(j, s.conj() * pt_heard, n)  # sum_{k in N_j-} conj(s_kj) p~_k
    u = -law.sum_conj_s * pt + messages + vt - v  # eq. (4), u_if
    if law.leaders.size:
        u[law.leaders] = 0.0
        dpt[law.leaders] = 0.0
        dvt[law.leaders] = 0.0
    return u, dpt, dvt


# ---------------------------------------------------------------------------------------
# Per-agent law (distributedness)
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class LocalAgent:
    """Eq. (4) for one agent, from that agent's own data only.

    Attributes
    ----------
    i : int
        The agent's id.
    sensed : ndarray of int64
        ``N_i+``, the agents it senses.
    s : ndarray of complex
        ``s_ij`` for ``j`` in ``sensed``.
    heard : ndarray of int64
        ``M_i``, its communication neighbours.
    a : ndarray of float
        ``a_ij`` for ``j`` in ``heard``.
    alpha : float
        Gain of ``p~``.
    leader : bool
        A leader's rates are 0 (it is driven by :func:`leader_tracking`).
    """

    i: int
    sensed: NDArray[np.int64]
    s: NDArray[np.complex128]
    heard: NDArray[np.int64]
    a: NDArray[np.float64]
    alpha: float
    leader: bool = False

    @classmethod
    def from_law(cls, law: FormationLaw, i: int) -> LocalAgent:
        """Agent ``i``'s rows of the sensing and communication graphs."""
        rows = law.sensing[:, 0] == i
        crow = law.comm[:, 0] == i
        return cls(
            i=int(i),
            sensed=law.sensing[rows, 1].copy(),
            s=law.s[rows].copy(),
            heard=law.comm[crow, 1].copy(),
            a=law.a[crow].copy(),
            alpha=law.alpha,
            leader=bool(law.is_leader[i]),
        )

    def messages(self, p_tilde_i: complex) -> dict[int, complex]:
        """Outgoing messages ``{j: conj(s_ij) p~_i}`` to every agent ``j`` it senses."""
        return {
            int(j): complex(np.conj(w) * p_tilde_i)
            for j, w in zip(self.sensed, self.s, strict=True)
        }

    def rates(
        self,
        p_i: complex,
        v_i: complex,
        p_tilde_i: complex,
        v_tilde_i: complex,
        rel_pos: ArrayLike,
        v_tilde_heard: ArrayLike,
        inbox: Sequence[complex],
    ) -> tuple[complex, complex, complex]:
        """``(u_if, dp~_i, dv~_i)`` of eq. (4).

        Parameters
        ----------
        p_i, v_i, p_tilde_i, v_tilde_i : complex
            Own state (``p_i`` is unused: the law needs only relative positions).
        rel_pos : array_like
            ``p_j - p_i`` for ``j`` in :attr:`sensed` (same order).
        v_tilde_heard : array_like
            ``v~_j`` for ``j`` in :attr:`heard` (same order).
        inbox : sequence of complex
            Messages ``conj(s_ji) p~_j`` from every agent ``j`` that senses this one.
        """
        if self.leader:
            return 0j, 0j, 0j
        rel = np.asarray(rel_pos, np.complex128)
        vh = np.asarray(v_tilde_heard, np.complex128)
        dvt = complex(np.sum(self.a * (vh - v_tilde_i)))
        dpt = complex(-np.sum(self.s * rel) - self.alpha * p_tilde_i)
        u = complex(-np.sum(self.s.conj()) * p_tilde_i + sum(inbox) + v_tilde_i - v_i)
        return u, dpt, dvt


def local_rates(
    law: FormationLaw,
    p: ArrayLike,
    v: ArrayLike,
    p_tilde: ArrayLike,
    v_tilde: ArrayLike,
) -> tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.complex128]]:
    """Same output as :func:`formation_rates`, computed by looping over :class:`LocalAgent`.

    Each agent first sends its messages, then computes its rates from its own state, the
    relative positions of the agents it senses, the ``v~`` it hears and its inbox.
    """
    p, v, pt, vt = (np.asarray(x, np.complex128) for x in (p, v, p_tilde, v_tilde))
    agents = [LocalAgent.from_law(law, i) for i in range(law.n)]
    inbox: list[list[complex]] = [[] for _ in range(law.n)]
    for ag in agents:
        for j, msg in ag.messages(pt[ag.i]).items():
            inbox[j].append(msg)
    out = np.zeros((3, law.n), np.complex128)
    for ag in agents:
        i = ag.i
        out[:, i] = ag.rates(p[i], v[i], pt[i], vt[i], p[ag.sensed] - p[i], vt[ag.heard], inbox[i])
    return out[0], out[1], out[2]


def leader_tracking(
    p: ArrayLike,
    v: ArrayLike,
    p_ref: ArrayLike,
    v_ref: ArrayLike,
    a_ref: ArrayLike,
    kp: float,
    kd: float,
) -> NDArray[np.complex128]:
    """Leader acceleration ``a_ref + kp (p_ref - p) + kd (v_ref - v)`` (PD tracking)."""
    p, v, p_ref, v_ref, a_ref = (np.asarray(x, np.complex128) for x in (p, v, p_ref, v_ref, a_ref))
    return a_ref + kp * (p_ref - p) + kd * (v_ref - v)
