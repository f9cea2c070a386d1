"""Start-up costs: the CLI's quick commands, and the JIT of the compiled kernels.

    .venv/bin/python benchmarks/bench_startup.py [--repeat R] [--no-fresh] [--no-jit]

Each figure is the wall time of a fresh process. CLI: ``rectform --help``,
``rectform schema`` and ``rectform validate`` of a shipped 6-agent scenario. JIT: a
``Simulation`` of ``benchmarks/formation_10.yaml`` and its first two steps, timed inside
the process against the same again in that process (the difference is the JIT: compiling
with an empty numba cache, ``NUMBA_CACHE_DIR`` set to a fresh folder, then loading from
that cache). Beside each, ``numba_floor.py``'s one-line kernel in a fresh process of its
own: numba's start-up, which the first compiled call of any process pays.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from numba_floor import first_call

ROOT = Path(__file__).resolve().parents[1]
RECTFORM = str(Path(sys.executable).with_name("rectform"))

JIT = """\
import time, warnings
warnings.simplefilter("ignore")
t0 = time.perf_counter()
import numba  # noqa: F401
t1 = time.perf_counter()
from sim.pipeline.simulation import Simulation
def first():
    t = time.perf_counter()
    sim = Simulation("benchmarks/formation_10.yaml")
    sim.step(); sim.step()
    return time.perf_counter() - t
a, b = first(), first()
print(f"import numba {t1 - t0:.2f} s; first Simulation + 2 steps {a:.2f} s, again "
      f"{b:.2f} s: JIT {a - b:.2f} s")
"""


def _wall(cmd: list[str], env: dict[str, str] | None = None) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-fresh", action="store_true", help="skip the fresh-cache compile")
    ap.add_argument("--no-jit", action="store_true", help="the CLI commands only")
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
    for label, cmd in (("rectform --help", [RECTFORM, "--help"]),
                       ("rectform schema", [RECTFORM, "schema"]),
                       ("rectform validate scenarios/theorem1_swap.yaml",
                        [RECTFORM, "validate", "scenarios/theorem1_swap.yaml"])):
        times = [_wall(cmd) for _ in range(args.repeat)]
        print(f"{label}: " + ", ".join(f"{x:.2f}" for x in times) + " s", flush=True)
    if not args.no_jit:
        _jit(args)
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


def _jit(args: argparse.Namespace) -> None:
    """The JIT part: ``JIT`` with an empty numba cache (unless --no-fresh), then cached;
    after each run, the one-line kernel's first call in the same cache state."""
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as floor:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        runs = ([("fresh cache", 1)] if not args.no_fresh else []) + [("cached", args.repeat)]

        def jit() -> str:
            return subprocess.run([sys.executable, "-c", JIT], check=True, cwd=ROOT, env=env,
                                  capture_output=True, text=True).stdout.strip()

        if args.no_fresh:  # compile both into the new caches: every figure below is a cached one
            first_call(floor)
            jit()
        for label, count in runs:
            for _ in range(count):
                print(f"JIT, {label}: {jit()}", flush=True)
                print(f"    numba's floor, a one-line kernel ({label}): first call "
                      f"{first_call(floor)[1]:.2f} s", flush=True)


if __name__ == "__main__":
    main()
