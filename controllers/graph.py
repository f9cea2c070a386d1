"""Graph theory of eq. (4): edge arrays, sums over edges, and 2-rootedness (paper §2.1,
docs/paper.md §3).

A sensing row ``(i, j)`` of an ``int64 (E, 2)`` array means agent ``i`` senses agent ``j``
(``j`` in ``N_i+``): information flows ``j -> i``. The formation is reachable for generic
weights iff the sensing graph is 2-rooted: some pair of nodes from which every other node
stays reachable after the removal of any one node. :func:`two_roots` finds such a pair,
:func:`explain_two_roots` says which node loses 2-reachability when which node is removed.

Pure numpy: no simulator imports.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controllers.traversal import (
    Adjacency,
    adjacency,
    immediate_dominators,
    reachable,
    strong_components,
)

__all__ = [
    "PAIR_SEARCH_MAX",
    "GraphError",
    "as_edges",
    "decidable",
    "explain_two_roots",
    "fmt_nodes",
    "segment_sum",
    "source_components",
    "two_roots",
    "unique_edges",
]


class GraphError(ValueError):
    """A graph or weight set that cannot produce the formation; the message names the cause
    and the nodes involved."""


# ---------------------------------------------------------------------------------------
# Small helpers
# ---------------------------------------------------------------------------------------


def fmt_nodes(nodes: ArrayLike, limit: int = 12) -> str:
    """``'3'``, ``'3, 4, 5'`` or ``'3, 4, ..., 99 (40 nodes)'``."""
    nodes = [int(x) for x in np.asarray(nodes).ravel()]
    if len(nodes) <= limit:
        return ", ".join(map(str, nodes))
    return ", ".join(map(str, nodes[: limit - 1])) + f", ..., {nodes[-1]} ({len(nodes)} nodes)"


def _nodes_word(nodes: ArrayLike) -> str:
    nodes = np.asarray(nodes).ravel()
    return ("node " if len(nodes) == 1 else "nodes ") + fmt_nodes(nodes)


def as_edges(n: int, edges: ArrayLike, what: str = "edge") -> NDArray[np.int64]:
    """Validate an edge array and return it as ``int64 (E, 2)`` (order unchanged).

    Parameters
    ----------
    n : int
        Number of nodes.
    edges : array_like
        ``(E, 2)`` integer rows ``(i, j)``; an empty sequence means no edges.
    what : str
        Name used in error messages (``"sensing"``, ``"communication"``).

    Raises
    ------
    ValueError
        Wrong shape, non-integer entries, indices outside ``[0, n)``, self loops or
        duplicate rows; the message names the offending row.
    """
    arr = np.asarray(edges)
    if arr.size == 0:
        return np.zeros((0, 2), np.int64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{what} edges must have shape (E, 2), got {arr.shape}")
    if not np.issubdtype(arr.dtype, np.integer):
        if not (np.issubdtype(arr.dtype, np.floating) and np.all(arr == np.round(arr))):
            raise ValueError(f"{what} edges must be integer node ids, got dtype {arr.dtype}")
    out = arr.astype(np.int64)
    bad = np.flatnonzero(np.any((out < 0) | (out >= n), axis=1))
    if bad.size:
        e = bad[0]
        raise ValueError(
            f"{what} edge {e} = ({out[e, 0]}, {out[e, 1]}) has a node id outside [0, {n})"
        )
    loops = np.flatnonzero(out[:, 0] == out[:, 1])
    if loops.size:
        e = loops[0]
        raise ValueError(f"{what} edge {e} = ({out[e, 0]}, {out[e, 0]}) is a self loop")
    key = out[:, 0] * n + out[:, 1]
    _, first, counts = np.unique(key, return_index=True, return_counts=True)
    if np.any(counts > 1):
        e = first[np.argmax(counts > 1)]
        raise ValueError(f"{what} edge ({out[e, 0]}, {out[e, 1]}) appears more than once")
    return out


def unique_edges(rows: NDArray[np.int64], n: int) -> NDArray[np.int64]:
    """The distinct rows of an ``(E, 2)`` edge array over ``n`` nodes, sorted."""
    key = np.unique(rows[:, 0] * n + rows[:, 1])
    return np.column_stack([key // n, key % n]).astype(np.int64)


def segment_sum(index: NDArray[np.int64], values: ArrayLike, n: int) -> NDArray:
    """``out[k] = sum(values[index == k])`` for real or complex values (``np.bincount``)."""
    values = np.asarray(values)
    if np.iscomplexobj(values):
        return np.bincount(index, values.real, n) + 1j * np.bincount(index, values.imag, n)
    return np.bincount(index, values, n).astype(float)


def source_components(
    n: int, src: NDArray[np.int64], dst: NDArray[np.int64]
) -> tuple[NDArray[np.int64], int]:
    """Source strongly connected components of the flow graph ``src -> dst``.

    Returns ``(label, k)``: ``label[v]`` in ``[0, k)`` is the source component holding
    ``v`` (one with no edge entering from outside), ``-1`` if ``v`` is in a non-source
    component; the components are numbered in the order of their smallest nodes. A node set
    reaches every node iff it meets every source component.
    """
    comp = strong_components(adjacency(n, src, dst), [True] * n)
    return _ranked_sources(np.array(comp, np.int64), src, dst, None)


def _ranked_sources(comp: NDArray[np.int64], src: NDArray[np.int64], dst: NDArray[np.int64],
                    removed: int | None) -> tuple[NDArray[np.int64], int]:
    """:func:`source_components` of the flow graph minus ``removed`` from its strong
    components: ``comp[v] >= 0`` is shared by exactly the nodes of v's component, and
    ``removed`` carries a label of its own."""
    if removed is not None:
        keep = (src != removed) & (dst != removed)
        src, dst = src[keep], dst[keep]
    entered = np.zeros(int(comp.max(initial=-1)) + 1, bool)
    cross = comp[src] != comp[dst]
    entered[comp[dst[cross]]] = True
    if removed is not None:
        entered[comp[removed]] = True
    labels, first = np.unique(comp, return_index=True)
    ranked = labels[np.argsort(first)]
    ranked = ranked[~entered[ranked]]
    index = np.full(entered.size, -1, np.int64)
    index[ranked] = np.arange(ranked.size)
    return index[comp], int(ranked.size)


def _splitting_nodes(fwd: Adjacency, rev: Adjacency, comp: NDArray[np.int64]) -> set[int]:
    """The nodes whose removal may split their strong component; any other node ``x`` leaves
    its component ``C`` minus ``x`` strongly connected.

    From the smallest node ``s`` of ``C``, a node ``x != s`` that dominates no other node,
    neither in ``C`` nor in ``C`` reversed, leaves every node of ``C - x`` reachable from
    ``s`` and reaching ``s`` (Italiano, Laura and Santaroni, 2012). Components of one or two
    nodes cannot split.
    """
    split: set[int] = set()
    labels, first, size = np.unique(comp, return_index=True, return_counts=True)
    for c, s in zip(labels[size > 2].tolist(), first[size > 2].tolist(), strict=True):
        inside = (comp == c).tolist()
        split.add(s)
        for adj, pred in ((fwd, rev), (rev, fwd)):
            split.update(d for d in immediate_dominators(adj, pred, s, inside) if d >= 0)
    return split


def _removal_sources(
    n: int, src: NDArray[np.int64], dst: NDArray[np.int64]
) -> Iterator[tuple[int, NDArray[np.int64], int]]:
    """For every node ``x``: ``(x, label, k)`` of the source components of ``G - x``.

    Removing ``x`` leaves every other strong component of ``G`` whole; only ``x``'s own may
    split, and only when ``x`` is one of :func:`_splitting_nodes`.
    """
    fwd, rev = adjacency(n, src, dst), adjacency(n, dst, src)
    comp = np.array(strong_components(fwd, [True] * n), np.int64)
    fresh = int(comp.max(initial=-1)) + 1  # labels above those of comp
    split = _splitting_nodes(fwd, rev, comp)
    for x in range(n):
        part = comp.copy()
        part[x] = fresh
        if x in split:
            inside = comp == comp[x]
            inside[x] = False
            sub = np.array(strong_components(fwd, inside.tolist()), np.int64)
            part[inside] = fresh + 1 + sub[inside]
        label, k = _ranked_sources(part, src, dst, x)
        yield x, label, k


# ---------------------------------------------------------------------------------------
# 2-rootedness (paper §2.1)
# ---------------------------------------------------------------------------------------
#
# q is 2-reachable from Q = {r1, r2} if, after removing any one node x != q, some path
# still leads from Q \ {x} to q. A node set reaches every node of a digraph iff it meets
# every source strongly connected component. Hence Q is a 2-root set iff, for every node x,
# Q meets every source component of G - x (x itself lies in none of them). We compute the
# source components of the n graphs G - x once (the strong components of G, recomputed only
# for the nodes that may split theirs: see _removal_sources), and then look for a 2-set
# hitting all of them: one root must lie in the smallest such set, and for each candidate r1
# there (ascending), the admissible r2 follow from one vectorized comparison. Nodes with
# fewer than 2 in-neighbours come out as forced roots (a singleton source component of some
# G - x). The cost is those traversals plus O(n^2) per tried r1, whatever the number of pairs.


#: Above this many nodes, 2-rootedness is decided from one dominator tree when exactly two
#: nodes have fewer than 2 in-neighbours (they are then the only possible roots), and left
#: to the rank of L_s otherwise (:func:`two_roots` raises): the pair search holds an
#: ``n x n`` table (100 MB at 10,000 nodes) and takes ``O(n E)`` time.
PAIR_SEARCH_MAX = 2000

_UNDECIDED = ("2-rootedness is not decided combinatorially above " f"{PAIR_SEARCH_MAX} "
              "agents unless exactly 2 agents have fewer than 2 sensing in-neighbours (the "
              "forced roots); this graph of {n} agents has {k}")


def _worst_removal(n: int, src: NDArray[np.int64], dst: NDArray[np.int64],
                   q: list[int]) -> tuple[int, NDArray[np.int64]] | None:
    """The removal that cuts the most nodes off from the roots ``q`` and those nodes, or None
    when ``q`` 2-reaches every node; every node must be reachable from ``q``.

    With a source ``s`` feeding the roots, removing ``x`` cuts off exactly the nodes that
    ``x`` dominates from ``s``: the subtree of ``x`` in the dominator tree, without ``x``.
    """
    s = n  # the added source
    src2 = np.concatenate([src, np.full(len(q), s, np.int64)])
    dst2 = np.concatenate([dst, np.asarray(q, np.int64)])
    idom = np.array(immediate_dominators(adjacency(n + 1, src2, dst2),
                                         adjacency(n + 1, dst2, src2), s, [True] * (n + 1)))
    idom[s] = -1
    # subtree sizes: each node counts once on every dominator above it, nearest first
    size = np.zeros(n + 1, np.int64)
    depth = np.zeros(n + 1, np.int64)
    for v in range(n):  # depth by walking up to the nearest node of known depth
        chain = []
        u = v
        while u != s and depth[u] == 0:
            chain.append(u)
            u = int(idom[u])
        d = depth[u] if u != s else 0
        for w in reversed(chain):
            d += 1
            depth[w] = d
    for v in np.argsort(-depth[:n], kind="stable").tolist():  # deepest first
        if idom[v] != s:
            size[idom[v]] += size[v] + 1
    size[s] = 0
    x = int(np.argmax(size[:n]))
    if size[x] == 0:
        return None
    inside = np.zeros(n + 1, bool)
    inside[x] = True
    for v in np.argsort(depth[:n], kind="stable").tolist():  # shallowest first
        if idom[v] >= 0 and inside[idom[v]]:
            inside[v] = True
    inside[x] = False
    return x, np.flatnonzero(inside[:n])


def _worst_by_search(n: int, src: NDArray[np.int64], dst: NDArray[np.int64], q: list[int],
                     flow: Adjacency) -> tuple[int, NDArray[np.int64]] | None:
    """:func:`_worst_removal` by one search per removal (the reference, small graphs)."""
    worst: tuple[int, NDArray[np.int64]] | None = None
    for x, lab, kx in _removal_sources(n, src, dst):
        if np.all(np.isin(np.arange(kx), lab[q])):
            continue
        cut = np.flatnonzero(~reachable(flow, q, x))
        if worst is None or cut.size > worst[1].size:
            worst = (x, cut)
    return worst


def _flow(sensing: ArrayLike, n: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    edges = as_edges(n, sensing, "sensing")
    return edges[:, 1], edges[:, 0]  # row (i, j): information flows j -> i


def _pair_search(
    n: int, src: NDArray[np.int64], dst: NDArray[np.int64]
) -> tuple[tuple[int, int] | None, tuple[int, int]]:
    """Return ``(pair or None, best candidate pair)`` for 2-rootedness (``n >= 3``)."""
    label = np.empty((n, n), np.int8)  # label[x, v]: source component of G - x holding v
    k = np.empty(n, np.int64)
    for x, lab, kx in _removal_sources(n, src, dst):
        label[x] = np.minimum(lab, 2)
        k[x] = kx
    # smallest source set of any G - x: one root must be in it
    sizes = np.stack([(label == t).sum(1) for t in (0, 1)], 1).astype(float)
    sizes[np.arange(2)[None, :] >= k[:, None]] = np.inf
    x0, t0 = np.unravel_index(np.argmin(sizes), sizes.shape)
    # roots lie in the source components of G itself, unless G has a single one-node source
    # (then that node is one root and the other may be anywhere)
    label_g, k_g = source_components(n, src, dst)
    allowed = label_g >= 0
    if k_g == 1 and np.count_nonzero(allowed) == 1:
        allowed[:] = True
    candidates = np.flatnonzero((label[x0] == t0) & allowed)
    if candidates.size == 0:  # no valid pair; keep a best guess for the explanation
        candidates = np.flatnonzero(label[x0] == t0)
    best: tuple[int, tuple[int, int]] = (n + 2, (int(candidates[0]), int(candidates[0])))
    for r1 in candidates:
        t1 = label[:, r1].astype(np.int64)
        impossible = (k >= 3) | ((k == 2) & (t1 < 0))
        need = np.full(n, -1, np.int64)  # source label r2 must carry in row x (-1: none)
        need[(k == 1) & (t1 < 0)] = 0
        both = (k == 2) & (t1 >= 0)
        need[both] = 1 - t1[both]
        rows = np.flatnonzero(need >= 0)
        violations = int(impossible.sum()) + (label[rows] != need[rows, None]).sum(0)
        violations[~allowed] += 1  # outside the source components: never a valid root
        violations[r1] = n + 2
        r2 = int(np.argmin(violations))
        if violations[r2] < best[0]:
            lo, hi = sorted((int(r1), r2))
            best = (int(violations[r2]), (lo, hi))
        if violations[r2] == 0:
            return best[1], best[1]
    return None, best[1]


def two_roots(n: int, sensing: ArrayLike) -> tuple[int, int] | None:
    """A 2-set from which every other node is 2-reachable, or None (paper §2.1).

    Pure graph theory (no weights, no rank): node ``q`` is 2-reachable from ``Q`` if after
    removing any one node other than ``q`` some path leads from ``Q`` to ``q``; information
    flows ``j -> i`` along a sensing row ``(i, j)``.

    Parameters
    ----------
    n : int
        Number of nodes.
    sensing : array_like
        ``(E, 2)`` sensing rows ``(i, j)``.

    Returns
    -------
    tuple of int or None
        The roots ``(r1, r2)``, ``r1 < r2``, or None if the graph is not 2-rooted. Nodes
        with fewer than 2 in-neighbours are always among the returned roots; otherwise the
        first admissible pair in a deterministic search order is returned.

    Raises
    ------
    GraphError
        Above :data:`PAIR_SEARCH_MAX` nodes when fewer than 2 nodes have fewer than 2
        in-neighbours (no forced pair of roots): the pair search is quadratic there.

    Notes
    -----
    Cost: the source components of the ``n`` graphs ``G - x`` (:func:`_removal_sources`),
    then ``O(n^2)`` numpy work per candidate first root; see the module comment. Above
    :data:`PAIR_SEARCH_MAX` nodes with a forced pair of roots: one dominator tree, ``O(E)``
    in practice.
    """
    src, dst = _flow(sensing, n)
    if n < 2:
        return None
    if n == 2:
        return (0, 1)
    indeg = np.bincount(dst, minlength=n)
    few = np.flatnonzero(indeg < 2)
    if few.size > 2 or source_components(n, src, dst)[1] > 2:
        return None
    if few.size == 2 and n > PAIR_SEARCH_MAX:  # the roots are forced: one dominator tree
        q = [int(x) for x in few]
        if not reachable(adjacency(n, src, dst), q, -1).all():
            return None
        return (q[0], q[1]) if _worst_removal(n, src, dst, q) is None else None
    if n > PAIR_SEARCH_MAX:
        raise GraphError(_UNDECIDED.format(n=n, k=few.size))
    return _pair_search(n, src, dst)[0]


def decidable(n: int, sensing: ArrayLike) -> bool:
    """Whether :func:`two_roots` and :func:`explain_two_roots` answer for this graph: up to
    :data:`PAIR_SEARCH_MAX` nodes always, above it when at least 2 nodes have fewer than 2
    in-neighbours."""
    if n <= PAIR_SEARCH_MAX:
        return True
    _, dst = _flow(sensing, n)
    return int(np.count_nonzero(np.bincount(dst, minlength=n) < 2)) >= 2


def explain_two_roots(n: int, sensing: ArrayLike, roots: Sequence[int] | None = None) -> str | None:
    """Why the sensing graph is not 2-rooted, or None if it is.

    Parameters
    ----------
    n : int
        Number of nodes.
    sensing : array_like
        ``(E, 2)`` sensing rows ``(i, j)``.
    roots : sequence of int, optional
        Test this root set (e.g. the leaders) instead of searching for a pair.

    Returns
    -------
    str or None
        A message naming the cause, e.g. ``"sensing graph is not 2-rooted: removing node 2
        cuts nodes 3, 4, 5 off from the roots {0, 1}"``.

    Raises
    ------
    GraphError
        Without ``roots``, when the graph is not :func:`decidable`.
    """
    src, dst = _flow(sensing, n)
    if roots is None:
        found = _search_roots(n, src, dst)
        if found is None or isinstance(found, str):
            return None if found is None else _NOT_2_ROOTED + found
        q, tail = found
    else:
        q = sorted({int(r) for r in roots})
        if any(not 0 <= r < n for r in q):
            raise ValueError(f"roots {q} outside [0, {n})")
        tail = ""
    why = _cut_by_removal(n, src, dst, q)
    return None if why is None else _NOT_2_ROOTED + why + tail


_NOT_2_ROOTED = "sensing graph is not 2-rooted: "


def _search_roots(n: int, src: NDArray[np.int64], dst: NDArray[np.int64]
                  ) -> str | tuple[list[int], str] | None:
    """None when some pair of roots works; else why none can (a message), or the best pair
    to explain with and the note that goes after the explanation."""
    if n < 2:
        return f"a formation needs at least 2 agents, got n = {n}"
    if n == 2:
        return None
    indeg = np.bincount(dst, minlength=n)
    few = np.flatnonzero(indeg < 2)
    if few.size > 2:
        zero, one = few[indeg[few] == 0], few[indeg[few] == 1]
        parts = []
        if zero.size:
            parts.append(f"{_nodes_word(zero)} {'senses' if zero.size == 1 else 'sense'} nobody")
        if one.size:
            parts.append(
                f"{_nodes_word(one)} {'senses' if one.size == 1 else 'sense'} exactly one agent"
            )
        return (", ".join(parts) + ", but at most 2 agents (the roots) may have fewer than 2 "
                "sensing in-neighbours")
    label, k = source_components(n, src, dst)
    if k > 2:
        groups = "; ".join("{" + fmt_nodes(np.flatnonzero(label == t)) + "}" for t in range(k))
        return (f"{k} groups of agents sense nobody outside their group ({groups}); 2 roots "
                "cannot reach all of them")
    if few.size == 2 and n > PAIR_SEARCH_MAX:
        return [int(x) for x in few], ""
    if n > PAIR_SEARCH_MAX:
        raise GraphError(_UNDECIDED.format(n=n, k=few.size))
    pair, best = _pair_search(n, src, dst)
    if pair is not None:
        return None
    q = list(best)
    tail = "" if few.size == 2 else f" (no pair works; {{{fmt_nodes(q)}}} is the best pair)"
    return q, tail


def _cut_by_removal(n: int, src: NDArray[np.int64], dst: NDArray[np.int64],
                    q: list[int]) -> str | None:
    """Which nodes the roots ``q`` do not reach, at all or once some node is removed (the
    removal that cuts the most), or None when they 2-reach every node."""
    roots_txt = f"the roots {{{fmt_nodes(q)}}}" if len(q) > 1 else f"the root {q[0]}"
    flow = adjacency(n, src, dst)
    seen = reachable(flow, q, -1)
    if not seen.all():
        return f"{_nodes_word(np.flatnonzero(~seen))} cannot be reached from {roots_txt} at all"
    worst = (_worst_removal(n, src, dst, q) if n > PAIR_SEARCH_MAX
             else _worst_by_search(n, src, dst, q, flow))
    if worst is None:
        return None
    x, cut = worst
    if x in q:
        others = [r for r in q if r != x]
        where = (f"the other root {others[0]}" if len(others) == 1
                 else f"the roots {{{fmt_nodes(others)}}}")
        return f"removing root {x} cuts {_nodes_word(cut)} off from {where}"
    return f"removing node {x} cuts {_nodes_word(cut)} off from {roots_txt}"


# ---------------------------------------------------------------------------------------
# Complex weights and L_s
# ---------------------------------------------------------------------------------------
