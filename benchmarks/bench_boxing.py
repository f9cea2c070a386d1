"""What a compiled call costs from Python by the arrays it returns, and how many a run's step
boxes.

    .venv/bin/python benchmarks/bench_boxing.py [--repeat R]

numba turns every array a kernel returns into a numpy array on the way out, and for each it
calls back into Python for the array's type (``numba.core.serialize._numba_unpickle``, a
memoized lookup). A kernel that writes into arrays its caller holds returns none. Printed:
microseconds per call (best of ``--repeat`` batches) of one kernel of 10 elements returning
0, 1, 4 and 10 arrays, returning 3 that Python slices into 10 views, or writing into 4
given ones; then the boxings per control step of
``benchmarks/formation_10.yaml``'s ``Simulation.step``, by kernel (cProfile's callers of
``_numba_unpickle`` over 50 steps).
"""

from __future__ import annotations

# First, as in a run: numpy's and numba's CPU target (controllers/determinism.py).
import controllers  # noqa: F401

# isort: split
import argparse
import cProfile
import dataclasses
import pstats
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numba import njit

from sim.pipeline.simulation import Simulation
from sim.scenario import loads

ROOT = Path(__file__).resolve().parents[1]
N = 10


@njit
def _none(n: int) -> None:
    pass


@njit
def _one(n: int) -> np.ndarray:
    return np.zeros(n)


@njit
def _four(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    return np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)


@njit
def _ten(n: int) -> tuple[np.ndarray, ...]:
    return (np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
            np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))


@njit
def _three(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ten arrays' values in one array per type, as the kernels of a step return them."""
    return np.zeros(4 * n, np.int64), np.zeros(3 * n), np.zeros(3 * n, np.complex128)


def _three_sliced(n: int) -> tuple[np.ndarray, ...]:
    """:func:`_three` and the ten views Python slices out of it."""
    ints, floats, cplx = _three(n)
    return (ints[:n], ints[n:2 * n], ints[2 * n:3 * n], ints[3 * n:], floats[:n],
            floats[n:2 * n], floats[2 * n:], cplx[:n], cplx[n:2 * n], cplx[2 * n:])


@njit
def _into(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> None:
    for k in range(len(a)):
        a[k] = b[k] = c[k] = d[k] = 0.0


def _per_call(call: Callable[[], object], repeat: int, reps: int = 20000) -> float:
    call()  # compiled
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(reps):
            call()
        best = min(best, (time.perf_counter() - t0) / reps)
    return 1e6 * best


def boxings_per_step(steps: int = 50) -> dict[str, float]:
    """``_numba_unpickle`` calls per ``Simulation.step`` of formation_10, by calling kernel."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its settling warning
        setup = loads((ROOT / "benchmarks/formation_10.yaml").read_text()).build()
    sim = Simulation(dataclasses.replace(setup, duration=(steps + 5) * setup.dt))
    sim.step()
    sim.step()
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(steps):
        sim.step()
    prof.disable()
    sim.close()
    stats = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    out: dict[str, float] = {}
    for (_, _, fn), row in stats.items():
        if fn == "_numba_unpickle":
            for (path, line, caller), counts in row[4].items():
                out[f"{Path(path).name}:{line}({caller})"] = counts[0] / steps
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    a, b, c, d = (np.zeros(N) for _ in range(4))
    calls: dict[str, Callable[[], object]] = {
        "returns nothing": lambda: _none(N), "returns 1 array": lambda: _one(N),
        "returns 4 arrays": lambda: _four(N), "returns 10 arrays": lambda: _ten(N),
        "returns 3, sliced into 10": lambda: _three_sliced(N),
        "writes into 4 given arrays": lambda: _into(a, b, c, d)}
    print(f"us per compiled call from Python, {N} elements, best of {args.repeat}")
    for name, call in calls.items():
        print(f"  {name:<28} {_per_call(call, args.repeat):6.2f}")
    per_step = boxings_per_step()
    print(f"arrays boxed per Simulation.step of formation_10: {sum(per_step.values()):.1f}")
    for name, count in per_step.items():
        print(f"  {count:5.1f}  {name}")


if __name__ == "__main__":
    main()
