"""What the pipeline of stages and the disturbances cost per control step.

    .venv/bin/python benchmarks/bench_disturbances.py [--seconds S] [--repeat R]

1. No disturbance: ``Simulation.step`` (the pipeline of stage objects) against the
   monolithic step it replaced (the same calls in one function, inlined below, on the same
   Simulation's world, controller, sensor and recorder), on formation_10 and swarm_100:
   ``--repeat`` alternations in this process, the median of the per-pair ratios.
2. Every disturbance on (the issue's example block, comms latency drawn per message) at
   N = 100 (swarm_100) and N = 1000 (a 1000-box grid), against the same scenario without
   the block: the median ratio of ``--repeat`` alternations.
3. Late sensing alone (``sensing: {latency: 0.05}``, which measures the true state of five
   steps ago once, when it was true) against none, at the same sizes.

Each run steps a fresh Simulation for ``--seconds`` of simulated time (its first two steps,
which load the compiled kernels, are not timed), once timed in wall time and once in this
thread's CPU time; each line gives both ratios.

``--profile N [N ...]``: instead, for each size N (10: formation_10, 100: swarm_100, 1000:
the grid) with and without every disturbance, one run with each stage timed (median
microseconds per step), then one under cProfile, printing the calls that take the most
time of their own (numpy and compiled calls among them) per control step; both in this
thread's CPU time (the time other jobs had the core left out). The profiler's clock costs
a few microseconds per Python call, so its figures say where the time goes, not what it
costs.
"""

from __future__ import annotations

# First, as in a run: numpy's and numba's CPU target (controllers/determinism.py).
import controllers  # noqa: F401

# isort: split
import argparse
import cProfile
import dataclasses
import os
import pstats
import statistics
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

from sim.core.info import StepInfo
from sim.diagnose.stall import held_pairs
from sim.pipeline.simulation import Simulation
from sim.pipeline.stages import leader_reference
from sim.pipeline.step import Stage, Step, check_finite, checked_control
from sim.scenario import Setup, loads

ROOT = Path(__file__).resolve().parents[1]
ALL_ON = """
disturbances:
  actuation: {max_accel: 2.0, rate_limit: 20.0, noise: 0.05, gain_noise: 0.1, latency: 0.02}
  sensing: {noise: 0.01, heading_noise: 0.01, dropout: 0.05, latency: 0.05, heading_bias: 0.1}
  comms: {latency: [0.05, 0.1], loss: 0.2}
  faults: [{agent: 3, at: 0.1, kind: halt}, {agent: 5, at: 0.1, kind: silent}]
  environment: {wind: [1.0, 0.0], gust: {std: 0.5, tau: 2.0}}
"""
LATE = """
disturbances:
  sensing: {latency: 0.05}
"""
GRID_1000 = """
name: grid_1000
seed: 1
agents: {generator: formation, count: 1000, size: [0.6, 0.3], heading: random, noise: 0.1}
formation: {grid: {cols: 32, spacing: [1.2, 1.2]}}
sensing: {circulant: [1, 2]}
gains: {alpha: auto, mu3: 5.0, mu4: 1.0, r_a: 0.1, R_a: 0.6, r_m: 60.0, R_m: 80.0, eps: 0.2}
timing: {duration: 1.0, dt: 0.01, substeps: 10}
"""


def _monolithic(sim: Simulation) -> Callable[[], None]:
    """The step before it became a pipeline: the same calls in one function."""
    s, world, ctrl, sensor, rec = sim.setup, sim.world, sim.controller, sim.sensor, sim.recorder
    leader_ref = leader_reference(s.leaders)
    state: dict[str, object] = {"k": 0, "u": None}

    def step() -> None:
        k = int(state["k"])  # type: ignore[call-overload]
        if state["u"] is not None:
            world.step(state["u"], s.dt, s.substeps)
        t = k * s.dt
        p, phi, v, omega = world.state()
        check_finite(t, "state", p, phi, v)
        messages = ctrl.broadcast()
        obs = sensor.observe(t, p, phi, v, messages, leader_ref(t))
        a, report = checked_control(t, ctrl.step(obs), s.n, type(ctrl).__name__)
        clearance = world.clearance(p, phi)
        pt = messages.get("p_tilde", sim._no_state)
        vt = messages.get("v_tilde", sim._no_state)
        if k % sim._samples.stride == 0 or k == sim.steps:
            sim._samples.add(t, p, phi, v, pt, vt, a, omega)
            ref = obs.leader_ref
            driven = ref is not None and bool(np.any(ref[1] != 0) or np.any(ref[2] != 0))
            sim.stalls.update(t, float(sim._fit(p)[2]), np.abs(v),
                              held_pairs(obs.near, s.links, *sim._barriers), driven=driven)
        info = StepInfo(t, p, phi, v, a, a, pt, vt, obs, report, obs.near, clearance, (),
                        sim.stalls.since, {}, np.zeros(0, bool))
        rec.record(info, s.dt)
        state["u"], state["k"] = a, k + 1

    return step


def _seconds(setup: Setup, monolithic: bool, clock: Callable[[], float] = time.perf_counter
             ) -> float:
    """Seconds per step (wall, or ``clock``) of the steps after the first two of one fresh
    run of ``setup`` (the first loads the compiled kernels, the second the message
    network's)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = Simulation(setup)
    step = _monolithic(sim) if monolithic else sim.step
    step()
    step()
    t0 = clock()
    for _ in range(sim.steps - 1):
        step()
    return (clock() - t0) / (sim.steps - 1)


def _median_ratio(a: Setup, b: Setup, b_mono: bool, repeat: int
                  ) -> tuple[float, float, float, float]:
    """Median over ``repeat`` alternations of time(a) / time(b), the medians of each (wall
    time), and the median ratio of this thread's CPU times (the time other jobs had the
    core left out: on a shared machine the steadier figure)."""
    ta, tb, ca, cb = [], [], [], []
    for _ in range(repeat):
        ta.append(_seconds(a, False))
        tb.append(_seconds(b, b_mono))
        ca.append(_seconds(a, False, time.thread_time))
        cb.append(_seconds(b, b_mono, time.thread_time))
    ratios = [x / y for x, y in zip(ta, tb, strict=True)]
    cpu = [x / y for x, y in zip(ca, cb, strict=True)]
    return (statistics.median(ratios), statistics.median(ta), statistics.median(tb),
            statistics.median(cpu))


def _cut(setup: Setup, seconds: float) -> Setup:
    return dataclasses.replace(setup, duration=seconds)


def _stage_times(setup: Setup) -> dict[str, float]:
    """One run of ``setup`` with each stage wrapped in a timer of this thread's CPU time:
    the median us per step of each stage (the first two steps left out)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = Simulation(setup)
    times: dict[str, list[float]] = {}

    def timed(stage: Stage) -> Stage:
        name = type(stage).__name__
        times[name] = []

        def call(s: Step) -> None:
            t0 = time.thread_time()
            stage(s)
            times[name].append(time.thread_time() - t0)
        return call

    sim.pipeline.stages[:] = [timed(x) for x in sim.pipeline.stages]
    while not sim.done:
        sim.step()
    return {name: 1e6 * statistics.median(x[2:]) for name, x in times.items()}


def _profile(setup: Setup, top: int) -> None:
    """Each stage's CPU time per step (:func:`_stage_times`), then one run under cProfile:
    the calls with the most time of their own, us per control step."""
    stages = _stage_times(setup)
    print(f"  stages, CPU us per step (median): {sum(stages.values()):.0f} in all; "
          + ", ".join(f"{k} {v:.0f}" for k, v in stages.items()))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = Simulation(setup)
    sim.step()
    prof = cProfile.Profile(time.thread_time_ns, 1e-9)  # CPU time: not the others' jobs
    prof.enable()
    for _ in range(sim.steps):
        sim.step()
    prof.disable()
    rows = pstats.Stats(prof).stats  # type: ignore[attr-defined]
    per = 1e6 / sim.steps
    total = per * sum(row[2] for row in rows.values())
    print(f"  cProfile: every call's own time {total:.0f} us per step; the {top} largest:")
    ranked = sorted(rows.items(), key=lambda kv: -kv[1][2])[:top]
    for (path, line, fn), (_, calls, tt, _ct, _) in ranked:
        where = fn if path == "~" else f"{Path(path).name}:{line}({fn})"
        print(f"    {per * tt:8.1f} us  {calls / sim.steps:5.1f} calls  {where}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--profile", type=int, nargs="+", choices=(10, 100, 1000))
    ap.add_argument("--top", type=int, default=12)
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        texts = {"formation_10": (ROOT / "benchmarks/formation_10.yaml").read_text(),
                 "swarm_100": (ROOT / "scenarios/swarm_100.yaml").read_text(),
                 "grid_1000": GRID_1000}
        built = {name: _cut(loads(text, name).build(), args.seconds)
                 for name, text in texts.items()}
        disturbed = {name: _cut(loads(text + ALL_ON, name).build(), args.seconds)
                     for name, text in texts.items()}
        late = {name: _cut(loads(text + LATE, name).build(), args.seconds)
                for name, text in texts.items()}
    if args.profile:
        _seconds(built["formation_10"], False)  # imports done, kernels loaded
        names = {10: "formation_10", 100: "swarm_100", 1000: "grid_1000"}
        for n in args.profile:
            for label, setup in (("no disturbance", built[names[n]]),
                                 ("every disturbance on", disturbed[names[n]])):
                print(f"{names[n]} (N = {n}), {label}, {args.seconds} s:", flush=True)
                _profile(setup, args.top)
        return
    _seconds(built["formation_10"], False)  # imports done, kernels loaded
    for name in ("formation_10", "swarm_100"):
        r, tp, tm, c = _median_ratio(built[name], built[name], True, args.repeat)
        print(f"{name}, no disturbance: pipeline {1e6 * tp:.0f} us/step, monolithic step "
              f"{1e6 * tm:.0f} us/step: ratio {r:.3f}, CPU {c:.3f} (median of {args.repeat})",
              flush=True)
    for label, setups in (("every disturbance on", disturbed), ("late sensing alone", late)):
        for name in ("swarm_100", "grid_1000"):
            r, td, tp, c = _median_ratio(setups[name], built[name], False, args.repeat)
            print(f"{name}, {label}: {1e6 * td:.0f} us/step, none {1e6 * tp:.0f} us/step: "
                  f"ratio {r:.3f}, CPU {c:.3f} (median of {args.repeat})", flush=True)
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
