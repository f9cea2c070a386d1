"""The agents' and obstacles' arrays: explicit lists, the four generators, randomize draws."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controllers.composite import Rectangles
from controllers.geometry import bounding_radius, signed_distance
from sim.scenario.agents import (
    AgentSpec,
    FormationGenerator,
    GridGenerator,
    ObstacleSpec,
    RandomGenerator,
    RingGenerator,
)
from sim.scenario.errors import Where, fmt, g
from sim.scenario.fields import LIMIT
from sim.scenario.randomize import Draw

__all__ = ["PALETTE", "RANDOM_TRIES", "Bodies", "agents", "obstacles", "perturbed",
           "read_only"]

#: Colours of agents that give none (matplotlib's tab10).
PALETTE = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf",
)
#: Tries per agent of the ``random`` generator's rejection sampling.
RANDOM_TRIES = 2000

AgentsSpec = list[AgentSpec] | RingGenerator | GridGenerator | RandomGenerator | \
    FormationGenerator


@dataclass(frozen=True)
class Bodies:
    """The agents' initial state and shape, before they become a Setup."""

    p: NDArray[np.complex128]
    phi: NDArray[np.float64]
    v: NDArray[np.complex128]
    l: NDArray[np.float64]  # noqa: E741
    w: NDArray[np.float64]
    m: NDArray[np.float64]
    names: tuple[str, ...]
    colours: NDArray[np.uint8]
    explicit: bool  # given as a list (errors can name agents[i])


def read_only(a: NDArray[Any]) -> NDArray[Any]:
    """A read-only copy."""
    a = np.array(a, copy=True)
    a.flags.writeable = False
    return a


def _rgb(colour: str | tuple[int, int, int]) -> list[int]:
    if isinstance(colour, str):
        return [int(colour[i:i + 2], 16) for i in (1, 3, 5)]
    return list(colour)


def agents(spec: AgentsSpec, beta: NDArray[np.complex128], rng: np.random.Generator,
           at: Where) -> Bodies:
    """The agents of the ``agents:`` block (a generator draws from ``rng``)."""
    n = beta.size
    palette = np.array([[int(h[i:i + 2], 16) for i in (1, 3, 5)] for h in PALETTE], np.uint8)
    colours = palette[np.arange(n) % len(palette)]
    if isinstance(spec, list):
        for i, ag in enumerate(spec):
            if ag.colour is not None:
                colours[i] = _rgb(ag.colour)
        return Bodies(
            p=np.array([ag.pose[0] + 1j * ag.pose[1] for ag in spec], complex),
            phi=np.array([ag.pose[2] for ag in spec], float),
            v=np.array([ag.velocity[0] + 1j * ag.velocity[1] for ag in spec], complex),
            l=np.array([ag.size[0] for ag in spec], float),
            w=np.array([ag.size[1] for ag in spec], float),
            m=np.array([ag.mass for ag in spec], float),
            names=tuple(ag.name or f"a{i}" for i, ag in enumerate(spec)),
            colours=colours,
            explicit=True,
        )
    gen = spec
    k = np.arange(n)
    if gen.heading == "random":
        phi = rng.uniform(-np.pi, np.pi, n)
    else:
        phi = np.broadcast_to(np.asarray(gen.heading, float), (n,)).copy()
    l = np.full(n, gen.size[0])  # noqa: E741
    w = np.full(n, gen.size[1])
    p: NDArray[np.complex128]
    if isinstance(gen, RingGenerator):
        ring = complex(*gen.centre) + gen.radius * np.exp(2j * np.pi * k / n)
        p = ring.astype(np.complex128, copy=False)  # the stubs say complexfloating[Any]
    elif isinstance(gen, GridGenerator):
        sx, sy = gen.spacing
        p = complex(*gen.origin) + (k % gen.cols) * sx + 1j * (k // gen.cols) * sy
    elif isinstance(gen, RandomGenerator):
        p = _place_random(gen, phi, l, w, rng, at)
    else:
        p = gen.scale * np.exp(1j * gen.rotation) * beta + complex(*gen.offset)
    p = np.asarray(p, complex)
    if gen.noise > 0:
        p = p + gen.noise * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    for i, j in gen.swap:
        p[[i, j]] = p[[j, i]]
    return Bodies(
        p=p, phi=phi, v=np.full(n, complex(*gen.velocity)), l=l, w=w, m=np.full(n, gen.mass),
        names=tuple(f"a{i}" for i in range(n)), colours=colours, explicit=False,
    )


def _place_random(gen: RandomGenerator, phi: NDArray[np.float64], l: NDArray[np.float64],  # noqa: E741
                  w: NDArray[np.float64], rng: np.random.Generator, at: Where
                  ) -> NDArray[np.complex128]:
    """Seeded rejection sampling: agent k's centre is uniform in the region, redrawn until
    its signed distance to every placed agent is >= min_gap (and > 0)."""
    n = phi.size
    xmin, ymin, xmax, ymax = gen.region
    r = bounding_radius(l, w)
    p = np.zeros(n, complex)
    batch = 64
    for k in range(n):
        placed = False
        for _ in range(RANDOM_TRIES // batch):
            c = rng.uniform(xmin, xmax, batch) + 1j * rng.uniform(ymin, ymax, batch)
            if k == 0:
                p[0], placed = c[0], True
                break
            # bounding circles decide most candidates; the exact distance the near ones
            gap = np.abs(c[:, None] - p[None, :k]) - r[k] - r[None, :k]  # (batch, k)
            bs, js = np.nonzero(gap < gen.min_gap + 1e-12)
            ok = np.ones(batch, bool)
            if bs.size:
                sd, _ = signed_distance(c[bs], phi[k], l[k], w[k], p[js], phi[js], l[js], w[js])
                sd = np.atleast_1d(sd)
                ok[bs[(sd < gen.min_gap) | (sd <= 0)]] = False
            if ok.any():
                p[k], placed = c[np.argmax(ok)], True
                break
        if not placed:
            raise at.error(("agents", "region"), f"got {fmt(list(gen.region))}: could not place "
                           f"agent {k} of {n} with min_gap {fmt(gen.min_gap)} in "
                           f"{RANDOM_TRIES} tries; allowed: a region with room for {n} agents "
                           "(larger region, fewer agents or a smaller min_gap)", "generator")
    return p


def obstacles(specs: list[ObstacleSpec]) -> tuple[Rectangles, tuple[str, ...]]:
    """The obstacles' rectangles (read-only) and names."""
    rect = Rectangles(
        c=read_only(np.array([complex(*o.centre) for o in specs], complex)),
        phi=read_only(np.array([o.heading for o in specs], float)),
        l=read_only(np.array([o.size[0] for o in specs], float)),
        w=read_only(np.array([o.size[1] for o in specs], float)),
    )
    return rect, tuple(o.name or f"o{k}" for k, o in enumerate(specs))


def perturbed(nominal: Bodies, d: Draw, at: Where) -> Bodies:
    """The agents moved, turned and resized by one ``randomize:`` draw."""
    l = nominal.l * d.size[:, 0]  # noqa: E741
    w = nominal.w * d.size[:, 1]
    bad = np.flatnonzero(~((l > 0) & (w > 0) & (l <= LIMIT) & (w <= LIMIT)))
    if bad.size:
        i = int(bad[0])
        raise at.error(("randomize", "size"), f"drew factors {fmt(d.size[i].tolist())} for "
                       f"agent {i}: size [{g(l[i])}, {g(w[i])}]; allowed: factors > 0",
                       "size")
    return Bodies(p=nominal.p + d.position, phi=nominal.phi + d.heading,
                  v=nominal.v + d.velocity, l=l, w=w, m=nominal.m, names=nominal.names,
                  colours=nominal.colours, explicit=nominal.explicit)
