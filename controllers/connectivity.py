"""Communication maintenance, eq. (7), written in the signed rectangle distance (docs/paper.md §4).

On every maintained link (each pair joined by a sensing or communication edge), with
``d = sd_ij`` and ``s = d**2``::

    Lambda(d) = (s - r_m**2)**2 / tan(mu2 (R_m**2 - s))          for r_m < d < R_m
    zeta_i    = -sum_{maintained, d_ij > r_m} Lambda'(d_ij) n_ij
    u_ia      = (|u_if| + mu4) sgn(zeta_i)                         eq. (7)

``Lambda`` is increasing, zero with zero slope at ``r_m`` and infinite at ``R_m``; it needs
``0 < mu2 < pi / (2 (R_m**2 - r_m**2))`` so that ``tan`` stays inside ``(0, pi/2)``.
``tan`` is only ever evaluated inside ``(0, pi/2)``: every function masks first.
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
    "Attraction",
    "attraction",
    "check_mu2",
    "dlambda_dd",
    "lam",
    "maintenance_control",
    "mu2_auto",
    "mu4_bound",
]

#: ``mu2_auto`` is this fraction of the upper bound ``pi / (2 (R_m**2 - r_m**2))``
#: (reproduces docs/paper.md §6: 0.0996334 for r_m = 4.5, R_m = 6).
MU2_FRACTION = 0.999

_NAMES = BarrierNames(region="maintenance", inner="r_m", outer="R_m", mu="mu2")


def check_mu2(r_m: float, R_m: float, mu2: float) -> None:
    """Validate the maintenance region and ``mu2`` (docs/paper.md §4).

    Parameters
    ----------
    r_m, R_m : float
        Inner (activation) and outer (link lost) radii of ``Psi^c``, in signed distance.
    mu2 : float
        Barrier constant of ``Lambda``.

    Raises
    ------
    ValueError
        Unless ``0 < r_m < R_m`` and ``0 < mu2 < pi / (2 (R_m**2 - r_m**2))``; the message
        prints the allowed range.
    """
    check_barrier(r_m, R_m, mu2, _NAMES, MU2_FRACTION)


def mu2_auto(r_m: float, R_m: float) -> float:
    """Default ``mu2``: ``0.999 * pi / (2 (R_m**2 - r_m**2))`` (docs/paper.md §6: 0.0996334).

    Parameters
    ----------
    r_m, R_m : float
        Radii of the maintenance region, ``0 < r_m < R_m``.

    Returns
    -------
    float
        A valid ``mu2`` (it passes :func:`check_mu2`).
    """
    return auto_mu(r_m, R_m, _NAMES, MU2_FRACTION)


def lam(d: ArrayLike, r_m: float, R_m: float, mu2: float) -> np.ndarray | float:
    """Maintenance potential ``Lambda(d)`` of eq. (7), in signed distance (docs/paper.md §4).

    Parameters
    ----------
    d : array_like of float
        Signed distances ``sd_ij`` of maintained links.
    r_m, R_m : float
        Radii of the maintenance region ``Psi^c``.
    mu2 : float
        Barrier constant, ``0 < mu2 < pi / (2 (R_m**2 - r_m**2))``.

    Returns
    -------
    numpy.ndarray or float
        ``(s - r_m**2)**2 / tan(mu2 (R_m**2 - s))`` for ``r_m < d < R_m``, ``0`` for
        ``d <= r_m`` and ``inf`` for ``d >= R_m`` (NaN propagates). A float for scalar ``d``.
    """
    check_mu2(r_m, R_m, mu2)
    d = np.asarray(d, dtype=float)
    out = np.zeros(d.shape)
    s = d * d
    arg = mu2 * (R_m**2 - s)
    # Pole: d >= R_m, or d a rounding error below R_m (tan argument not > 0).
    pole = (d >= R_m) | ((d > r_m) & (arg <= 0))
    inside = (d > r_m) & (d < R_m) & ~pole
    out[pole] = np.inf
    out[np.isnan(d)] = np.nan
    T = np.tan(arg[inside])  # arg in (0, pi/2) here
    out[inside] = (s[inside] - r_m**2) ** 2 / T  # eq. (7), Lambda_ij
    return scalar_or_array(out)


def dlambda_dd(
    d: ArrayLike, r_m: float, R_m: float, mu2: float, delta: float = 1e-3
) -> np.ndarray | float:
    """Derivative ``dLambda/dd = 2 d dLambda/ds``, clamped away from the pole (docs/paper.md §4).

    ``dLambda/ds = 2 (s - r_m**2) / T + (s - r_m**2)**2 mu2 (1 + T**2) / T**2`` with
    ``T = tan(mu2 (R_m**2 - s))``.

    Parameters
    ----------
    d : array_like of float
        Signed distances.
    r_m, R_m, mu2 : float
        As in :func:`lam`.
    delta : float, default 1e-3
        ``d`` is clamped to ``(r_m, R_m - delta]``, so the result is finite (and positive)
        at and beyond ``R_m`` (a lost link keeps pulling). ``0 < delta < R_m - r_m``.

    Returns
    -------
    numpy.ndarray or float
        ``Lambda'(d) > 0`` for ``d > r_m``, ``0`` for ``d <= r_m`` (NaN propagates).
        A float for scalar ``d``.
    """
    check_mu2(r_m, R_m, mu2)
    check_delta(delta, r_m, R_m, _NAMES)
    d = np.asarray(d, dtype=float)
    out = np.zeros(d.shape)
    out[np.isnan(d)] = np.nan
    on = d > r_m
    dc = np.minimum(d[on], R_m - delta)  # clamp to (r_m, R_m - delta]
    s = dc * dc
    u = s - r_m**2
    T = np.tan(mu2 * (R_m**2 - s))  # argument in (0, pi/2): dc <= R_m - delta < R_m
    dlam_ds = 2 * u / T + u**2 * mu2 * (1 + T**2) / T**2
    out[on] = 2 * dc * dlam_ds  # eq. (7), dLambda_ij/dd
    return scalar_or_array(out)


def mu4_bound(v_n: ArrayLike, r_m: float, R_m: float) -> np.ndarray | float:
    """Smallest ``mu4`` that stops a separating pair with opening speed ``v_n`` (docs/paper.md §4).

    The maintenance analogue of :func:`controllers.avoidance.mu3_bound`:
    ``v_n**2 / (4 (R_m - r_m))``, under the same caveats (one link, ``eps = 0``).

    Parameters
    ----------
    v_n : array_like of float
        Opening speed(s) at entry into ``Psi^c`` (relative speed along ``n``).
    r_m, R_m : float
        Radii of the maintenance region.

    Returns
    -------
    numpy.ndarray or float
        ``v_n**2 / (4 (R_m - r_m))``.
    """
    return stopping_bound(v_n, r_m, R_m, _NAMES)


@dataclass(frozen=True)
class Attraction:
    """Result of :func:`attraction`.

    Attributes
    ----------
    zeta : numpy.ndarray of complex, shape (n,)
        ``zeta_i`` of eq. (7) (points toward the linked neighbours beyond ``r_m``).
    active : numpy.ndarray of bool, shape (n,)
        Agent has some maintained link with ``d > r_m``.
    pair_active : numpy.ndarray of bool, shape (L,)
        Link with ``d > r_m``.
    violations : int
        Links with ``d >= R_m`` (lost).
    """

    zeta: np.ndarray
    active: np.ndarray
    pair_active: np.ndarray
    violations: int


def attraction(
    n: int,
    i: ArrayLike,
    j: ArrayLike,
    d: ArrayLike,
    nij: ArrayLike,
    r_m: float,
    R_m: float,
    mu2: float,
    delta: float = 1e-3,
) -> Attraction:
    """Maintenance direction ``zeta_i = -sum_{d_ij > r_m} Lambda'(d_ij) n_ij`` of eq. (7).

    Vectorized over links (``np.bincount``); both ends get their share
    (``d sd / d p_j = -n_ij``). Links at ``d >= R_m`` are violations: they are counted and
    keep pulling along ``-n`` with ``Lambda'(R_m - delta)``.

    Parameters
    ----------
    n : int
        Number of agents.
    i, j : array_like of int, shape (L,)
        Maintained links (each unordered pair once).
    d : array_like of float, shape (L,)
        Signed distances ``sd_ij``.
    nij : array_like of complex, shape (L,)
        Unit gradients ``d sd_ij / d p_i``.
    r_m, R_m, mu2, delta : float
        As in :func:`dlambda_dd`.

    Returns
    -------
    Attraction
        ``zeta``, activity masks and the lost-link count.
    """
    i, j, d, nij = as_pairs(n, i, j, d, nij, "attraction")
    pair_active = d > r_m
    # eq. (7): zeta_i = -sum Lambda'(d_ij) dd_ij/dp_i; Lambda' = 0 at or below r_m
    w = -dlambda_dd(d, r_m, R_m, mu2, delta) * nij
    zeta = pair_sum(n, i, j, w)
    active = touched(n, i, pair_active) | touched(n, j, pair_active)
    return Attraction(
        zeta=zeta,
        active=active,
        pair_active=pair_active,
        violations=int(np.count_nonzero(d >= R_m)),
    )


def maintenance_control(
    u_f: ArrayLike, zeta: ArrayLike, mu4: float, eps: float = 0.0
) -> np.ndarray:
    """Maintenance acceleration ``u_ia = (|u_if| + mu4) sgn_eps(zeta_i)`` of eq. (7).

    Parameters
    ----------
    u_f : array_like of complex, shape (n,)
        Formation control ``u_if`` (eq. 4).
    zeta : array_like of complex, shape (n,)
        From :func:`attraction`.
    mu4 : float
        Gain ``>= 0`` (see :func:`mu4_bound`).
    eps : float, default 0.0
        Boundary layer (0 = the paper's sgn).

    Returns
    -------
    numpy.ndarray of complex, shape (n,)
        Zero for agents with ``zeta_i = 0``.
    """
    return switched_term(u_f, mu4, zeta, eps)  # eq. (7), u_ia
