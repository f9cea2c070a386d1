"""The barrier derivatives Theta' (eq. 5) and Lambda' (eq. 7), compiled around numpy's
transcendental calls.

:func:`controllers.avoidance.dtheta_dd` and :func:`controllers.connectivity.dlambda_dd` are
two dozen numpy calls each, most of them on a handful of values; at small n their Python
wrappers cost more than the arithmetic. Here the clamps, the squares and every ``+ - * /``
are compiled (IEEE operations in the reference's order: the same bits). ``tan`` and the
fractional powers are what numpy's loops compute: at numpy's baseline (where rectform holds
it, ``controllers/determinism.py``) those call the C library's ``tan`` and ``pow``, as a
compiled loop does, so one compiled call computes a derivative (:data:`LIBM`). With numpy's
dispatch free they stay the reference's own numpy calls on the same arrays in the same
order, because its dispatched loops may round differently (AVX-512's SVML). Either way
:func:`dtheta` and :func:`dlambda` return exactly what the reference returns.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable
from numpy.typing import NDArray

from controllers.kernels.arith import FUSED
from controllers.kernels.cache import cached_njit

__all__ = ["LIBM", "avoid_gains", "dlambda", "dlambda_libm", "dtheta", "dtheta_libm",
           "maintain_gains"]

_F = NDArray[np.float64]

#: numpy's ``tan`` and powers of float64 are the C library's here: its loops run at their
#: baseline (no dispatch target active, the condition :data:`arith.FUSED` also reads, and
#: part of the kernels' cache key). Then the compiled calls compute them.
LIBM = not FUSED


@register_jitable
def _band(d: np.ndarray, upper: bool, bound: float, clamp: float) -> tuple:
    """Rows in the band (``d < bound``, or ``d > bound`` with ``upper``), their distances
    clamped (``max(d, clamp)``, or ``min`` with ``upper``), their squares, and whether any
    ``d`` is NaN."""
    rows = np.empty(len(d), np.int64)
    m = 0
    nan = False
    for q in range(len(d)):
        x = d[q]
        if x != x:
            nan = True
        elif (x > bound) if upper else (x < bound):
            rows[m] = q
            m += 1
    rows = rows[:m]
    dc = np.empty(m)
    s = np.empty(m)
    for q in range(m):
        x = d[rows[q]]
        if upper:
            dc[q] = x if x <= clamp else clamp  # np.minimum(x, clamp)
        else:
            dc[q] = x if x >= clamp else clamp  # np.maximum(x, clamp)
        s[q] = dc[q] * dc[q]
    return rows, dc, s, nan


@cached_njit
def _avoid_in(d: np.ndarray, R_a: float, clamp: float, R_a2: float, r_a2: float,
              mu1: float) -> tuple:
    """The band of :func:`_band` below ``R_a``, ``v = R_a**2 - s`` and tan's argument
    ``mu1 (s - r_a**2)``."""
    rows, dc, s, nan = _band(d, False, R_a, clamp)
    v = np.empty(len(s))
    arg = np.empty(len(s))
    for q in range(len(s)):
        v[q] = R_a2 - s[q]
        arg[q] = mu1 * (s[q] - r_a2)
    return rows, dc, v, arg, nan


@cached_njit
def _avoid_out(d: np.ndarray, rows: np.ndarray, dc: np.ndarray, T: np.ndarray,
               v04: np.ndarray, Tm07: np.ndarray, v14: np.ndarray, Tm17: np.ndarray,
               mu1: float) -> np.ndarray:
    """``2 dc dTheta/ds`` in the band, NaN where ``d`` is, 0 elsewhere."""
    out = np.zeros(len(d))
    for q in range(len(d)):
        if d[q] != d[q]:
            out[q] = np.nan
    for q in range(len(rows)):
        t = T[q]
        first = (-1.4 * v04[q]) * Tm07[q]
        second = (((0.7 * v14[q]) * Tm17[q]) * mu1) * (1 + t * t)
        out[rows[q]] = (2 * dc[q]) * (first - second)
    return out


@cached_njit
def _maintain_in(d: np.ndarray, r_m: float, clamp: float, r_m2: float, R_m2: float,
                 mu2: float) -> tuple:
    """The band of :func:`_band` above ``r_m``, ``u = s - r_m**2`` and tan's argument
    ``mu2 (R_m**2 - s)``."""
    rows, dc, s, nan = _band(d, True, r_m, clamp)
    u = np.empty(len(s))
    arg = np.empty(len(s))
    for q in range(len(s)):
        u[q] = s[q] - r_m2
        arg[q] = mu2 * (R_m2 - s[q])
    return rows, dc, u, arg, nan


@cached_njit
def _maintain_out(d: np.ndarray, rows: np.ndarray, dc: np.ndarray, u: np.ndarray,
                  T: np.ndarray, mu2: float) -> np.ndarray:
    """``2 dc dLambda/ds`` in the band, NaN where ``d`` is, 0 elsewhere."""
    out = np.zeros(len(d))
    for q in range(len(d)):
        if d[q] != d[q]:
            out[q] = np.nan
    for q in range(len(rows)):
        t, x = T[q], u[q]
        t2 = t * t
        out[rows[q]] = (2 * dc[q]) * ((2 * x) / t + (((x * x) * mu2) * (1 + t2)) / t2)
    return out


@cached_njit
def dtheta_libm(d: np.ndarray, R_a: float, clamp: float, R_a2: float, r_a2: float,
                mu1: float) -> tuple:
    """:func:`_avoid_in`, the C library's ``tan`` and powers, :func:`_avoid_out` in one
    call, and whether the band holds any ``d`` and none is NaN (where :data:`LIBM`; also
    called from :func:`controllers.kernels.law.control`)."""
    rows, dc, v, arg, nan = _avoid_in(d, R_a, clamp, R_a2, r_a2, mu1)
    m = len(rows)
    if nan or m == 0:
        return np.zeros(0), False
    T, v04, Tm07, v14, Tm17 = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    for q in range(m):
        T[q] = math.tan(arg[q])
        v04[q], Tm07[q] = v[q] ** 0.4, T[q] ** -0.7
        v14[q], Tm17[q] = v[q] ** 1.4, T[q] ** -1.7
    return _avoid_out(d, rows, dc, T, v04, Tm07, v14, Tm17, mu1), True


@cached_njit
def dlambda_libm(d: np.ndarray, r_m: float, clamp: float, r_m2: float, R_m2: float,
                 mu2: float) -> tuple:
    """:func:`_maintain_in`, the C library's ``tan``, :func:`_maintain_out` in one call, and
    whether the band holds any ``d`` and none is NaN (where :data:`LIBM`; also called from
    :func:`controllers.kernels.law.control`)."""
    rows, dc, u, arg, nan = _maintain_in(d, r_m, clamp, r_m2, R_m2, mu2)
    if nan or len(rows) == 0:
        return np.zeros(0), False
    T = np.empty(len(rows))
    for q in range(len(rows)):
        T[q] = math.tan(arg[q])
    return _maintain_out(d, rows, dc, u, T, mu2), True


def avoid_gains(r_a: float, R_a: float, mu1: float, delta: float
                ) -> tuple[float, float, float, float, float]:
    """:func:`dtheta_libm`'s gains after ``d``: ``R_a``, the clamp, ``R_a**2``, ``r_a**2``,
    ``mu1``."""
    return R_a, r_a + delta, R_a**2, r_a**2, mu1


def maintain_gains(r_m: float, R_m: float, mu2: float, delta: float
                   ) -> tuple[float, float, float, float, float]:
    """:func:`dlambda_libm`'s gains after ``d``: ``r_m``, the clamp, ``r_m**2``, ``R_m**2``,
    ``mu2``."""
    return r_m, R_m - delta, r_m**2, R_m**2, mu2


def dtheta(d: _F, r_a: float, R_a: float, mu1: float, delta: float) -> _F | None:
    """``dtheta_dd(d, r_a, R_a, mu1, delta)`` (eq. 5) for gains the reference has checked,
    or None where it is not needed: no ``d`` below ``R_a``, or some ``d`` NaN (as
    ``d.min() < R_a`` decides)."""
    if not len(d):
        return None
    if LIBM:
        out, needed = dtheta_libm(d, *avoid_gains(r_a, R_a, mu1, delta))
        return out if needed else None
    rows, dc, v, arg, nan = _avoid_in(d, *avoid_gains(r_a, R_a, mu1, delta))
    if nan or not len(rows):
        return None
    T = np.tan(arg)
    return _avoid_out(d, rows, dc, T, v**0.4, T**-0.7, v**1.4, T**-1.7, mu1)


def dlambda(d: _F, r_m: float, R_m: float, mu2: float, delta: float) -> _F | None:
    """``dlambda_dd(d, r_m, R_m, mu2, delta)`` (eq. 7) for gains the reference has checked,
    or None where it is not needed: no ``d`` above ``r_m``, or some ``d`` NaN."""
    if not len(d):
        return None
    if LIBM:
        out, needed = dlambda_libm(d, *maintain_gains(r_m, R_m, mu2, delta))
        return out if needed else None
    rows, dc, u, arg, nan = _maintain_in(d, *maintain_gains(r_m, R_m, mu2, delta))
    if nan or not len(rows):
        return None
    return _maintain_out(d, rows, dc, u, np.tan(arg), mu2)
