"""Controller time per agent-step of paper, cbf and nominal, side by side.

The measurement is :func:`sim.pipeline.bench.measure_controllers` (``rectform bench``
prints the same table after its stages); this script prints only that table, for the sizes
given.
Run: ``python benchmarks/bench_controllers.py [N ...]``.
"""

from __future__ import annotations

import sys

from sim.pipeline.bench import CONTROLLER_SIZES, measure_controllers, print_controllers


def main(argv: list[str]) -> None:
    sizes = [int(a) for a in argv] or list(CONTROLLER_SIZES)
    print_controllers([measure_controllers(n, steps=max(20, 2000 // n)) for n in sizes])


if __name__ == "__main__":
    main(sys.argv[1:])
