"""Cost of one composite controller step: microseconds per agent-step.

Agents on a unit grid (constant density), boxes 0.6 x 0.3, R_a = 0.6: row neighbours are
0.4 apart, so the avoidance term is active for those pairs (``sim.pipeline.bench.grid_controller``).
Run: ``python benchmarks/bench_controller.py [N ...]``.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from controllers.geometry import bounding_radius
from controllers.neighbours import candidate_pairs
from sim.pipeline.bench import GAINS, grid_controller


def measure(n: int, steps: int, repeats: int = 3) -> dict[str, float]:
    ctrl, p, phi = grid_controller(n)
    v = np.zeros(n, complex)
    ctrl.step(p, phi, v, 0.01)  # warm up
    radius = bounding_radius(ctrl.lengths, ctrl.widths)
    total = broad = np.inf
    for _ in range(repeats):  # min of repeats: the machine may be shared
        t0 = time.perf_counter()
        for _ in range(steps):
            ctrl.step(p, phi, v, 0.01)
        total = min(total, (time.perf_counter() - t0) / steps)
        t0 = time.perf_counter()
        for _ in range(steps):
            i, _j = candidate_pairs(p, radius, ctrl.cutoff)
        broad = min(broad, (time.perf_counter() - t0) / steps)
    _, diag = ctrl.step(p, phi, v, 0.01)
    return {"n": n, "us_per_agent_step": 1e6 * total / n, "step_ms": 1e3 * total,
            "broad_phase_share": broad / total, "pairs": len(i),
            "avoidance_pairs": int(np.sum(diag.pair_d < GAINS.R_a))}


def main(argv: list[str]) -> None:
    sizes = [int(a) for a in argv] or [10, 100, 1000]
    print(f"{'N':>6} {'us/agent-step':>14} {'step ms':>9} {'broad phase':>12} "
          f"{'pairs':>7} {'d<R_a':>6}")
    for n in sizes:
        r = measure(n, steps=max(20, 20000 // n))
        print(f"{r['n']:>6} {r['us_per_agent_step']:>14.2f} {r['step_ms']:>9.3f} "
              f"{100 * r['broad_phase_share']:>11.1f}% {r['pairs']:>7} "
              f"{r['avoidance_pairs']:>6}")


if __name__ == "__main__":
    main(sys.argv[1:])
