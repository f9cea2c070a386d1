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

__all__ = ["audit_pairs", "code_table"]


@register_jitable
def _slot(table: np.ndarray, key: np.int64) -> np.int64:
    """The slot of ``key`` in the open-addressing ``table`` (length a power of two), or the
    empty slot (0) where it would go: body addresses, 16-byte aligned, probed linearly."""
    mask = len(table) - 1
    h = (key >> 4) & mask
    while table[h] != 0 and table[h] != key:
        h = (h + 1) & mask
    return h


@cached_njit
def code_table(ids: np.ndarray, code: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A hash table from body ids (addresses, none 0) to codes: its keys and its values,
    at least four slots per body."""
    size = 16
    while size < 4 * len(ids):
        size *= 2
    keys, values = np.zeros(size, np.int64), np.full(size, -1, np.int64)
    for q in range(len(ids)):
        h = _slot(keys, np.int64(ids[q]))
        keys[h], values[h] = np.int64(ids[q]), code[q]
    return keys, values


@register_jitable
def _sorted(a: np.ndarray, b: np.ndarray, d: np.ndarray, codes: int, keep: np.ndarray,
            offset: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows ``(a, b - offset, d)`` where ``keep``, sorted by ``(a, b)`` (codes below
    ``codes``): counted into runs by ``a``, each run sorted by ``b`` (a handful of rows)."""
    start = np.zeros(codes + 1, np.int64)
    for q in range(len(a)):
        if keep[q]:
            start[a[q] + 1] += 1
    for x in range(codes):
        start[x + 1] += start[x]
    rows = np.empty(start[codes], np.int64)
    fill = start[:codes].copy()
    for q in range(len(a)):
        if keep[q]:
            rows[fill[a[q]]] = q
            fill[a[q]] += 1
    for x in range(codes):
        for r in range(start[x] + 1, start[x + 1]):
            q, t = rows[r], r
            while t > start[x] and b[rows[t - 1]] > b[q]:
                rows[t] = rows[t - 1]
                t -= 1
            rows[t] = q
    m = len(rows)
    i, j, dd = np.empty(m, np.int64), np.empty(m, np.int64), np.empty(m)
    for q in range(m):
        r = rows[q]
        i[q], j[q], dd[q] = a[r], b[r] - offset, d[r]
    return i, j, dd


@cached_njit
def audit_pairs(ints: np.ndarray, flts: np.ndarray, int_stride: int, float_stride: int,
                body_a: int, count_col: int, d1: int, d2: int, table: np.ndarray,
                codes: np.ndarray, n: int, k: int, two_h: float) -> tuple:
    """Every touching arbiter of the audit space as a clearance row, sorted by pair.

    Bodies map to codes (agent a -> a, obstacle o -> n + o) through the hash table of
    :func:`code_table` (``table``, ``codes``);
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
        a = codes[_slot(table, np.int64(ints[q * int_stride + body_a]))]
        b = codes[_slot(table, np.int64(ints[q * int_stride + body_a + 1]))]
        second = flts[q * float_stride + d2] if c > 1 else np.inf
        d[count] = min(flts[q * float_stride + d1], second) + two_h
        lo[count], hi[count] = min(a, b), max(a, b)
        count += 1
    lo, hi, d = lo[:count], hi[:count], d[:count]
    agent = hi < n
    i, j, dd = _sorted(lo, hi, d, n + k, agent, 0)
    oi, ok, od = _sorted(lo, hi, d, n + k, ~agent, n)
    return np.concatenate((i, j, oi, ok)), np.concatenate((dd, od)), len(i)
