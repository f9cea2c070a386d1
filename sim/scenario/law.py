"""The formation, the graphs and the leaders resolved into the :class:`FormationLaw` (eq. 4).

Each function checks what the schema cannot (counts against the number of agents, indices,
repeated edges, 2-rootedness, the alpha bound of docs/paper.md §3) and names the field.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from controllers.bisection import bisection_rows
from controllers.formation import AUTO_ALPHA_FACTOR, FormationLaw
from controllers.graph import GraphError
from sim.scenario.errors import FieldPath, ScenarioError, Where, agent_index, dotted, fmt, g
from sim.scenario.graphs import CommunicationSpec, FormationSpec, SensingSpec
from sim.scenario.leaders import LeaderSpec

__all__ = ["beta", "communication", "formation_law", "leader_indices", "links", "sensing"]


def beta(f: FormationSpec, n: int, at: Where) -> NDArray[np.complex128]:
    """The desired formation, one point per agent."""
    k = np.arange(n)
    if f.points is not None:
        if len(f.points) != n:
            raise at.error(("formation", "points"), f"got {len(f.points)} points; allowed: "
                           f"one point per agent ({n}, as in agents)", "count")
        b = np.array([x + 1j * y for x, y in f.points], complex)
        _, first, counts = np.unique(b, return_index=True, return_counts=True)
        if np.any(counts > 1):
            dup = np.flatnonzero(b == b[first[np.argmax(counts > 1)]])
            raise at.error(("formation", "points", int(dup[1])),
                           f"got {fmt(list(f.points[dup[1]]))}, the same point as "
                           f"formation.points[{dup[0]}]; allowed: distinct points", "formation")
        return b
    if f.polygon is not None:
        return (f.polygon.radius * np.exp(2j * np.pi * k / n)).astype(np.complex128, copy=False)
    assert f.grid is not None
    sx, sy = f.grid.spacing
    grid = (k % f.grid.cols) * sx + 1j * (k // f.grid.cols) * sy
    return grid.astype(np.complex128, copy=False)  # numpy's stubs type x + 1j y as float


def _sorted_edges(rows: Sequence[tuple[int, int]]) -> NDArray[np.int64]:
    e = np.array(rows, np.int64).reshape(-1, 2)
    return e[np.lexsort((e[:, 1], e[:, 0]))]


def _check_edges(rows: Sequence[tuple[int, int]], paths: Sequence[FieldPath], n: int,
                 at: Where, verb: str, undirected: bool = False) -> None:
    seen: dict[tuple[int, int], FieldPath] = {}
    for (i, j), path in zip(rows, paths, strict=True):
        for m, x in enumerate((i, j)):
            if x >= n:
                sub = path if path[1] == "in_neighbours" else (*path, m)
                raise at.error(sub, f"got {x}; allowed: an agent index 0..{n - 1}", "graph")
        if i == j:
            raise at.error(path, f"got {fmt([i, j])}: agent {i} {verb} itself; allowed: "
                           "two different agents", "graph")
        key = (min(i, j), max(i, j)) if undirected else (i, j)
        if key in seen:
            raise at.error(path, f"got {fmt([i, j])}, the same edge as {dotted(seen[key])}; "
                           "allowed: each edge once", "graph")
        seen[key] = path


def _circulant(offsets_given: list[int], n: int, at: Where) -> NDArray[np.int64]:
    offsets: dict[int, int] = {}
    for m, o in enumerate(offsets_given):
        r = o % n
        if r == 0 or r in offsets:
            why = "a multiple of n (a self-loop)" if r == 0 else \
                f"the same mod n as sensing.circulant[{offsets[r]}]"
            raise at.error(("sensing", "circulant", m), f"got {o}, {why} with n = {n}; "
                           "allowed: offsets distinct and nonzero mod n", "graph")
        offsets[r] = m
    return _sorted_edges([(i, (i + o) % n) for o in offsets for i in range(n)])


def _bisection(cols: int, n: int, at: Where) -> NDArray[np.int64]:
    if cols < 2 or n % cols or n // cols < 2:
        raise at.error(("sensing", "bisection", "cols"), f"got {cols} with {n} agents; allowed: "
                       "a divisor of the agent count, at least 2, that leaves at least 2 rows",
                       "graph")
    return bisection_rows(n // cols, cols)


def sensing(s: SensingSpec, n: int, at: Where) -> NDArray[np.int64]:
    """The sensing rows ``(i, j)`` (agent i senses agent j), sorted."""
    rows: list[tuple[int, int]] = []
    paths: list[FieldPath] = []
    if s.in_neighbours is not None:
        if len(s.in_neighbours) != n:
            raise at.error(("sensing", "in_neighbours"), f"got {len(s.in_neighbours)} lists; "
                           f"allowed: one list per agent ({n}, as in agents)", "count")
        for i, row in enumerate(s.in_neighbours):
            for m, j in enumerate(row):
                rows.append((i, j))
                paths.append(("sensing", "in_neighbours", i, m))
    elif s.edges is not None:
        rows = [(i, j) for i, j in s.edges]
        paths = [("sensing", "edges", k) for k in range(len(rows))]
    elif s.circulant is not None:
        return _circulant(s.circulant, n, at)
    else:
        assert s.bisection is not None
        return _bisection(s.bisection.cols, n, at)
    _check_edges(rows, paths, n, at, "senses")
    return _sorted_edges(rows)


def communication(c: CommunicationSpec | None, n: int, sens: NDArray[np.int64], at: Where
                  ) -> tuple[NDArray[np.int64] | None, NDArray[np.float64] | None]:
    """The communication rows (both directions, sorted) and their weights; None for the
    default (the law's undirected closure of sensing, a = 1)."""
    if c is None:
        return None, None
    weights: list[float]
    if c.edges is None:
        pairs = [(i, j) for i, j in np.unique(np.sort(sens, axis=1), axis=0).tolist()]
        assert not isinstance(c.weights, list)  # the model allows a list only with edges
        weights = [float(c.weights)] * len(pairs)
    else:
        pairs = [(i, j) for i, j in c.edges]
        _check_edges(pairs, [("communication", "edges", k) for k in range(len(pairs))],
                     n, at, "communicates with", undirected=True)
        weights = c.weights if isinstance(c.weights, list) else [c.weights] * len(pairs)
    rows = [(i, j) for i, j in pairs] + [(j, i) for i, j in pairs]
    a = np.array(list(weights) * 2, float)
    order = np.lexsort((np.array([r[1] for r in rows]), np.array([r[0] for r in rows]))) \
        if rows else np.zeros(0, np.int64)
    return np.array(rows, np.int64).reshape(-1, 2)[order], a[order]


def leader_indices(leaders: list[LeaderSpec] | None, names: Sequence[str],
                   at: Where) -> tuple[int, ...]:
    """The two leaders' agent indices (none without ``leaders:``), each given by its index
    or its name."""
    if leaders is None:
        return ()
    if len(leaders) != 2:
        raise at.error(("leaders",), f"got a list of {len(leaders)}; allowed: exactly "
                       "2 leaders (leader-follower mode) or none", "leaders")
    idx = tuple(agent_index(ld.agent, names, at, ("leaders", k, "agent"), "leaders")
                for k, ld in enumerate(leaders))
    if idx[0] == idx[1]:
        raise at.error(("leaders", 1, "agent"), f"got {leaders[1].agent!r}, the same agent "
                       "as leaders[0]; allowed: two different agents", "leaders")
    return idx


def formation_law(b: NDArray[np.complex128], sens: NDArray[np.int64],
                  comm: NDArray[np.int64] | None, a: NDArray[np.float64] | None,
                  alpha: float | Literal["auto"], leaders: tuple[int, ...],
                  ss: np.random.SeedSequence, at: Where) -> FormationLaw:
    """The law; a graph the law refuses is named as such, an alpha below the bound too."""
    def build(al: float | Literal["auto"]) -> FormationLaw:
        return FormationLaw.build(b, sens, comm=comm, a=a, alpha=al, leaders=leaders,
                                  rng=np.random.default_rng(ss))

    def graph_error(e: Exception) -> ScenarioError:
        text = str(e)
        path = ("communication",) if "communication" in text else (
            ("leaders",) if "leader" in text else ("sensing",))
        return at.error(path, f"{text}; allowed: a 2-rooted sensing graph whose formation "
                        "is reachable, and velocity consensus (docs/paper.md §3)", "graph")

    try:
        return build(alpha)
    except GraphError as e:
        raise graph_error(e) from None
    except (ValueError, np.linalg.LinAlgError) as e:
        if alpha == "auto":
            raise graph_error(e) from None
        try:  # the alpha, or the graph?
            bound = float(build("auto").alpha_bound)
        except (ValueError, np.linalg.LinAlgError) as e2:
            raise graph_error(e2) from None
        raise at.error(("gains", "alpha"), f"got {fmt(alpha)}; allowed: alpha > {g(bound)} "
                       "(the stability bound (sqrt(1 + 4 lambda_max(L^H L)) - 1) / 2, "
                       f"docs/paper.md §3; 'auto' gives {g(AUTO_ALPHA_FACTOR * bound)})",
                       "alpha") from None


def links(law: FormationLaw) -> NDArray[np.int64]:
    """The maintained pairs ``i < j``: the undirected union of sensing and communication."""
    return link_pairs(law.sensing, law.comm)


def link_pairs(sensing: NDArray[np.int64], comm: NDArray[np.int64] | None
               ) -> NDArray[np.int64]:
    """:func:`links` from the graphs (``comm`` None: the closure of sensing, no new pair)."""
    parts = [sensing] if comm is None else [sensing, comm]
    pairs = np.concatenate([np.asarray(x, np.int64).reshape(-1, 2) for x in parts])
    if pairs.size == 0:
        return np.zeros((0, 2), np.int64)
    return np.unique(np.sort(pairs, axis=1), axis=0).astype(np.int64)
