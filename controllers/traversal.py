"""Traversals of a directed graph given as adjacency lists: strong components (Tarjan),
immediate dominators (Cooper, Harvey and Kennedy) and reachability.

Plain Python over lists, one pass over the edges each: the graphs of a scenario have at most
a few thousand nodes, and importing scipy.sparse.csgraph would cost ``rectform validate``
more than these traversals take. Pure Python + numpy: no simulator imports.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = ["Adjacency", "adjacency", "immediate_dominators", "reachable", "strong_components"]


class Adjacency(NamedTuple):
    """Compressed rows: the successors of ``v`` are ``succ[start[v]:start[v + 1]]``."""

    start: list[int]
    succ: list[int]


def adjacency(n: int, src: NDArray[np.int64], dst: NDArray[np.int64]) -> Adjacency:
    """The edges ``src[e] -> dst[e]`` over ``n`` nodes, each node's successors in edge order."""
    order = np.argsort(src, kind="stable")
    start = np.zeros(n + 1, np.int64)
    np.cumsum(np.bincount(src, minlength=n), out=start[1:])
    return Adjacency(start.tolist(), dst[order].tolist())


def strong_components(adj: Adjacency, inside: list[bool]) -> list[int]:
    """Strong components of the subgraph on the nodes ``v`` with ``inside[v]``.

    Returns ``comp``: ``comp[v]`` numbers the component of ``v`` (in the order Tarjan's
    algorithm completes them), ``-1`` outside the subgraph.
    """
    start, succ = adj
    n = len(inside)
    comp = [-1] * n
    index = [0] * n  # visiting order from 1; 0: not visited
    low = [0] * n
    stack: list[int] = []  # visited nodes without a component: Tarjan's stack
    count = ncomp = 0
    for root in range(n):
        if not inside[root] or index[root]:
            continue
        count += 1
        index[root] = low[root] = count
        stack.append(root)
        work = [(root, start[root])]  # the DFS path: node, next edge to look at
        while work:
            v, e = work[-1]
            end = start[v + 1]
            while e < end:
                w = succ[e]
                e += 1
                if not inside[w]:
                    continue
                if not index[w]:
                    work[-1] = (v, e)
                    count += 1
                    index[w] = low[w] = count
                    stack.append(w)
                    work.append((w, start[w]))
                    break
                if comp[w] < 0 and index[w] < low[v]:  # w is on the stack
                    low[v] = index[w]
            else:
                work.pop()
                if work and low[v] < low[work[-1][0]]:
                    low[work[-1][0]] = low[v]
                if low[v] == index[v]:
                    while True:
                        w = stack.pop()
                        comp[w] = ncomp
                        if w == v:
                            break
                    ncomp += 1
    return comp


def _postorder(adj: Adjacency, root: int, inside: list[bool]) -> list[int]:
    """The nodes reachable from ``root`` inside the subgraph, in DFS postorder."""
    start, succ = adj
    seen = [False] * len(inside)
    seen[root] = True
    post: list[int] = []
    work = [(root, start[root])]
    while work:
        v, e = work[-1]
        end = start[v + 1]
        while e < end:
            w = succ[e]
            e += 1
            if inside[w] and not seen[w]:
                seen[w] = True
                work[-1] = (v, e)
                work.append((w, start[w]))
                break
        else:
            work.pop()
            post.append(v)
    return post


def immediate_dominators(adj: Adjacency, pred: Adjacency, root: int,
                         inside: list[bool]) -> list[int]:
    """Immediate dominators from ``root`` in the subgraph on the nodes ``inside``.

    ``pred`` holds the same edges reversed. Returns ``idom``: ``idom[v]`` is the last node
    other than ``v`` that every path from ``root`` to ``v`` passes through, ``idom[root] =
    root``, ``-1`` for nodes not reachable from ``root`` (Cooper, Harvey and Kennedy, "A
    simple, fast dominance algorithm", 2001).
    """
    post = _postorder(adj, root, inside)
    number = [0] * len(inside)
    for k, v in enumerate(post):
        number[v] = k
    idom = [-1] * len(inside)
    idom[root] = root
    changed = True
    while changed:
        changed = False
        for v in reversed(post[:-1]):  # reverse postorder without the root (last)
            new = -1
            for p in pred.succ[pred.start[v]:pred.start[v + 1]]:
                if idom[p] < 0:  # not processed yet, or outside
                    continue
                if new < 0:
                    new = p
                    continue
                a = p
                while a != new:  # the nearest common dominator of a and new
                    while number[a] < number[new]:
                        a = idom[a]
                    while number[new] < number[a]:
                        new = idom[new]
            if idom[v] != new:
                idom[v] = new
                changed = True
    return idom


def reachable(adj: Adjacency, roots: Iterable[int], blocked: int) -> NDArray[np.bool_]:
    """The nodes reachable from ``roots`` on paths that avoid node ``blocked`` (``-1``:
    none); ``blocked`` itself counts as reached."""
    start, succ = adj
    seen = [False] * (len(start) - 1)
    if blocked >= 0:
        seen[blocked] = True
    todo = [r for r in roots if not seen[r]]
    for r in todo:
        seen[r] = True
    k = 0
    while k < len(todo):
        v = todo[k]
        k += 1
        for w in succ[start[v]:start[v + 1]]:
            if not seen[w]:
                seen[w] = True
                todo.append(w)
    return np.array(seen, bool)
