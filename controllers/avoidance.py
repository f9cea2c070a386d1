"""Collision avoidance, eq. (5), written in the signed rectangle distance (docs/paper.md §4).

The paper's potential uses centre distances and does not vanish at ``R_a``. rectform writes
it in ``d = sd_ij`` (docs/paper.md §2) and ``s = d**2``::

    Theta(d) = (R_a**2 - s)**1.4 / tan(mu1 (s - r_a**2))**0.7     for r_a < d < R_a
    G_i      = -sum_{d_ij < R_a} Theta'(d_ij) n_ij                 (agents and obstacles)
    u_ic     = (|u_if| + mu3) sgn(G_i)                              eq. (5)

``Theta`` is decreasing, infinite at ``r_a`` and ``Theta = Theta' = 0`` at ``R_a``; it needs
``0 < mu1 < pi / (2 (R_a**2 - r_a**2))`` so that ``tan`` stays inside ``(0, pi/2)``.
``tan`` is only ever evaluated inside ``(0, pi/2)``: every function masks first.

Note that the regions are tested on ``d``, never on ``s``: a penetrating pair has ``d < 0``,
and ``s = d**2`` alone would put it back inside the active band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from controllers.barrier import (
    BarrierNames,
    as_pairs,
    auto_mu,
    check_barrier,
    check_delta,
    pair_sum,
    scalar_or_array,
    stopping_bound,
    touched,
)
from controllers.switching import switched_term

__all__ = [
    "Repulsion",
    "avoidance_control",
    "cancellation",
    "check_mu1",
    "dtheta_dd",
    "mu1_auto",
    "mu3_bound",
    "pair_sum",
    "repulsion",
    "theta",
]

#: ``mu1_auto`` is this fraction of the upper bound ``pi / (2 (R_a**2 - r_a**2))``.
MU1_FRACTION = 0.9

_NAMES = BarrierNames(region="avoidance", inner="r_a", outer="R_a", mu="mu1")


def check_mu1(r_a: float, R_a: float, mu1: float) -> None:
    """Validate the avoidance region and ``mu1`` (docs/paper.md §4).

    Parameters
    ----------
    r_a, R_a : float
        Inner (collision) and outer (activation) radii of ``Psi^a``, in signed distance.
    mu1 : float
        Barrier constant of ``Theta``.

    Raises
    ------
    ValueError
        Unless ``0 < r_a < R_a`` and ``0 < mu1 < pi / (2 (R_a**2 - r_a**2))``; the message
        prints the allowed range.
    """
    check_barrier(r_a, R_a, mu1, _NAMES, MU1_FRACTION)


def mu1_auto(r_a: float, R_a: float) -> float:
    """Default ``mu1``: ``0.9 * pi / (2 (R_a**2 - r_a**2))`` (docs/paper.md §6:
    4.039191 for 0.1, 0.6).

    Parameters
    ----------
    r_a, R_a : float
        Radii of the avoidance region, ``0 < r_a < R_a``.

    Returns
    -------
    float
        A valid ``mu1`` (it passes :func:`check_mu1`).
    """
    return auto_mu(r_a, R_a, _NAMES, MU1_FRACTION)


def theta(d: ArrayLike, r_a: float, R_a: float, mu1: float) -> np.ndarray | float:
    """Avoidance potential ``Theta(d)`` of eq. (5), in signed distance (docs/paper.md §4).

    Parameters
    ----------
    d : array_like of float
        Signed distances ``sd_ij``.
    r_a, R_a : float
        Radii of the avoidance region ``Psi^a``.
    mu1 : float
        Barrier constant, ``0 < mu1 < pi / (2 (R_a**2 - r_a**2))``.

    Returns
    -------
    numpy.ndarray or float
        ``(R_a**2 - s)**1.4 / tan(mu1 (s - r_a**2))**0.7`` for ``r_a < d < R_a``,
        ``0`` for ``d >= R_a`` and ``inf`` for ``d <= r_a`` (NaN propagates). A float for
        scalar ``d``.
    """
    check_mu1(r_a, R_a, mu1)
    d = np.asarray(d, dtype=float)
    out = np.zeros(d.shape)
    s = d * d
    arg = mu1 * (s - r_a**2)
    # Pole: d <= r_a, or d a rounding error above r_a (tan argument not > 0).
    pole = (d <= r_a) | ((d < R_a) & (arg <= 0))
    inside = (d > r_a) & (d < R_a) & ~pole
    out[pole] = np.inf
    out[np.isnan(d)] = np.nan
    T = np.tan(arg[inside])  # arg in (0, pi/2) here
    out[inside] = (R_a**2 - s[inside]) ** 1.4 / T**0.7  # eq. (5), Theta_ij
    return scalar_or_array(out)


def dtheta_dd(
    d: ArrayLike, r_a: float, R_a: float, mu1: float, delta: float = 1e-3
) -> np.ndarray | float:
    """Derivative ``dTheta/dd = 2 d dTheta/ds``, clamped away from the pole (docs/paper.md §4).

    ``dTheta/ds = -1.4 (R_a**2-s)**0.4 T**-0.7 - 0.7 (R_a**2-s)**1.4 T**-1.7 mu1 (1+T**2)``
    with ``T = tan(mu1 (s - r_a**2))``.

    Parameters
    ----------
    d : array_like of float
        Signed distances.
    r_a, R_a, mu1 : float
        As in :func:`theta`.
    delta : float, default 1e-3
        ``d`` is clamped to ``[r_a + delta, R_a)``, so the result is finite (and negative)
        at and below ``r_a`` (violations keep pushing). ``0 < delta < R_a - r_a``.

    Returns
    -------
    numpy.ndarray or float
        ``Theta'(d) < 0`` for ``d < R_a``, ``0`` for ``d >= R_a`` (NaN propagates).
        A float for scalar ``d``.
    """
    check_mu1(r_a, R_a, mu1)
    check_delta(delta, r_a, R_a, _NAMES)
    d = np.asarray(d, dtype=float)
    out = np.zeros(d.shape)
    out[np.isnan(d)] = np.nan
    on = d < R_a
    dc = np.maximum(d[on], r_a + delta)  # clamp to [r_a + delta, R_a)
    s = dc * dc
    v = R_a**2 - s
    T = np.tan(mu1 * (s - r_a**2))  # argument in (0, pi/2): dc >= r_a + delta > r_a
    dth_ds = -1.4 * v**0.4 * T**-0.7 - 0.7 * v**1.4 * T**-1.7 * mu1 * (1 + T**2)
    out[on] = 2 * dc * dth_ds  # eq. (5), dTheta_ij/dd
    return scalar_or_array(out)


def mu3_bound(v_n: ArrayLike, r_a: float, R_a: float) -> np.ndarray | float:
    """Smallest ``mu3`` that stops a head-on pair with closing speed ``v_n`` (docs/paper.md §4).

    With ``eps = 0`` each agent of a head-on pair inside ``Psi^a`` is pushed apart with at
    least ``mu3`` along ``n`` (``u_ic`` cancels ``u_if``), so the relative deceleration is
    ``2 mu3`` and the pair stops within ``v_n**2 / (4 mu3)`` of entering at ``R_a``.
    Collision-free needs ``mu3 > v_n**2 / (4 (R_a - r_a))``. Nothing is guaranteed when
    several neighbours make ``G_i`` cancel, or inside a boundary layer ``eps > 0``.

    Parameters
    ----------
    v_n : array_like of float
        Closing speed(s) at entry into ``Psi^a`` (relative speed along ``n``).
    r_a, R_a : float
        Radii of the avoidance region.

    Returns
    -------
    numpy.ndarray or float
        ``v_n**2 / (4 (R_a - r_a))``.
    """
    return stopping_bound(v_n, r_a, R_a, _NAMES)


@dataclass(frozen=True)
class Repulsion:
    """Result of :func:`repulsion`.

    Attributes
    ----------
    G : numpy.ndarray of complex, shape (n,)
        ``G_i`` of eq. (5) (points away from the neighbours in ``Psi^a``).
    active : numpy.ndarray of bool, shape (n,)
        Agent has some agent or obstacle pair with ``d < R_a``.
    pair_active : numpy.ndarray of bool, shape (P,)
        Agent pair with ``d < R_a``.
    obstacle_active : numpy.ndarray of bool, shape (K,)
        Agent-obstacle pair with ``d < R_a``.
    violations : int
        Agent pairs with ``d <= r_a``.
    obstacle_violations : int
        Agent-obstacle pairs with ``d <= r_a``.
    """

    G: np.ndarray
    active: np.ndarray
    pair_active: np.ndarray
    obstacle_active: np.ndarray
    violations: int
    obstacle_violations: int


def repulsion(
    n: int,
    i: ArrayLike,
    j: ArrayLike,
    d: ArrayLike,
    nij: ArrayLike,
    r_a: float,
    R_a: float,
    mu1: float,
    delta: float = 1e-3,
    obs_i: ArrayLike | None = None,
    obs_d: ArrayLike | None = None,
    obs_n: ArrayLike | None = None,
) -> Repulsion:
    """Avoidance direction ``G_i = -sum_{d_ij < R_a} Theta'(d_ij) n_ij`` of eq. (5).

    Vectorized over pairs (``np.bincount``); both ends of an agent pair get their share
    (``d sd / d p_j = -n_ij``). Pairs at ``d <= r_a`` are violations: they are counted and
    keep pushing along ``n`` with ``Theta'(r_a + delta)``.

    Parameters
    ----------
    n : int
        Number of agents.
    i, j : array_like of int, shape (P,)
        Agent pairs (each unordered pair once).
    d : array_like of float, shape (P,)
        Signed distances ``sd_ij``.
    nij : array_like of complex, shape (P,)
        Unit gradients ``d sd_ij / d p_i``.
    r_a, R_a, mu1, delta : float
        As in :func:`dtheta_dd`.
    obs_i : array_like of int, shape (K,), optional
        Agent index of each agent-obstacle pair.
    obs_d : array_like of float, shape (K,), optional
        Signed agent-obstacle distances.
    obs_n : array_like of complex, shape (K,), optional
        Unit gradients of ``obs_d`` w.r.t. the agent's position.

    Returns
    -------
    Repulsion
        ``G``, activity masks and violation counts.
    """
    i, j, d, nij = as_pairs(n, i, j, d, nij, "repulsion")
    if obs_i is None:
        obs_i, obs_d, obs_n = [], [], []
    elif obs_d is None or obs_n is None:
        raise ValueError("repulsion: obs_i, obs_d and obs_n must be given together")
    oi, _, od, on = as_pairs(n, obs_i, None, obs_d, obs_n, "repulsion (obstacles)")

    pair_active = d < R_a
    obstacle_active = od < R_a
    # eq. (5): G_i = -sum Theta'(d_ij) dd_ij/dp_i; Theta' = 0 beyond R_a
    w = -dtheta_dd(d, r_a, R_a, mu1, delta) * nij
    wo = -dtheta_dd(od, r_a, R_a, mu1, delta) * on
    G = pair_sum(n, i, j, w) + pair_sum(n, oi, None, wo)
    active = (
        touched(n, i, pair_active) | touched(n, j, pair_active) | touched(n, oi, obstacle_active)
    )
    return Repulsion(
        G=G,
        active=active,
        pair_active=pair_active,
        obstacle_active=obstacle_active,
        violations=int(np.count_nonzero(d <= r_a)),
        obstacle_violations=int(np.count_nonzero(od <= r_a)),
    )


def avoidance_control(u_f: ArrayLike, G: ArrayLike, mu3: float, eps: float = 0.0) -> np.ndarray:
    """Avoidance acceleration ``u_ic = (|u_if| + mu3) sgn_eps(G_i)`` of eq. (5).

    Parameters
    ----------
    u_f : array_like of complex, shape (n,)
        Formation control ``u_if`` (eq. 4).
    G : array_like of complex, shape (n,)
        From :func:`repulsion`.
    mu3 : float
        Gain ``>= 0`` (see :func:`mu3_bound`).
    eps : float, default 0.0
        Boundary layer (0 = the paper's sgn).

    Returns
    -------
    numpy.ndarray of complex, shape (n,)
        Zero for agents with ``G_i = 0``.
    """
    return switched_term(u_f, mu3, G, eps)  # eq. (5), u_ic


def cancellation(
    G: ArrayLike,
    i: ArrayLike,
    j: ArrayLike,
    d: ArrayLike,
    r_a: float,
    R_a: float,
    mu1: float,
    delta: float = 1e-3,
    obs_i: ArrayLike | None = None,
    obs_d: ArrayLike | None = None,
) -> np.ndarray:
    """How much of eq. (5)'s sum survives: ``|G_i|`` over its largest single term.

    Each term of ``G_i = -sum Theta'(d_ik) n_ik`` has size ``|Theta'(d_ik)|`` (``n`` is a
    unit vector). A ratio near 1: one neighbour dominates and ``sgn(G_i)`` points away from
    it; near 0: opposing neighbours cancel and the direction is what is left of them (a
    symmetric squeeze gives 0, where ``sgn 0 = 0`` pushes nowhere).

    Parameters
    ----------
    G : array_like of complex, shape (n,)
        ``G_i`` as the law computed it (:func:`repulsion`).
    i, j, d : array_like, shape (P,)
        The agent pairs and their signed distances, as given to :func:`repulsion`.
    r_a, R_a, mu1, delta : float
        As in :func:`dtheta_dd`.
    obs_i, obs_d : array_like, shape (K,), optional
        Agent-obstacle pairs.

    Returns
    -------
    numpy.ndarray of float, shape (n,)
        The ratio, in ``[0, 1]`` up to rounding; NaN for an agent without a pair inside
        ``R_a``.
    """
    G = np.asarray(G, dtype=complex)
    n = len(G)
    largest = np.zeros(n)
    w = np.abs(dtheta_dd(np.asarray(d, float), r_a, R_a, mu1, delta))  # |Theta'| per term
    for idx in (i, j):
        np.maximum.at(largest, np.asarray(idx, np.int64), w)
    if obs_i is not None and obs_d is not None:
        wo = np.abs(dtheta_dd(np.asarray(obs_d, float), r_a, R_a, mu1, delta))
        np.maximum.at(largest, np.asarray(obs_i, np.int64), wo)
    out = np.full(n, np.nan)
    on = largest > 0
    out[on] = np.abs(G[on]) / largest[on]  # eq. (5): |G_i| / max_k |Theta'(d_ik)|
    return out
