"""The lattice bisection graph: its rows on a small lattice written out by hand, and the
properties the module promises (two roots, two in-neighbours each, logarithmic depth)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.bisection import bisection_rows
from controllers.graph import two_roots


def test_a_3_by_5_lattice_by_hand():
    # rows 0..2 of 5 columns; roots 0 and 4; agents 10, 14 sense the roots; the columns'
    # middle agents 5 and 9 bisect rows 0..2; each row's 2 bisects 0..4, then 1 and 3
    expected = {1: [0, 2], 2: [0, 4], 3: [2, 4], 5: [0, 10], 9: [4, 14],
                6: [5, 7], 7: [5, 9], 8: [7, 9], 10: [0, 4], 14: [0, 4],
                11: [10, 12], 12: [10, 14], 13: [12, 14]}
    rows = [(i, j) for i in sorted(expected) for j in expected[i]]
    assert bisection_rows(3, 5).tolist() == [list(r) for r in rows]


@pytest.mark.parametrize(("rows", "cols"), [(2, 2), (2, 7), (9, 3), (40, 25)])
def test_two_roots_two_in_neighbours_and_logarithmic_depth(rows, cols):
    n = rows * cols
    e = bisection_rows(rows, cols)
    assert len(e) == 2 * (n - 2) and np.all(e[:, 0] != e[:, 1])
    indegree = np.bincount(e[:, 0], minlength=n)
    assert indegree[0] == indegree[cols - 1] == 0
    assert np.all(np.delete(indegree, [0, cols - 1]) == 2)
    assert set(two_roots(n, e) or ()) == {0, cols - 1}
    assert _depth(n, e).max() <= 2 * np.ceil(np.log2(rows)) + np.ceil(np.log2(cols))


def _depth(n: int, e: np.ndarray) -> np.ndarray:
    """Each agent's longest chain of sensing hops from the roots (the graph is acyclic)."""
    depth = np.zeros(n, np.int64)
    for _ in range(n):
        new = depth.copy()
        np.maximum.at(new, e[:, 0], depth[e[:, 1]] + 1)
        if np.array_equal(new, depth):
            return depth
        depth = new
    raise AssertionError("a cycle: the depth does not settle")


def test_the_shipped_swarm_lattice_is_15_hops_deep():
    assert _depth(10_000, bisection_rows(100, 100)).max() == 15


def test_too_small_a_lattice_is_refused():
    for rows, cols in [(1, 5), (5, 1)]:
        with pytest.raises(ValueError, match="at least 2 rows and 2 columns"):
            bisection_rows(rows, cols)
