"""pymunk's two broad phases on the swarm's boxes: its default bounding-box tree against its
spatial hash (``Space.use_spatial_hash``), for the bodies' step and for the audit's probe.

    python benchmarks/bench_broadphase.py [--sizes 10000 100000] [--rounds 7]

The boxes of ``sim.pipeline.bench.RING`` (0.6 x 0.3, 1 m apart on a circle), coasting at
0.3 m/s rms in random directions; per size, both indexes in the same process, rounds
interleaved: one control step of the bodies (its substeps) and one clearance probe. Figures:
the medians of the rounds, each index's growth exponent between consecutive sizes, and
whether the hash gives the tree's poses and clearances bit for bit.
"""

from __future__ import annotations

# First, as in a run: numpy's and numba's CPU target (controllers/determinism.py).
import controllers  # noqa: F401

# isort: split
import argparse
import itertools
import math
import time

import numpy as np

from controllers.composite import Rectangles
from sim.pipeline.bench import DT, SUBSTEPS
from sim.world.space import World

INDEXES = ("tree", "hash")


def world(n: int, index: str) -> World:
    """The ring of n boxes in a world whose two spaces use ``index``; the hash's cells
    are the box's diagonal, ten per box (pymunk's advice)."""
    th = 2 * math.pi * np.arange(n) / n
    p = n / (2 * math.pi) * np.exp(1j * th)
    rng = np.random.default_rng(0)
    v = 0.3 * (rng.standard_normal(n) + 1j * rng.standard_normal(n)) / math.sqrt(2)
    w = World(p, th + math.pi / 2, v, np.full(n, 0.6), np.full(n, 0.3), np.ones(n),
              Rectangles(), clearance_radius=0.3)
    if index == "hash":
        for space in (w.space, w._probe.space):
            space.use_spatial_hash(math.hypot(0.6, 0.3), 10 * n)
    return w


def measure(n: int, rounds: int) -> dict[str, float | bool]:
    """Median seconds of a control step and of a probe with each index, and whether the two
    agree bit for bit."""
    worlds = {k: world(n, k) for k in INDEXES}
    seconds: dict[str, list[float]] = {f"{k} {s}": [] for k in INDEXES for s in ("step", "probe")}
    same = True
    for _ in range(rounds):
        got = []
        for k, w in worlds.items():
            t0 = time.perf_counter()
            w.step(np.zeros(n, complex), DT, SUBSTEPS)
            t1 = time.perf_counter()
            p, phi, _, _ = w.state()
            c = w.clearance(p, phi)
            t2 = time.perf_counter()
            seconds[f"{k} step"].append(t1 - t0)
            seconds[f"{k} probe"].append(t2 - t1)
            got.append((p, phi, c.i, c.j, c.d))
        same &= all(np.array_equal(a, b) for a, b in zip(*got, strict=True))
    return {"n": n, "same": same} | {k: float(np.median(x)) for k, x in seconds.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10000, 100000])
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args()
    rows = [measure(n, args.rounds) for n in args.sizes]
    keys = [k for k in rows[0] if k not in ("n", "same")]
    print(f"median seconds of {args.rounds} rounds (control step = {SUBSTEPS} substeps)")
    print(f"{'N':>7} " + " ".join(f"{k:>11}" for k in keys) + "  hash = tree bit for bit")
    for r in rows:
        print(f"{r['n']:>7} " + " ".join(f"{r[k]:11.4g}" for k in keys) + f"  {r['same']}")
    for a, b in itertools.pairwise(rows):
        print(f"growth exponent {a['n']} -> {b['n']}: " + ", ".join(
            f"{k} {math.log(b[k] / a[k]) / math.log(b['n'] / a['n']):.2f}" for k in keys))


if __name__ == "__main__":
    main()
