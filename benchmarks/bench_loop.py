"""What the run loop adds to the closed-loop step: ``Simulation.step`` against its stages.

    .venv/bin/python benchmarks/bench_loop.py [FILE ...] [--repeat R]

For each scenario (default ``benchmarks/formation_10.yaml`` and ``scenarios/swarm_100.yaml``)
the whole run is stepped three times, alternately, ``--repeat`` times each: once through
``Simulation.step`` (physics, poses, sensing, control, audit, then the loop's own work:
finiteness checks, the step recorder, the causes recorder, sampling, the stall detector,
the step record), once through the stages alone on a second Simulation of the same
scenario (physics, poses, broadcast, observation, control, audit: what ``rectform bench``
times), and once through ``Simulation.step`` with the causes recorder a no-op (what it
adds). All do the same steps on the same states (same scenario, same seed). The fastest
of each is compared; an instrumented pass then splits the loop's share by part (the rest:
finiteness checks of the state and the control, timers, the step record).
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import sim.pipeline.simulation as simulation
from sim.pipeline.simulation import Simulation
from sim.pipeline.step import Step

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = [ROOT / "benchmarks" / "formation_10.yaml", ROOT / "scenarios" / "swarm_100.yaml"]


def _clocks() -> tuple[float, float]:
    return time.perf_counter(), time.thread_time()


def _since(start: tuple[float, float]) -> tuple[float, float]:
    """Wall and CPU seconds since ``start``: on a shared machine the CPU time of this
    thread leaves out the time others had the core."""
    now = _clocks()
    return now[0] - start[0], now[1] - start[1]


def _full(path: Path, causes: bool = True) -> tuple[float, float]:
    """The whole run through ``Simulation.step``; ``causes=False``: with the causes
    recorder (sim.record.causes) replaced by a no-op, the reference of its cost."""
    sim = Simulation(path)
    if not causes:
        sim.causes.record = lambda *args: None  # type: ignore[method-assign]
    t0 = _clocks()
    while not sim.done:
        sim.step()
    return _since(t0)


def _stages(path: Path) -> tuple[float, float]:
    """The same steps, only the pipeline's stages (no recorder, sampling or stall detector)."""
    sim = Simulation(path)
    st, dt, stages = Step(), sim.setup.dt, sim.pipeline.stages
    t0 = _clocks()
    for k in range(sim.steps + 1):
        st.k, st.t = k, k * dt
        for stage in stages:
            stage(st)
    return _since(t0)


def _split(path: Path) -> dict[str, float]:
    """Seconds per step in each part of the loop's own work (one instrumented run)."""
    sim = Simulation(path)
    spent: dict[str, float] = {}

    def timed(name: str, f: Callable[..., Any]) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return f(*args, **kwargs)
            finally:
                spent[name] = spent.get(name, 0.0) + time.perf_counter() - t0
        return wrapper

    sim.recorder.record = timed("recorder", sim.recorder.record)  # type: ignore[method-assign]
    record_causes = timed("causes", sim.causes.record)
    held: list[Any] = [None]

    def causes(info: Any, metrics: Any) -> None:
        # the recorder drops the previous step's record, whose arrays would be freed inside
        # the clock; they are freed in any loop, so here after it
        record_causes(info, metrics)
        held[0] = info

    sim.causes.record = causes  # type: ignore[method-assign]
    sim._samples.add = timed("sampling", sim._samples.add)  # type: ignore[method-assign]
    sim.stalls.update = timed("stall detector", sim.stalls.update)  # type: ignore[method-assign]
    # what the step computes for the stall detector
    sim._fit = timed("stall inputs (formation fit)", sim._fit)  # type: ignore[assignment]
    originals = {"held_pairs": simulation.held_pairs}  # a module function, looked up per call
    for name, f in originals.items():
        setattr(simulation, name, timed(f"stall inputs ({name})", f))
    steps = 0
    try:
        while not sim.done:
            sim.step()
            steps += 1
    finally:
        for name, f in originals.items():
            setattr(simulation, name, f)
    return {k: x / steps for k, x in spent.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path, default=DEFAULT)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
    _full(args.files[0])  # JIT caches loaded, imports done
    for path in args.files:
        runs = [(_full(path), _stages(path), _full(path, causes=False))
                for _ in range(args.repeat)]
        full = (min(f[0] for f, _, _ in runs), min(f[1] for f, _, _ in runs))
        stages = (min(s[0] for _, s, _ in runs), min(s[1] for _, s, _ in runs))
        bare = (min(b[0] for _, _, b in runs), min(b[1] for _, _, b in runs))
        steps = Simulation(path).steps + 1
        parts = _split(path)
        for clock, f, s, b in zip(("wall", "CPU"), full, stages, bare, strict=True):
            print(f"{path.name}: {steps} steps ({clock}); Simulation.step {1e6 * f / steps:.0f} "
                  f"us, stages alone {1e6 * s / steps:.0f} us per step: the loop adds "
                  f"{100 * (f / s - 1):.1f} %; without the causes recorder "
                  f"{1e6 * b / steps:.0f} us: it adds {100 * (f / b - 1):.1f} %")
        print("  of which (us per step): " + ", ".join(
            f"{k} {1e6 * x:.1f}" for k, x in sorted(parts.items())))
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
