"""Cost of the predicted latency margin (``controllers.delay.delay_margin``) against n.

An irregular ring (circulant sensing N_i+ = {i+1, i+2}, beta on a circle with 10 % radial
noise, alpha = 1.5x the bound), dt = 0.01 s, 10 substeps. The reference is one eigenvalue
problem of the same size (n - 2, complex) in the same process: the sweep costs that many
of them. Run: ``python benchmarks/bench_margins.py [N ...]`` (default 100 250 500).
"""

from __future__ import annotations

# First, as in a run: numpy's and numba's CPU target (controllers/determinism.py).
import controllers  # noqa: F401

# isort: split
import sys
import time

import numpy as np

from controllers.delay import delay_margin, reduced_pair
from controllers.formation import FormationLaw


def ring(n: int) -> FormationLaw:
    rng = np.random.default_rng(0)
    beta = np.exp(2j * np.pi * np.arange(n) / n) * (1 + 0.1 * rng.standard_normal(n))
    sensing = [(i, (i + o) % n) for i in range(n) for o in (1, 2)]
    return FormationLaw.build(beta, sensing)


def measure(n: int) -> dict[str, float]:
    law = ring(n)
    C, B = reduced_pair(law)
    np.linalg.eigvals(B - C)  # warm up
    t0 = time.perf_counter()
    np.linalg.eigvals(B - C)
    eig = time.perf_counter() - t0
    t0 = time.perf_counter()
    m = delay_margin(law, 0.01, 10)
    total = time.perf_counter() - t0
    return {"n": n, "seconds": total, "eigensolves": total / eig, "tau": m.continuous,
            "sampled": m.sampled if m.sampled is not None else float("nan")}


def main(sizes: list[int]) -> None:
    print(f"{'n':>5} {'seconds':>9} {'x one eigensolve':>17} {'tau* (s)':>9} {'k* dt (s)':>10}")
    for n in sizes:
        r = measure(n)
        print(f"{r['n']:>5} {r['seconds']:>9.2f} {r['eigensolves']:>17.0f} {r['tau']:>9.4f} "
              f"{r['sampled']:>10.2f}", flush=True)


if __name__ == "__main__":
    main([int(x) for x in sys.argv[1:]] or [100, 250, 500])
