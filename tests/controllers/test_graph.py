"""Tests of controllers.graph's source components and controllers.traversal, against scipy's
strong components (the implementation they replaced) and brute-force definitions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components

from controllers.graph import _removal_sources, source_components
from controllers.traversal import adjacency, immediate_dominators, reachable, strong_components


def _scipy_sources(n, src, dst, removed=None):
    """Source components as scipy's csgraph numbers them (``removed`` isolated)."""
    if removed is not None:
        keep = (src != removed) & (dst != removed)
        src, dst = src[keep], dst[keep]
    g = csr_matrix((np.ones(src.size), (src, dst)), shape=(n, n))
    ncomp, comp = connected_components(g, directed=True, connection="strong")
    entered = np.zeros(ncomp, bool)
    entered[comp[dst[comp[src] != comp[dst]]]] = True
    if removed is not None:
        entered[comp[removed]] = True
    index = np.full(ncomp, -1)
    index[np.flatnonzero(~entered)] = np.arange(np.count_nonzero(~entered))
    return index[comp].tolist(), int(np.count_nonzero(~entered))


def _graphs():
    """Flow graphs ``(n, src, dst)``: random densities, a ring of cut vertices, chains."""
    rng = np.random.default_rng(2024)
    for trial in range(300):
        n = int(rng.integers(1, 25))
        p = rng.choice([0.05, 0.15, 0.3, 0.6])
        adj = (rng.random((n, n)) < p) & ~np.eye(n, dtype=bool)
        if trial % 3 == 0:  # a directed cycle under it: one component, cut by every node
            adj[np.arange(n), (np.arange(n) + 1) % n] = n > 1
        src, dst = np.nonzero(adj)
        order = rng.permutation(src.size)
        yield n, src[order].astype(np.int64), dst[order].astype(np.int64)


GRAPHS = list(_graphs())


def test_source_components_match_scipy():
    for n, src, dst in GRAPHS:
        label, k = source_components(n, src, dst)
        assert (label.tolist(), k) == _scipy_sources(n, src, dst)


def test_removal_sources_match_scipy_node_by_node():
    for n, src, dst in GRAPHS:
        for x, label, k in _removal_sources(n, src, dst):
            assert (label.tolist(), k) == _scipy_sources(n, src, dst, removed=x), (n, x)


def test_strong_components_are_scipys_partition():
    for n, src, dst in GRAPHS:
        comp = np.array(strong_components(adjacency(n, src, dst), [True] * n))
        _, ref = connected_components(csr_matrix((np.ones(src.size), (src, dst)), shape=(n, n)),
                                      directed=True, connection="strong")
        assert np.array_equal(comp[:, None] == comp, ref[:, None] == ref)


def test_strong_components_of_a_subgraph_skip_the_outside():
    # 0 -> 1 -> 2 -> 0 and 2 -> 3 -> 2: without node 2 every node is alone
    src, dst = np.array([0, 1, 2, 2, 3]), np.array([1, 2, 0, 3, 2])
    adj = adjacency(4, src, dst)
    assert strong_components(adj, [True] * 4) == [0, 0, 0, 0]
    comp = strong_components(adj, [True, True, False, True])
    assert comp[2] == -1 and len({comp[0], comp[1], comp[3]}) == 3


def _reached_avoiding(n, src, dst, root, blocked):
    g = csr_matrix((np.ones(src.size), (src, dst)), shape=(n, n)).tolil()
    if blocked >= 0:
        g[blocked, :] = 0
        g[:, blocked] = 0
    seen = np.zeros(n, bool)
    seen[breadth_first_order(g.tocsr(), root, directed=True, return_predecessors=False)] = True
    return seen


@pytest.mark.parametrize("trial", range(len(GRAPHS))[::10])
def test_immediate_dominators_match_the_definition(trial):
    n, src, dst = GRAPHS[trial]
    fwd, rev = adjacency(n, src, dst), adjacency(n, dst, src)
    idom = immediate_dominators(fwd, rev, 0, [True] * n)
    base = _reached_avoiding(n, src, dst, 0, -1)
    # dominated[d, v]: every path from 0 to v passes d (d != 0, v reachable, v != d)
    dominated = np.array([base & ~_reached_avoiding(n, src, dst, 0, d) if d else
                          np.zeros(n, bool) for d in range(n)])
    np.fill_diagonal(dominated, False)
    for v in range(n):
        if not base[v]:
            assert idom[v] == -1
            continue
        if v == 0:
            assert idom[v] == 0
            continue
        strict = [d for d in range(n) if dominated[d, v]]
        if not strict:
            assert idom[v] == 0
        else:  # the nearest: dominated by every other strict dominator of v
            assert idom[v] in strict
            assert all(dominated[d, idom[v]] for d in strict if d != idom[v])


def test_reachable_avoids_the_blocked_node_and_counts_it_reached():
    for n, src, dst in GRAPHS[:60]:
        adj = adjacency(n, src, dst)
        for blocked in {-1, n - 1} - {0}:
            ref = _reached_avoiding(n, src, dst, 0, blocked)
            if blocked >= 0:
                ref[blocked] = True
            assert np.array_equal(reachable(adj, [0], blocked), ref)
