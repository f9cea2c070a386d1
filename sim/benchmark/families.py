"""The seeded generators of the benchmark's families: one function per family, from its
manifest parameters and a random generator to the agents, formation and graphs of one
start (docs/benchmark.md, "Families").

A generator returns a :class:`Layout`, the family's part of a scenario document; the
suite (:mod:`sim.benchmark.suite`) adds the gains, timing, robot, tier and expectations.
Every number is rounded to :data:`DIGITS` decimals, so the exported YAML is short and the
document the suite runs is the one the file holds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["DIGITS", "GENERATORS", "Layout"]

#: Decimals of every generated coordinate (0.1 um: far below any tolerance).
DIGITS = 7


@dataclass(frozen=True)
class Layout:
    """One family's draw: its part of the scenario document and how it is judged.

    ``document`` holds ``agents``, ``formation``, ``sensing`` and, where the family has
    them, ``obstacles``, ``leaders``, ``initial`` and ``gains`` overrides; ``judge_after``
    the time (s) before which the formation is not judged (None: from the start).
    """

    document: dict[str, Any]
    judge_after: float | None = None
    protected: tuple[int, ...] = field(default=())  # agents a fault may not strike


def _r(x: float) -> float:
    return round(float(x), DIGITS)


def _agents(p: np.ndarray, phi: np.ndarray, size: Any) -> list[dict[str, Any]]:
    per_agent = isinstance(size, list) and bool(size) and isinstance(size[0], list)
    sizes = size if per_agent else [size] * len(p)
    return [{"pose": [_r(z.real), _r(z.imag), _r(h)], "size": [float(s[0]), float(s[1])]}
            for z, h, s in zip(p, phi, sizes, strict=True)]


def _uniform(rng: np.random.Generator, bounds: Any) -> float:
    lo, hi = (bounds, bounds) if isinstance(bounds, int | float) else bounds
    return float(rng.uniform(lo, hi))


def _headings(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(-math.pi, math.pi, n)


def _noise(rng: np.random.Generator, sigma: float, n: int) -> np.ndarray:
    return sigma * (rng.standard_normal(n) + 1j * rng.standard_normal(n))


def _count(rng: np.random.Generator, bounds: Any) -> int:
    lo, hi = bounds
    return int(rng.integers(lo, hi + 1))


def _swapped(rng: np.random.Generator, pairs: list[tuple[int, int]], k: int) -> np.ndarray:
    """A permutation that exchanges ``k`` of ``pairs``, drawn without replacement."""
    k = min(k, len(pairs))
    order = np.arange(1 + max(max(pq) for pq in pairs))
    for m in rng.choice(len(pairs), size=k, replace=False):
        i, j = pairs[m]
        order[[i, j]] = order[[j, i]]
    return order


def _neighbours(n: int, offset: int = 0) -> list[tuple[int, int]]:
    """The disjoint pairs of neighbours of an n-gon, starting at vertex ``offset``."""
    return [((2 * a + offset) % n, (2 * a + 1 + offset) % n) for a in range(n // 2)]


def _polygon(n: int) -> np.ndarray:
    return np.exp(2j * math.pi * np.arange(n) / n)


def swap(params: Mapping[str, Any], rng: np.random.Generator) -> Layout:
    """A polygon whose start has ``swaps`` disjoint pairs of neighbours exchanged: each such
    pair must pass head-on. (Neighbours, not opposite vertices: the start's projection on
    the formation, where the linear law ends, then keeps most of its size.)"""
    n = int(params["agents"])
    radius = float(params["radius"])
    scale = _uniform(rng, params["scale"])
    rotation = rng.uniform(-math.pi, math.pi)
    k = _count(rng, params["swaps"])
    order = _swapped(rng, _neighbours(n, int(rng.integers(n))), k)
    p = scale * radius * np.exp(1j * rotation) * _polygon(n)[order]
    p = p + _noise(rng, float(params["noise"]), n)
    return Layout({"agents": _agents(p, _headings(rng, n), params["size"]),
                   "formation": {"polygon": {"radius": radius}},
                   "sensing": dict(params["sensing"])})


def _points(z: np.ndarray) -> dict[str, Any]:
    return {"points": [[_r(q.real), _r(q.imag)] for q in z]}


def crossing(params: Mapping[str, Any], rng: np.random.Generator) -> Layout:
    """Two groups of thin boxes, a column heading +x and a row heading +y, each starting
    ``distance`` before the crossing and ending as far beyond it: their lanes interleave
    in the middle, at right angles."""
    k = int(params["group"])
    d = _uniform(rng, params["distance"])
    lane = (np.arange(k) - (k - 1) / 2) * float(params["spacing"])
    rot = np.exp(1j * rng.uniform(-math.pi, math.pi))
    start = np.concatenate([-d + 1j * lane, lane - 1j * d]) * rot
    goal = np.concatenate([d + 1j * lane, lane + 1j * d]) * rot
    p = start + _noise(rng, float(params["noise"]), 2 * k)
    heading = np.concatenate([np.zeros(k), np.full(k, math.pi / 2)]) + np.angle(rot)
    heading = heading + float(params["heading_noise"]) * rng.standard_normal(2 * k)
    return Layout({"agents": _agents(p, heading, params["size"]), "formation": _points(goal),
                   "sensing": dict(params["sensing"])})


def dense(params: Mapping[str, Any], rng: np.random.Generator) -> Layout:
    """Boxes scattered at random over a disc barely larger than the formation (centres at
    least ``min_gap`` apart), each assigned the polygon vertex nearest its start (so the
    start's projection on the formation keeps its size)."""
    from scipy.optimize import linear_sum_assignment

    n = int(params["agents"])
    radius = float(params["radius"])
    disc = float(params["disc"]) * radius
    p: list[complex] = []
    while len(p) < n:
        z = complex(*rng.uniform(-disc, disc, 2))
        if abs(z) <= disc and all(abs(z - q) >= params["min_gap"] for q in p):
            p.append(z)
    start = np.array(p)
    beta = radius * _polygon(n) * np.exp(1j * rng.uniform(-math.pi, math.pi))
    _, slot = linear_sum_assignment(np.abs(start[:, None] - beta[None, :]) ** 2)
    order = np.argsort(slot)  # agent k starts at the point assigned to vertex k
    return Layout({"agents": _agents(start[order], _headings(rng, n), params["size"]),
                   "formation": {"points": [[_r(b.real / radius), _r(b.imag / radius)]
                                            for b in beta]},
                   "sensing": dict(params["sensing"])})


def corridor(params: Mapping[str, Any], rng: np.random.Generator) -> Layout:
    """A polygon drifting along +x at ``speed`` through a gap between two walls narrower
    than its width: it must thin out to pass and form again behind. It is judged from
    the time its centre is ``behind`` metres past the walls."""
    n = int(params["agents"])
    radius = float(params["radius"])
    gap = _uniform(rng, params["gap"])
    speed = float(params["speed"])
    x0 = -float(params["approach"])
    order = _swapped(rng, _neighbours(n), _count(rng, params["swaps"]))
    p = x0 + radius * _polygon(n)[order] + _noise(rng, float(params["noise"]), n)
    wall_l, wall_h = params["wall"]
    walls = [{"centre": [0.0, _r(sign * (gap + wall_h) / 2)], "size": [wall_l, wall_h],
              "name": f"wall_{name}"} for sign, name in ((1, "top"), (-1, "bottom"))]
    return Layout({"agents": _agents(p, np.zeros(n), params["size"]),
                   "formation": {"polygon": {"radius": radius}},
                   "sensing": dict(params["sensing"]), "obstacles": walls,
                   "initial": {"v_tilde": [speed, 0.0]}},
                  judge_after=_r((float(params["behind"]) - x0) / speed))


def obstacles(params: Mapping[str, Any], rng: np.random.Generator) -> Layout:
    """A polygon drifting along +x at ``speed`` through a field of rectangles drawn over
    ``field`` (x and y ranges), none within ``clear`` metres of a start."""
    n = int(params["agents"])
    radius = float(params["radius"])
    speed = float(params["speed"])
    x0 = -float(params["approach"])
    order = _swapped(rng, _neighbours(n), _count(rng, params["swaps"]))
    p = x0 + radius * _polygon(n)[order] + _noise(rng, float(params["noise"]), n)
    (xlo, xhi), (ylo, yhi) = params["field"]
    rects: list[dict[str, Any]] = []
    count = int(rng.integers(params["count"][0], params["count"][1] + 1))
    while len(rects) < count:
        c = complex(rng.uniform(xlo, xhi), rng.uniform(ylo, yhi))
        size = [_r(_uniform(rng, params["obstacle_size"])) for _ in range(2)]
        reach = math.hypot(*size) / 2 + float(params["clear"])
        if min(abs(c - q) for q in p) > reach and all(
                abs(c - complex(*o["centre"])) > reach + math.hypot(*o["size"]) / 2
                for o in rects):
            rects.append({"centre": [_r(c.real), _r(c.imag)], "size": size,
                          "heading": _r(rng.uniform(0, math.pi))})
    return Layout({"agents": _agents(p, _headings(rng, n), params["size"]),
                   "formation": {"polygon": {"radius": radius}},
                   "sensing": dict(params["sensing"]), "obstacles": rects,
                   "initial": {"v_tilde": [speed, 0.0]}})


def mixed(params: Mapping[str, Any], rng: np.random.Generator) -> Layout:
    """A swap start (:func:`swap`) whose boxes each have their own length and aspect
    ratio, drawn from ``length`` and ``aspect``."""
    n = int(params["agents"])
    layout = swap(params, rng)
    (l_lo, l_hi), (a_lo, a_hi) = params["length"], params["aspect"]
    lengths = rng.uniform(l_lo, l_hi, n)
    aspects = rng.uniform(a_lo, a_hi, n)
    for agent, length, aspect in zip(layout.document["agents"], lengths, aspects, strict=True):
        agent["size"] = [_r(length), _r(length / aspect)]
    return layout


def leader(params: Mapping[str, Any], rng: np.random.Generator) -> Layout:
    """Two leaders carry the polygon along a path of ``legs`` straight legs at ``speed``
    (each turning by up to ``turn`` radians) for the share ``moving`` of the time limit,
    then hold; the followers start scattered around the leaders' start, a pair of them
    swapped, and must take their places and keep them."""
    n = int(params["agents"])
    radius = float(params["radius"])
    beta = radius * _polygon(n)
    speed, duration = float(params["speed"]), float(params["time_limit"])
    legs = int(params["legs"])
    heading = start_heading = rng.uniform(-math.pi, math.pi)
    offsets, t_leg, at = [0j], float(params["moving"]) * duration / legs, 0j
    for _ in range(legs):
        at = at + speed * t_leg * np.exp(1j * heading)
        offsets.append(at)
        heading += rng.uniform(-1.0, 1.0) * float(params["turn"])
    order = np.arange(n)
    order[2:] = _swapped(rng, [(k, k + 1) for k in range(2, n - 1, 2)],
                         _count(rng, params["swaps"]))[2:]
    p = beta[order] * float(_uniform(rng, params["scale"]))
    p[:2] = beta[:2]
    p[2:] += _noise(rng, float(params["noise"]), n - 2)
    leaders = [{"agent": k, "trajectory": {"kind": "waypoints", "points": [
        [_r(i * t_leg), _r((beta[k] + o).real), _r((beta[k] + o).imag)]
        for i, o in enumerate(offsets)]}} for k in (0, 1)]
    phi = _headings(rng, n)
    phi[:2] = start_heading  # the leaders face their first leg
    return Layout({"agents": _agents(p, phi, params["size"]),
                   "formation": {"polygon": {"radius": 1.0}},
                   "sensing": {"in_neighbours": [[], [], *([[0, 1]] * (n - 2))]},
                   "leaders": leaders}, protected=(0, 1))


def stretch(params: Mapping[str, Any], rng: np.random.Generator) -> Layout:
    """A polygon so wide that its longest links start about ``link`` metres long (R_m is
    6 m) and spreading at ``spread`` m/s: without maintenance (eq. 7) links are lost."""
    n = int(params["agents"])
    order = _swapped(rng, _neighbours(n), _count(rng, params["swaps"]))
    # the longest link of circulant [1, 2]: two vertices apart (links are measured between
    # centres)
    chord = 2 * math.sin(2 * math.pi / n)
    size = params["size"]
    reach = _uniform(rng, params["link"])
    rho = reach / chord
    rot = np.exp(1j * rng.uniform(-math.pi, math.pi))
    p = rho * rot * _polygon(n)[order] + _noise(rng, float(params["noise"]), n)
    v = _uniform(rng, params["spread"]) * rot * _polygon(n)[order]
    agents = _agents(p, _headings(rng, n), size)
    for agent, vk in zip(agents, v, strict=True):
        agent["velocity"] = [_r(vk.real), _r(vk.imag)]
    return Layout({"agents": agents, "formation": {"polygon": {"radius": float(params["radius"])}},
                   "sensing": dict(params["sensing"])})


def swarm(params: Mapping[str, Any], rng: np.random.Generator) -> Layout:
    """A noisy ``rows`` x ``cols`` grid with a share ``swap_share`` of its horizontal
    neighbour pairs exchanged, on the lattice's hierarchical sensing graph."""
    rows, cols = int(params["rows"]), int(params["cols"])
    n = rows * cols
    spacing = float(params["spacing"])
    k = np.arange(n)
    grid = spacing * ((k % cols) + 1j * (k // cols))
    pairs = [(r * cols + c, r * cols + c + 1) for r in range(rows) for c in range(1, cols - 1, 3)]
    share = float(params["swap_share"])
    order = _swapped(rng, pairs, _count(rng, [round(share * len(pairs))] * 2))
    order = np.concatenate([order, np.arange(len(order), n)])
    p = grid[order] + _noise(rng, float(params["noise"]), n)
    return Layout({"agents": _agents(p, _headings(rng, n), params["size"]),
                   "formation": {"grid": {"cols": cols, "spacing": [spacing, spacing]}},
                   "sensing": {"bisection": {"cols": cols}}})


#: family name -> generator (the manifest's ``families`` name a subset, in their order).
GENERATORS: dict[str, Callable[[Mapping[str, Any], np.random.Generator], Layout]] = {
    "swap": swap, "crossing": crossing, "dense": dense, "corridor": corridor,
    "obstacles": obstacles, "mixed": mixed, "leader": leader, "stretch": stretch,
    "swarm": swarm, "swarm_1000": swarm,
}
