"""Every stage of a run as the swarm grows: build, validate, prediction, step, audit, render.

    python benchmarks/bench_build.py [--sizes 1000 10000 100000] [--steps 15]

A ring of n boxes 1 m apart, each sensing the next two (circulant [1, 2]); each stage in
seconds and as a ratio to bare pymunk's control step of the same boxes in the same run, and
each stage's growth exponent between consecutive sizes (sim.pipeline.bench.measure_stages);
per-step stages are medians of ``--steps`` control steps, and where bare pymunk itself grows
faster than linear their exponents relative to it are printed too.
"""

from __future__ import annotations

import argparse

from sim.pipeline.bench import STAGE_STEPS, measure_stages, print_stages


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    ap.add_argument("--steps", type=int, default=STAGE_STEPS,
                    help="control steps per size (per-step figures: their median)")
    args = ap.parse_args()
    measure_stages(100, 1)  # imports and compiled kernels loaded: no size pays for them
    rows = []
    for n in args.sizes:
        rows.append(measure_stages(n, args.steps))
        print(f"n = {n} done", flush=True)
    print_stages(rows)


if __name__ == "__main__":
    main()
