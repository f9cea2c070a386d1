"""Sorting and binary search on int64 keys, for the compiled kernels.

Hand-written rather than numba's ``np.argsort`` / ``np.searchsorted``: those compile a
generic implementation per dtype that costs seconds of JIT on a fresh clone, for keys that
are unique here (any correct sort gives numpy's order).
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

__all__ = ["argsort", "lower_bound", "lower_bound_from"]


@register_jitable
def _bisect(keys: np.ndarray, key: int, lo: int) -> int:
    """The first index ``k >= lo`` with ``keys[k] >= key`` in sorted ``keys``."""
    hi = len(keys)
    while lo < hi:
        mid = (lo + hi) // 2
        if keys[mid] < key:
            lo = mid + 1
        else:
            hi = mid
    return lo


@register_jitable
def lower_bound(keys: np.ndarray, key: int) -> int:
    """The first index ``k`` with ``keys[k] >= key`` in sorted ``keys`` (``len`` if none)."""
    return _bisect(keys, key, 0)


@register_jitable
def lower_bound_from(keys: np.ndarray, key: int, at: int, last: int) -> int:
    """:func:`lower_bound` of ``key``, given ``at = lower_bound(keys, last)``.

    Keys looked up in order (``key >= last``) are found a few steps on from ``at``, and the
    rest of ``keys`` is bisected only beyond those: a bisection per key is a chain of
    dependent loads and branches no predictor learns, most of the time of a lookup of
    thousands of sorted keys. A key out of order is bisected in full.
    """
    if key < last:
        return _bisect(keys, key, 0)
    end = min(at + 8, len(keys))
    while at < end and keys[at] < key:
        at += 1
    return at if at < end else _bisect(keys, key, at)


@register_jitable
def argsort(keys: np.ndarray) -> np.ndarray:
    """The permutation sorting ``keys`` (a stable bottom-up merge sort)."""
    n = len(keys)
    order = np.arange(n)
    spare = np.empty(n, np.int64)
    width = 1
    while width < n:
        for lo in range(0, n, 2 * width):
            mid, hi = min(lo + width, n), min(lo + 2 * width, n)
            a, b, k = lo, mid, lo
            while a < mid and b < hi:
                if keys[order[b]] < keys[order[a]]:
                    spare[k] = order[b]
                    b += 1
                else:
                    spare[k] = order[a]
                    a += 1
                k += 1
            while a < mid:
                spare[k] = order[a]
                a += 1
                k += 1
            while b < hi:
                spare[k] = order[b]
                b += 1
                k += 1
        order, spare = spare, order
        width *= 2
    return order
