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


def swap(params: Mapping[str, Any], rng: np.random.Generator) -> Layout:
    """A polygon whose start has ``swaps`` disjoint pairs of neighbours exchanged: each such
    pair must pass head-on. (Neighbours, not opposite vertices: the start's projection on
    the formation, where the linear law ends, then keeps most of its size.)"""
    n = int(params["agents"])
    radius = float(params["radius"])
    scale = _uniform(rng, params["scale"])
    rotation = rng.uniform(-math.pi, math.pi)
    lo, hi = params["swaps"]
    k = int(rng.integers(lo, hi + 1))
    offset = int(rng.integers(n))
    order = np.arange(n)
    for a in rng.choice(n // 2, size=k, replace=False):
        i, j = (2 * a + offset) % n, (2 * a + 1 + offset) % n
        order[[i, j]] = order[[j, i]]
    beta = np.exp(2j * math.pi * np.arange(n) / n)
    p = scale * radius * np.exp(1j * rotation) * beta[order]
    p = p + params["noise"] * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    return Layout({"agents": _agents(p, _headings(rng, n), params["size"]),
                   "formation": {"polygon": {"radius": radius}},
                   "sensing": dict(params["sensing"])})


#: family name -> generator (the manifest's ``families`` name a subset, in their order).
GENERATORS: dict[str, Callable[[Mapping[str, Any], np.random.Generator], Layout]] = {
    "swap": swap,
}
