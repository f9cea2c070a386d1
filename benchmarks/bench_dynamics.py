"""What a dynamics model costs the world's step: the unicycle (a substep hook that reads the
bodies, removes the slip, scales the wheels and rewrites velocities and wrench) against the
double integrator (one force write per control step).

    python benchmarks/bench_dynamics.py [--sizes 10 100 1000] [--rounds 7]

Per size, both worlds in the same process, rounds interleaved: boxes 0.6 x 0.3 on a grid
3 m apart (no contact), ``state()`` then one control step of ``SUBSTEPS`` substeps under a
small random command. Figures: the fastest round's microseconds per control step of each
model and their ratio.
"""

from __future__ import annotations

import argparse
import time
from functools import partial

import numpy as np

from controllers.composite import Rectangles
from sim.pipeline.bench import DT, SUBSTEPS
from sim.world.dynamics.base import Dynamics
from sim.world.dynamics.double_integrator import DoubleIntegrator
from sim.world.dynamics.unicycle import Unicycle
from sim.world.space import World

FIGURES = {"projection": 0.1, "wheel_radius": 0.05, "wheel_base": 0.3, "max_wheel_speed": 20.0,
           "max_speed": 1.0, "max_angular_speed": 6.0, "max_force": np.inf,
           "max_torque": np.inf}


def world(n: int, model: type[Dynamics]) -> World:
    """n boxes on a grid, driven by ``model``."""
    cols = int(np.ceil(np.sqrt(n)))
    k = np.arange(n)
    p = 3.0 * ((k % cols) + 1j * (k // cols))
    limits = {key: np.full(n, x) for key, x in FIGURES.items()}
    return World(p, np.zeros(n), np.zeros(n, complex), np.full(n, 0.6), np.full(n, 0.3),
                 np.ones(n), Rectangles(), clearance_radius=0.6,
                 dynamics=partial(model, limits=limits))


def measure(n: int, rounds: int) -> dict[str, float]:
    """Fastest round's seconds per control step of each model."""
    rng = np.random.default_rng(0)
    u = 0.01 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    worlds = {"double_integrator": world(n, DoubleIntegrator), "unicycle": world(n, Unicycle)}
    steps = max(20, 2000 // n)
    best = dict.fromkeys(worlds, np.inf)
    for _ in range(rounds):
        for name, w in worlds.items():
            t0 = time.perf_counter()
            for _ in range(steps):
                w.state()
                w.step(u, DT, SUBSTEPS)
            best[name] = min(best[name], (time.perf_counter() - t0) / steps)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10, 100, 1000])
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args()
    print(f"us per control step ({SUBSTEPS} substeps), fastest of {args.rounds} rounds")
    print(f"{'N':>6} {'double_int':>11} {'unicycle':>10} {'ratio':>7}")
    for n in args.sizes:
        b = measure(n, args.rounds)
        di, uni = b["double_integrator"], b["unicycle"]
        print(f"{n:>6} {1e6 * di:>11.1f} {1e6 * uni:>10.1f} {uni / di:>7.2f}")


if __name__ == "__main__":
    main()
