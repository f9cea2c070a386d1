"""The neighbour list's two per-step computations, compiled.

:class:`CompiledNeighbourList` is :class:`controllers.neighbours.NeighbourList` with its
build and its displacement check compiled; it stores exactly the reference's list:

* :func:`candidate_pairs` finds the pairs of :func:`controllers.neighbours.candidate_pairs`
  through a uniform grid of cells as wide as the reach (centres sorted by cell, each agent's
  nine cells searched) instead of a k-d tree, and keeps those passing the reference's exact
  test, computed as numpy rounds it (:func:`controllers.kernels.arith.cabs`). Pairs come out
  sorted as the reference sorts them. Centres that are not all finite, or spread over more
  cells than int64 keys can name, fall back to the reference.
* :func:`max_displacement` is ``np.abs(c - c0).max(initial=0.0)``, NaN included.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable
from numpy.typing import ArrayLike, NDArray

from controllers import neighbours
from controllers.kernels.arith import cabs
from controllers.kernels.cache import cached_njit
from controllers.kernels.search import argsort, lower_bound

__all__ = ["CompiledNeighbourList", "candidate_pairs", "max_displacement"]

#: Cells per axis above which the grid falls back to the reference (keys stay in int64).
_MAX_CELLS = 2**30


@cached_njit
def candidate_pairs(c: np.ndarray, radius: np.ndarray, cutoff: float) -> tuple:
    """``i, j`` of :func:`controllers.neighbours.candidate_pairs` (``radius`` per agent),
    and whether the grid could hold the centres (else the caller uses the reference)."""
    n = len(c)
    none = np.zeros(0, np.int64)
    if n < 2:
        return none, none, True
    reach = cutoff + 2.0 * radius.max()
    if not reach >= 0.0:
        return none, none, True
    # Wider than the reach by a margin, so that rounding in the quotients below never puts
    # two centres within reach two cells apart.
    cell = reach * (1 + 1e-6) + 1e-9
    x0, y0, x1, y1 = math.inf, math.inf, -math.inf, -math.inf
    for a in range(n):
        x, y = c[a].real, c[a].imag
        if not (math.isfinite(x) and math.isfinite(y)):
            return none, none, False
        x0, y0, x1, y1 = min(x0, x), min(y0, y), max(x1, x), max(y1, y)
    if (x1 - x0) / cell >= _MAX_CELLS or (y1 - y0) / cell >= _MAX_CELLS:
        return none, none, False
    rows = int((y1 - y0) / cell) + 1
    cx, cy = np.empty(n, np.int64), np.empty(n, np.int64)
    keys = np.empty(n, np.int64)
    for a in range(n):
        cx[a], cy[a] = int((c[a].real - x0) / cell), int((c[a].imag - y0) / cell)
        keys[a] = cx[a] * rows + cy[a]
    order = argsort(keys)
    by_cell = keys[order]
    out_i, out_j = np.empty(4 * n, np.int64), np.empty(4 * n, np.int64)
    found = np.empty(n, np.int64)
    m = 0
    for a in range(n):
        k = 0
        for gx in range(cx[a] - 1, cx[a] + 2):
            for gy in range(max(cy[a] - 1, 0), min(cy[a] + 2, rows)):
                q = lower_bound(by_cell, gx * rows + gy)
                while q < n and by_cell[q] == gx * rows + gy:
                    b = order[q]
                    q += 1
                    # The reference's exact test: |c_a - c_b| - r_a - r_b <= cutoff.
                    if b > a and ((cabs(c[a].real - c[b].real, c[a].imag - c[b].imag)
                                   - radius[a]) - radius[b]) <= cutoff:
                        found[k] = b
                        k += 1
        if m + k > len(out_i):
            grow = max(2 * len(out_i), m + k)
            out_i, out_j = _grown(out_i, grow, m), _grown(out_j, grow, m)
        for q in range(1, k):  # insertion sort: a handful of neighbours each
            b, r = found[q], q
            while r > 0 and found[r - 1] > b:
                found[r] = found[r - 1]
                r -= 1
            found[r] = b
        for q in range(k):
            out_i[m], out_j[m] = a, found[q]
            m += 1
    return out_i[:m].copy(), out_j[:m].copy(), True


@register_jitable
def _grown(x: np.ndarray, size: int, used: int) -> np.ndarray:
    """``x``'s first ``used`` values in a new array of ``size``."""
    out = np.empty(size, np.int64)
    out[:used] = x[:used]
    return out


@cached_njit
def max_displacement(c: np.ndarray, c0: np.ndarray) -> float:
    """``np.abs(c - c0).max(initial=0.0)``: NaN if any displacement is NaN."""
    most = 0.0
    for a in range(len(c)):
        d = cabs(c[a].real - c0[a].real, c[a].imag - c0[a].imag)
        if d != d:
            return math.nan
        most = max(most, d)
    return most


class CompiledNeighbourList(neighbours.NeighbourList):
    """:class:`~controllers.neighbours.NeighbourList` on :func:`candidate_pairs` and
    :func:`max_displacement`: the same stored list, built in the same steps."""

    def __init__(self, radius: ArrayLike, cutoff: float, skin: float) -> None:
        super().__init__(radius, cutoff, skin)
        self._radius: NDArray[np.float64] | None = None

    def _build(self, c: NDArray[np.complex128], cutoff: float
               ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        if self._radius is None or len(self._radius) != len(c):
            self._radius = np.ascontiguousarray(np.broadcast_to(self.radius, c.shape))
        i, j, held = candidate_pairs(c, self._radius, cutoff)
        return (i, j) if held else super()._build(c, cutoff)

    def _displacement(self, c: NDArray[np.complex128], c0: NDArray[np.complex128]) -> float:
        return float(max_displacement(c, c0))
