"""The per-control-step metrics of a run in one compiled call
(:class:`sim.record.metrics.StepRecorder`).

What :meth:`~sim.record.metrics.StepRecorder.record` takes every step: the least clearances
(controllers' and pymunk's), the largest link distance, the agreement of the two
measures, lost links, the control's total variation, size and peak, the peak speed, and the
closing speed of every pair entering the avoidance region. :mod:`sim.record.metrics` keeps the numpy
definitions (:func:`~sim.record.metrics.agreement`, :func:`~sim.record.metrics.closing_speed`);
this is their loop form, the same numbers (``tests/sim/record/test_tally.py``).
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from controllers.kernels.arith import cabs, cmul
from controllers.kernels.cache import cached_njit
from controllers.kernels.search import argsort, lower_bound_from

__all__ = ["entries", "split", "tally"]


@register_jitable
def _agreement(ci: np.ndarray, cj: np.ndarray, cd: np.ndarray, pi: np.ndarray,
               pj: np.ndarray, pd: np.ndarray) -> tuple[float, int]:
    """:func:`sim.record.metrics.agreement` of two lexicographically sorted pair lists."""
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


@register_jitable
def _entries(i: np.ndarray, j: np.ndarray, d: np.ndarray, nv: np.ndarray, v: np.ndarray,
             obstacle: bool, n: int, radius: float, before: np.ndarray
             ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Largest closing speed of the pairs with ``d < radius`` not inside before (0 if
    none), the sorted keys of the pairs inside now, and the keys and closing speeds of
    those that entered (:meth:`StepRecorder.record`)."""
    keys = np.empty(len(d), np.int64)
    fresh = np.empty(len(d), np.int64)
    speeds = np.empty(len(d))
    m = f = 0
    speed = 0.0
    ordered = True  # agents' keys come sorted (pairs sorted by i, j): no sort then
    at, last = 0, -1
    for q in range(len(d)):
        if not d[q] < radius:
            continue
        key = j[q] * n + i[q] if obstacle else i[q] * n + j[q]
        ordered &= m == 0 or keys[m - 1] < key
        keys[m] = key
        m += 1
        at, last = lower_bound_from(before, key, at, last), key
        if at < len(before) and before[at] == key:
            continue
        a = v[i[q]]
        dvr, dvi = (a.real, a.imag) if obstacle else (a.real - v[j[q]].real,
                                                      a.imag - v[j[q]].imag)
        closing = -cmul(nv[q].real, -nv[q].imag, dvr, dvi)[0]
        speed = max(speed, closing)
        fresh[f], speeds[f] = key, closing
        f += 1
    keys = keys[:m]
    return speed, keys if ordered else keys[argsort(keys)], fresh[:f], speeds[:f]


@cached_njit
def entries(i: np.ndarray, j: np.ndarray, d: np.ndarray, nv: np.ndarray, v: np.ndarray,
            obstacle: bool, n: int, radius: float, before: np.ndarray
            ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """The entries into ``radius`` alone, as :func:`tally` finds them into ``R_a``
    (:class:`sim.record.causes.CauseRecorder` at a radius of its own)."""
    return _entries(i, j, d, nv, v, obstacle, n, radius, before)


@register_jitable
def _block_sum(x: np.ndarray, lo: int, hi: int) -> float:
    """numpy's sum of at most 128 values: in order below 8, else 8 partial sums."""
    n = hi - lo
    if n < 8:
        out = 0.0
        for q in range(lo, hi):
            out += x[q]
        return out
    r = x[lo:lo + 8].copy()
    q = lo + 8
    while q < hi - n % 8:
        for k in range(8):
            r[k] += x[q + k]
        q += 8
    out = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while q < hi:
        out += x[q]
        q += 1
    return out


@register_jitable
def _pairwise_sum(x: np.ndarray) -> float:
    """``np.sum(x)`` as numpy adds it: halves (multiples of 8) down to blocks of 128, each
    node the sum of its two halves. Iterative: (lo, hi, stage) frames, values pushed in
    the recursion's order."""
    frames = np.zeros((64, 3), np.int64)
    values = np.empty(64)
    top, count = 0, 0
    frames[0, 1] = len(x)
    while top >= 0:
        lo, hi, stage = frames[top, 0], frames[top, 1], frames[top, 2]
        half = (hi - lo) // 2
        half -= half % 8
        if hi - lo <= 128:
            values[count] = _block_sum(x, lo, hi)
            count += 1
            top -= 1
        elif stage < 2:
            frames[top, 2] = stage + 1
            top += 1
            frames[top, 0], frames[top, 1], frames[top, 2] = (
                (lo, lo + half, 0) if stage == 0 else (lo + half, hi, 0))
        else:
            count -= 1
            values[count - 1] = values[count - 1] + values[count]
            top -= 1
    return values[0] if count else 0.0


@register_jitable
def _least(x: np.ndarray) -> float:
    out = np.inf
    for value in x:
        out = min(out, value)
    return out


@cached_njit
def tally(series: np.ndarray, acc: np.ndarray, k: int, t: float, dt: float,
          pair_i: np.ndarray, pair_j: np.ndarray, pair_d: np.ndarray, pair_n: np.ndarray,
          obs_i: np.ndarray, obs_k: np.ndarray, obs_d: np.ndarray, obs_n: np.ndarray,
          link_d: np.ndarray, clr_i: np.ndarray, clr_j: np.ndarray, clr_d: np.ndarray,
          clr_oi: np.ndarray, clr_ok: np.ndarray, clr_od: np.ndarray, v: np.ndarray,
          a: np.ndarray, prev_a: np.ndarray, tv: np.ndarray, lost: np.ndarray,
          R_a: float, R_m: float, inside: np.ndarray, inside_obs: np.ndarray) -> tuple:
    """Step ``k``'s metrics at ``t``, stored where the recorder keeps them, in place.

    Column ``k`` of ``series`` (the rows of ``StepRecorder.series``) gets ``t``, the least
    clearance (controllers' agents, obstacles; pymunk's agents, obstacles), the largest link
    distance and the audit gap. The running totals ``acc`` get the pairs the gap compared
    (added), the worst entry speeds of agents and of obstacles (largest), the effort
    ``dt * sum |a|^2 / n`` (added; the sum as ``np.sum`` adds it), ``max |a|``
    (largest) and the largest ``|v|`` with its agent and time (replaced where this step's
    exceeds it; the agent as ``np.argmax`` picks it). ``tv`` and ``lost`` are updated too
    (``tv`` only when ``prev_a`` has one entry per agent).

    Returns, end to end in one int64 array, the keys of the pairs inside ``R_a`` now
    (agents, obstacles) for the next step and those of the pairs that entered ``R_a``
    (agents, obstacles); the entries' closing speeds in one float array (agents,
    obstacles); and the numbers of agent pairs inside, obstacle pairs inside and agent pairs
    that entered (the obstacles' entries are the rest): one array per type, as numba boxes
    each returned array at about 0.5 us (:func:`split` takes them apart). The rest is stored
    here rather than returned: handing Python a 13-tuple to store item by item cost more
    than the tally.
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
    size = np.empty(n)
    for q in range(n):
        size[q] = cabs(a[q].real, a[q].imag)
    peak = 0.0
    for q in range(n):
        peak = max(peak, size[q])
    size *= size
    fastest, agent = -np.inf, 0
    for q in range(n):  # np.argmax(|v|): the first of the largest, or the first NaN
        speed = cabs(v[q].real, v[q].imag)
        if speed != speed:
            fastest, agent = speed, q
            break
        if speed > fastest:
            fastest, agent = speed, q
    if fastest > acc[5]:
        acc[5], acc[6], acc[7] = fastest, agent, t
    worst, now, fresh, speeds = _entries(pair_i, pair_j, pair_d, pair_n, v, False, n, R_a,
                                         inside)
    worst_obs, now_obs, fresh_obs, speeds_obs = _entries(obs_i, obs_k, obs_d, obs_n, v, True,
                                                         n, R_a, inside_obs)
    series[0, k] = t
    series[1, k], series[2, k] = _least(pair_d), _least(obs_d)
    series[3, k], series[4, k] = _least(clr_d), _least(clr_od)
    series[5, k], series[6, k] = largest, max(gap, ogap)
    acc[0] += count + ocount
    acc[1] = max(acc[1], worst)
    acc[2] = max(acc[2], worst_obs)
    acc[3] += _pairwise_sum(size) * dt / n
    acc[4] = max(acc[4], peak)
    return (np.concatenate((now, now_obs, fresh, fresh_obs)),
            np.concatenate((speeds, speeds_obs)), len(now), len(now_obs), len(fresh))


def split(out: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                               np.ndarray]:
    """:func:`tally`'s return as its six arrays: the keys inside ``R_a`` now (agents,
    obstacles), then the entries' keys and closing speeds (agents, obstacles)."""
    keys, speeds, a_in, o_in, a_new = out
    inside = a_in + o_in
    fresh = keys[inside:]
    return (keys[:a_in], keys[a_in:inside], fresh[:a_new], speeds[:a_new], fresh[a_new:],
            speeds[a_new:])
