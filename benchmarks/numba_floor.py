"""numba's own start-up, timed in a fresh process: the first call of a one-line kernel.

    .venv/bin/python benchmarks/numba_floor.py [--repeat R]

Whatever rectform's kernels do, the first compiled call in a process pays numba's start-up
first: it loads its typing and lowering registries (and with them imports ``scipy.linalg``
for its BLAS check when scipy is installed), then the kernel's cache entry, or it compiles
the kernel. A one-line kernel pays that and almost nothing else, so its figures are the
floor under rectform's JIT figures (``bench_startup.py``) and under the first run of any
process (``bench_irsim.py``, a sweep's worker). Those scripts call ``first_call`` and
``start_up``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

KERNEL = """\
from numba import njit


@njit(cache=True)
def one(x):
    return x + 1.0
"""

CALL = """\
import time
t0 = time.perf_counter()
import numba
t1 = time.perf_counter()
from one_line import one
t = time.perf_counter()
one(1.0)
print(f"{t1 - t0} {time.perf_counter() - t}")
"""


def first_call(folder: str | os.PathLike[str]) -> tuple[float, float]:
    """``(import numba, first call)`` in seconds, in a fresh process, of the one-line kernel
    kept in ``folder`` with its numba cache there too: the first call in a new folder
    compiles it, the next ones load it."""
    folder = Path(folder)
    (folder / "one_line.py").write_text(KERNEL, encoding="utf-8")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(folder / "cache"), PYTHONPATH=str(folder))
    out = subprocess.run([sys.executable, "-c", CALL], check=True, capture_output=True,
                         text=True, env=env).stdout.split()
    return float(out[0]), float(out[1])


def start_up() -> float:
    """numba's start-up with the kernel cached: its first call in a fresh process, after
    one process that compiled it (in a temporary folder)."""
    with tempfile.TemporaryDirectory() as folder:
        first_call(folder)
        return first_call(folder)[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="cached calls (after one compile)")
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
    with tempfile.TemporaryDirectory() as folder:
        for k in range(1 + args.repeat):
            imp, call = first_call(folder)
            label = "fresh cache (compile)" if k == 0 else "cached"
            print(f"one-line kernel, {label}: import numba {imp:.2f} s, first call {call:.2f} s",
                  flush=True)
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
