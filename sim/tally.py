"""The per-control-step metrics of a run in one compiled call (:class:`sim.metrics.StepRecorder`).

What :meth:`~sim.metrics.StepRecorder.record` takes every step: the least clearances
(controllers' and pymunk's), the largest link distance, the agreement of the two
measures, lost links, the control's total variation and the closing speed of every pair
entering the avoidance region. :mod:`sim.metrics` keeps the numpy definitions
(:func:`~sim.metrics.agreement`, :func:`~sim.metrics.closing_speed`); this is their loop
form, the same numbers (``tests/sim/test_tally.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from controllers.kernels.arith import cabs, cmul

__all__ = ["tally"]


@njit(cache=True)
def _agreement(ci: np.ndarray, cj: np.ndarray, cd: np.ndarray, pi: np.ndarray,
               pj: np.ndarray, pd: np.ndarray) -> tuple[float, int]:
    """:func:`sim.metrics.agreement` of two lexicographically sorted pair lists."""
    a = b = 0
    gap, count = 0.0, 0
    while a < len(ci) and b < len(pi):
        if ci[a] < pi[b] or (ci[a] == pi[b] and cj[a] < pj[b]):
            a += 1
        elif ci[a] == pi[b] and cj[a] == pj[b]:
            if cd[a] > 0 and pd[b] > 0:
                gap = max(gap, abs(cd[a] - pd[b]))
                count += 1
            a += 1
            b += 1
        else:
            b += 1
    return gap, count


@njit(cache=True)
def _entries(i: np.ndarray, j: np.ndarray, d: np.ndarray, nv: np.ndarray, v: np.ndarray,
             obstacle: bool, n: int, radius: float, before: np.ndarray
             ) -> tuple[float, np.ndarray]:
    """Largest closing speed of the pairs with ``d < radius`` not inside before (0 if
    none), and the sorted keys of the pairs inside now (:meth:`StepRecorder._entries`)."""
    keys = np.empty(len(d), np.int64)
    m = 0
    speed = 0.0
    for q in range(len(d)):
        if not d[q] < radius:
            continue
        key = j[q] * n + i[q] if obstacle else i[q] * n + j[q]
        keys[m] = key
        m += 1
        at = np.searchsorted(before, key)
        if at < len(before) and before[at] == key:
            continue
        a = v[i[q]]
        dvr, dvi = (a.real, a.imag) if obstacle else (a.real - v[j[q]].real,
                                                      a.imag - v[j[q]].imag)
        speed = max(speed, -cmul(nv[q].real, -nv[q].imag, dvr, dvi)[0])
    return speed, np.sort(keys[:m])


@njit(cache=True)
def _least(x: np.ndarray) -> float:
    out = np.inf
    for value in x:
        out = min(out, value)
    return out


@njit(cache=True)
def tally(pair_i: np.ndarray, pair_j: np.ndarray, pair_d: np.ndarray, pair_n: np.ndarray,
          obs_i: np.ndarray, obs_k: np.ndarray, obs_d: np.ndarray, obs_n: np.ndarray,
          link_d: np.ndarray, clr_i: np.ndarray, clr_j: np.ndarray, clr_d: np.ndarray,
          clr_oi: np.ndarray, clr_ok: np.ndarray, clr_od: np.ndarray, v: np.ndarray,
          a: np.ndarray, prev_a: np.ndarray, tv: np.ndarray, lost: np.ndarray,
          R_a: float, R_m: float, inside: np.ndarray, inside_obs: np.ndarray) -> tuple:
    """One step's metrics; ``tv`` and ``lost`` are updated in place (``tv`` only when
    ``prev_a`` has one entry per agent).

    Returns the least clearance (controllers' agents, obstacles; pymunk's agents,
    obstacles), the largest link distance, the audit gap and how many pairs it compared,
    the worst entry speeds (agents, obstacles) and the pairs inside ``R_a`` now (agents,
    obstacles) for the next step.
    """
    n = len(v)
    largest = -np.inf
    for q in range(len(link_d)):
        largest = max(largest, link_d[q])
        lost[q] |= link_d[q] >= R_m
    gap, count = _agreement(pair_i, pair_j, pair_d, clr_i, clr_j, clr_d)
    ogap, ocount = _agreement(obs_i, obs_k, obs_d, clr_oi, clr_ok, clr_od)
    if len(prev_a) == n:
        for q in range(n):
            tv[q] += cabs(a[q].real - prev_a[q].real, a[q].imag - prev_a[q].imag)
    worst, now = _entries(pair_i, pair_j, pair_d, pair_n, v, False, n, R_a, inside)
    worst_obs, now_obs = _entries(obs_i, obs_k, obs_d, obs_n, v, True, n, R_a, inside_obs)
    return (_least(pair_d), _least(obs_d), _least(clr_d), _least(clr_od), largest,
            max(gap, ogap), count + ocount, worst, worst_obs, now, now_obs)
