"""Cost of building a scenario (every check, the law, the prediction) as the swarm grows.

    python benchmarks/bench_build.py [--sizes 100 250 500 1000]

Prints seconds per build of a ring of n agents, 1 m apart (the rank and stability checks of
the n x n Laplacians are dense SVDs, O(n^3)), and the same for the prediction.
"""

from __future__ import annotations

import argparse
import math
import time

from sim.diagnose.prediction import predict
from sim.scenario import loads

TEMPLATE = """
name: ring_{n}
agents: {{generator: formation, count: {n}, size: [0.6, 0.3], heading: 0.0, scale: 1.0}}
formation: {{polygon: {{radius: {radius}}}}}
sensing: {{circulant: [1, 2]}}
gains: {{alpha: auto, mu3: 5.0, mu4: 1.0, r_a: 0.1, R_a: 0.3, r_m: 4.5, R_m: 6.0, eps: 0.2}}
timing: {{duration: 1.0}}
"""

def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 250, 500, 1000])
    args = ap.parse_args()
    print(f"{'n':>6} {'build s':>9} {'predict s':>10}")
    for n in args.sizes:
        sc = loads(TEMPLATE.format(n=n, radius=n / (2 * math.pi)))
        t0 = time.perf_counter()
        setup = sc.build()
        t1 = time.perf_counter()
        predict(setup)
        t2 = time.perf_counter()
        print(f"{n:>6} {t1 - t0:>9.2f} {t2 - t1:>10.2f}", flush=True)


if __name__ == "__main__":
    main()
