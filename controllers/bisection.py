"""A hierarchical sensing graph for a lattice of agents: interval bisection.

On a ``rows x cols`` lattice (agent ``k`` at row ``k // cols``, column ``k % cols``) the two
ends of the first row, agents ``0`` and ``cols - 1``, are the roots. The two ends of the
last row sense both roots; every other agent of the first and last columns senses the two
ends of the interval of rows it bisects, and every other agent of a row the two ends of the
interval of that row's columns it bisects (``m = (a + b) // 2`` senses ``a`` and ``b``, then
``[a, m]`` and ``[m, b]`` in turn). Each agent senses at most two others and is at most
about ``2 log2(rows) + log2(cols)`` hops from the roots: the sensing graph stays
well-conditioned at sizes where a nearest-neighbour pattern's ``sigma_3(L_s)`` falls below
rounding (docs/paper.md §3). The links are long: an agent senses agents up to half a row or
half a column away.

Pure numpy: no simulator imports.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["bisection_rows"]


def _bisect(last: int, stride: int, start: int, rows: list[tuple[int, int]]) -> None:
    """Append the rows of the bisection of positions ``0..last`` of one line (agent
    ``start + stride * position``), midpoints first; an explicit stack, no recursion."""
    stack = [(0, last)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        m = (a + b) // 2
        mid = start + stride * m
        rows += [(mid, start + stride * a), (mid, start + stride * b)]
        stack += [(m, b), (a, m)]


def bisection_rows(rows: int, cols: int) -> NDArray[np.int64]:
    """The sensing rows ``(i, j)`` (agent ``i`` senses agent ``j``) of the bisection graph.

    Parameters
    ----------
    rows, cols : int
        The lattice, both at least 2.

    Returns
    -------
    ndarray of int64, (E, 2)
        Sorted by ``(i, j)``; ``E = 2 (rows cols - 2)``.
    """
    if rows < 2 or cols < 2:
        raise ValueError(f"a bisection lattice needs at least 2 rows and 2 columns, got "
                         f"{rows} x {cols}")
    out: list[tuple[int, int]] = []
    last_row = (rows - 1) * cols
    for corner in (last_row, last_row + cols - 1):
        out += [(corner, 0), (corner, cols - 1)]
    for column in (0, cols - 1):
        _bisect(rows - 1, cols, column, out)
    for r in range(rows):
        _bisect(cols - 1, 1, r * cols, out)
    e = np.array(out, np.int64).reshape(-1, 2)
    return e[np.lexsort((e[:, 1], e[:, 0]))]
