"""A compiled loop over pymunk's batch records: the audit's decode.

``pymunk.batch`` moves every arbiter's fields in one C call, as rows of flat int and float
buffers; turning those rows into the audit's arrays took a dozen numpy calls per control
step, which at ten agents cost more than the physics. :func:`audit_pairs` is that work in
one compiled call, with the same numbers as the numpy expressions it replaces.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

from controllers.kernels.cache import cached_njit
from controllers.kernels.search import argsort, lower_bound

__all__ = ["audit_pairs"]


@register_jitable
def _sorted(a: np.ndarray, b: np.ndarray, d: np.ndarray, base: int, keep: np.ndarray,
            offset: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows ``(a, b - offset, d)`` where ``keep``, sorted by ``(a, b)``."""
    m = 0
    rows = np.empty(len(a), np.int64)
    for q in range(len(a)):
        if keep[q]:
            rows[m] = q
            m += 1
    keys = np.empty(m, np.int64)
    for q in range(m):
        keys[q] = a[rows[q]] * base + b[rows[q]]
    order = argsort(keys)
    i, j, dd = np.empty(m, np.int64), np.empty(m, np.int64), np.empty(m)
    for q in range(m):
        r = rows[order[q]]
        i[q], j[q], dd[q] = a[r], b[r] - offset, d[r]
    return i, j, dd


@cached_njit
def audit_pairs(ints: np.ndarray, flts: np.ndarray, int_stride: int, float_stride: int,
                body_a: int, count_col: int, d1: int, d2: int, ids: np.ndarray,
                code: np.ndarray, n: int, k: int, two_h: float) -> tuple:
    """Every touching arbiter of the audit space as a clearance row, sorted by pair.

    Bodies map to codes (agent a -> a, obstacle o -> n + o) through the sorted ``ids``;
    the clearance is ``min(distance_1, distance_2 if 2 points) + 2 h``. Returns
    ``i, j, oi, ok`` end to end in one int64 array (agent pairs i < j, then agent and
    obstacle), ``d, od`` in one float array, and the number of agent pairs: one array per
    type, as :func:`controllers.kernels.law.near`.
    """
    m = len(ints) // int_stride
    lo, hi, d = np.empty(m, np.int64), np.empty(m, np.int64), np.empty(m)
    count = 0
    for q in range(m):
        c = ints[q * int_stride + count_col]
        if c == 0:
            continue
        a = code[lower_bound(ids, ints[q * int_stride + body_a])]
        b = code[lower_bound(ids, ints[q * int_stride + body_a + 1])]
        second = flts[q * float_stride + d2] if c > 1 else np.inf
        d[count] = min(flts[q * float_stride + d1], second) + two_h
        lo[count], hi[count] = min(a, b), max(a, b)
        count += 1
    lo, hi, d = lo[:count], hi[:count], d[:count]
    agent = hi < n
    i, j, dd = _sorted(lo, hi, d, n, agent, 0)
    oi, ok, od = _sorted(lo, hi, d, max(k, 1), ~agent, n)
    return np.concatenate((i, j, oi, ok)), np.concatenate((dd, od)), len(i)
