"""The kernels' lookups in sorted keys: from where the previous key was, in any order."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from controllers.kernels.controller import CompiledProximity
from controllers.kernels.search import lower_bound, lower_bound_from
from controllers.sensing import Proximity
from sim.pipeline.bench import grid_controller


@njit(cache=False)
def _walk(keys: np.ndarray, queries: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    from_last, alone = np.empty(len(queries), np.int64), np.empty(len(queries), np.int64)
    at, last = 0, -1
    for q in range(len(queries)):
        at, last = lower_bound_from(keys, queries[q], at, last), queries[q]
        from_last[q], alone[q] = at, lower_bound(keys, queries[q])
    return from_last, alone


@pytest.mark.parametrize("order", ["sorted", "shuffled", "descending"])
@pytest.mark.parametrize("size", [0, 1, 5, 40, 2000])
def test_a_lookup_from_the_last_key_is_numpys_searchsorted(order: str, size: int) -> None:
    rng = np.random.default_rng(size)
    keys = np.unique(rng.integers(0, 5 * size + 10, size)).astype(np.int64)
    # keys present and absent, repeated, below and above every key, long jumps between them
    queries = np.concatenate([keys, rng.integers(-5, 5 * size + 20, 3 * size + 5), keys[:3]])
    queries = {"sorted": np.sort(queries), "shuffled": rng.permutation(queries),
               "descending": np.sort(queries)[::-1]}[order].astype(np.int64)
    from_last, alone = _walk(keys, queries)
    expected = np.searchsorted(keys, queries, "left")
    np.testing.assert_array_equal(from_last, expected)
    np.testing.assert_array_equal(alone, expected)


@pytest.mark.parametrize("seed", range(3))
def test_links_in_any_order_have_the_references_distances(seed: int) -> None:
    # A task's links come sorted; a list in another order (a shuffled one) must still find
    # every link that is also a close pair, and compute the others.
    ctrl, p, phi = grid_controller(150, seed)
    rng = np.random.default_rng(seed)
    p = p + 0.3 * (rng.standard_normal(len(p)) + 1j * rng.standard_normal(len(p)))
    links = rng.permutation(ctrl.links)
    args = (ctrl.lengths, ctrl.widths, ctrl.obstacles, links, 1.0)
    ref, fast = Proximity(*args)(p, phi), CompiledProximity(*args)(p, phi)
    assert len(ref.link_d) == len(links) and 0 < np.count_nonzero(ref.link_d < 1.0)
    np.testing.assert_array_equal(fast.link_d, ref.link_d)
    np.testing.assert_array_equal(fast.link_n, ref.link_n)
    np.testing.assert_array_equal(fast.sd, ref.sd)
