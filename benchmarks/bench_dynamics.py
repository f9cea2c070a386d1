"""What a dynamics model costs the world's step: the unicycle (a substep hook that reads the
bodies, removes the slip, scales the wheels and rewrites velocities and wrench) against the
double integrator (forces computed once per control step).

    python benchmarks/bench_dynamics.py [--sizes 10 100 1000] [--rounds 7]
        [--parts] [--closed-loop]

Per size, both worlds in the same process, rounds alternated (each round times both, in
turn first): boxes 0.6 x 0.3 on a grid 3 m apart (no contact), ``state()`` then one control
step of ``SUBSTEPS`` substeps under a small random command. Figures: the median over the
rounds of each model's microseconds per control step, and the median of the rounds' ratios
(the two a moment apart, under the same load of a shared machine), of wall time and of this
thread's CPU time (which leaves out the time other processes had the core).

``--parts``: then, per size, the parts of one substep in CPU microseconds (median of the
rounds, each part timed over a batch of calls, the parts alternated): the unicycle's hook
(its compiled pass over the bodies), the write of the forces and torques into the bodies
(the same call in both worlds), and chipmunk's step of each world's bodies.

``--closed-loop``: then, per size, the whole control step a run takes (``Simulation.step``:
the physics, pymunk's audit, the sensing, the paper's law, on the projected points under
the unicycle, and the records) of the same scenario under each model: N = 10
``benchmarks/formation_10.yaml``, 100 ``scenarios/swarm_100.yaml``, 1000 the grid of
``bench_disturbances.py``, the unicycle given ``UNICYCLE`` (wheels of 40 rad/s, 2 m/s at the
rim, which the law drives to their limit at times: the share of the agent-substeps in which
the pass scaled an agent's wheels is printed). Both runs in this process, rounds of steps
alternated (each round times both, in turn first); the median of the rounds' CPU ratios,
twice:

- **same states**: each round begins with the double integrator's bodies given the poses and
  velocities of the unicycle's (``World.take_motion``) and one untimed step of each (the
  moved boxes re-indexed, the neighbour lists rebuilt), so both time steps from the states
  the unicycle run visits: the cost of the model itself;
- **own runs**: each model along its own trajectory, which differ (turning robots keep
  other neighbours: the close pairs the audit measures are printed at the end), so this
  adds what the motion costs the contacts, the audit and the law.
"""

from __future__ import annotations

# First, as in a run: numpy's and numba's CPU target (controllers/determinism.py).
import controllers  # noqa: F401

# isort: split
import argparse
import dataclasses
import os
import time
import warnings
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
from bench_disturbances import GRID_1000
from pymunk._chipmunk import lib

from controllers.composite import Rectangles
from sim.pipeline.bench import DT, SUBSTEPS
from sim.pipeline.simulation import Simulation
from sim.scenario import loads
from sim.world.cpbody import apply
from sim.world.dynamics.base import Dynamics
from sim.world.dynamics.double_integrator import DoubleIntegrator
from sim.world.dynamics.unicycle import Unicycle
from sim.world.space import World

ROOT = Path(__file__).resolve().parents[1]
#: The scenarios of ``--closed-loop``, by size, and the unicycle block given them.
CLOSED_LOOP = {10: "benchmarks/formation_10.yaml", 100: "scenarios/swarm_100.yaml"}
UNICYCLE = ("dynamics: {model: unicycle, projection: 0.1, wheel_radius: 0.05, wheel_base: 0.3,"
            " max_wheel_speed: 40.0}\n")
FIGURES = {"projection": 0.1, "wheel_radius": 0.05, "wheel_base": 0.3, "max_wheel_speed": 20.0,
           "max_speed": 1.0, "max_angular_speed": 6.0, "max_force": np.inf,
           "max_torque": np.inf}


def world(n: int, model: type[Dynamics]) -> World:
    """n boxes on a grid, driven by ``model``."""
    cols = int(np.ceil(np.sqrt(n)))
    k = np.arange(n)
    p = 3.0 * ((k % cols) + 1j * (k // cols))
    limits = {key: np.full(n, x) for key, x in FIGURES.items()}
    return World(p, np.zeros(n), np.zeros(n, complex), np.full(n, 0.6), np.full(n, 0.3),
                 np.ones(n), Rectangles(), clearance_radius=0.6,
                 dynamics=partial(model, limits=limits))


def measure(n: int, rounds: int) -> dict[str, list[tuple[float, float]]]:
    """Each round's wall and CPU seconds per control step of each model."""
    rng = np.random.default_rng(0)
    u = 0.01 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    worlds = {"double_integrator": world(n, DoubleIntegrator), "unicycle": world(n, Unicycle)}
    steps = max(20, 2000 // n)
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in worlds}
    for r in range(rounds):
        for name in sorted(worlds, reverse=r % 2 == 1):
            w = worlds[name]
            t0, c0 = time.perf_counter(), time.thread_time()
            for _ in range(steps):
                w.state()
                w.step(u, DT, SUBSTEPS)
            times[name].append(((time.perf_counter() - t0) / steps,
                                (time.thread_time() - c0) / steps))
    return times


def parts(n: int, rounds: int) -> dict[str, float]:
    """Median CPU seconds of each part of one substep (``--parts``)."""
    rng = np.random.default_rng(0)
    u = 0.01 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    di, uni = world(n, DoubleIntegrator), world(n, Unicycle)
    for _ in range(20):  # into motion
        for w in (di, uni):
            w.state()
            w.step(u, DT, SUBSTEPS)
    bodies, out, dyn = uni._bodies, uni._actuation, uni.dynamics
    assert bodies is not None and isinstance(dyn, Unicycle)
    h = DT / SUBSTEPS
    calls: dict[str, Callable[[], object]] = {
        "hook": lambda: dyn._drive(h, bodies, out),
        "write": lambda: apply(di._addresses, di._actuation.force, di._actuation.torque),
        "chipmunk step (unicycle)": lambda: lib.cpSpaceStep(uni.space._space, h),
        "chipmunk step (double integrator)": lambda: lib.cpSpaceStep(di.space._space, h),
    }
    reps = max(10, 20000 // n)
    times: dict[str, list[float]] = {key: [] for key in calls}
    for _ in range(rounds):
        for key, call in calls.items():
            c0 = time.thread_time()
            for _ in range(reps):
                call()
            times[key].append((time.thread_time() - c0) / reps)
    return {key: float(np.median(x)) for key, x in times.items()}


def closed_loop(n: int, rounds: int, steps: int, same: bool
                ) -> tuple[list[tuple[float, float]], tuple[int, int], float]:
    """Each round's CPU seconds per ``Simulation.step`` of the size-n scenario under the
    double integrator and under the unicycle (``--closed-loop``), from the same states if
    ``same``; the close pairs pymunk's audit measured in each at the end, and the share of
    the unicycle's agent-substeps with its wheels scaled."""
    text = GRID_1000 if n == 1000 else (ROOT / CLOSED_LOOP[n]).read_text()
    sims = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the scenarios' settling warnings
        for doc in (text, text + UNICYCLE):
            setup = loads(doc).build()
            setup = dataclasses.replace(setup, duration=(2 + rounds * (steps + 1)) * setup.dt)
            sims.append(Simulation(setup))
    for sim in sims:  # the first steps load the kernels
        sim.step()
        sim.step()
    times: list[list[float]] = [[], []]
    for r in range(rounds):
        if same:
            sims[0].world.take_motion(sims[1].world)
            for sim in sims:
                sim.step()
        for k in (1, 0) if r % 2 else (0, 1):
            c0 = time.thread_time()
            for _ in range(steps):
                sims[k].step()
            times[k].append((time.thread_time() - c0) / steps)
    pairs = []
    for sim in sims:
        s = sim.world.state()
        pairs.append(len(sim.world.clearance(s.p, s.phi).i))
    model = sims[1].world.dynamics
    assert isinstance(model, Unicycle)
    scaled = model.summary()["wheel_saturated"]["agent_substeps"] / (model._tally[0] * n)
    for sim in sims:
        sim.close()
    return list(zip(*times, strict=True)), (pairs[0], pairs[1]), scaled


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10, 100, 1000])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--parts", action="store_true", help="also time the parts of a substep")
    ap.add_argument("--closed-loop", action="store_true",
                    help="also time the whole control step of a run under each model")
    args = ap.parse_args()
    print(f"us per control step ({SUBSTEPS} substeps), median of {args.rounds} alternated "
          f"rounds; load average {os.getloadavg()[0]:.1f}")
    print(f"{'N':>6} {'double_int':>11} {'unicycle':>10} {'ratio':>7} {'CPU ratio':>10}")
    for n in args.sizes:
        t = measure(n, args.rounds)
        di, uni = np.array(t["double_integrator"]), np.array(t["unicycle"])
        wall, cpu = np.median(uni / di, axis=0)
        print(f"{n:>6} {1e6 * np.median(di[:, 0]):>11.1f} {1e6 * np.median(uni[:, 0]):>10.1f} "
              f"{wall:>7.2f} {cpu:>10.2f}")

    if args.parts:
        print("CPU us per substep, median of the rounds")
        for n in args.sizes:
            figures = parts(n, args.rounds)
            print(f"{n:>6} " + ", ".join(f"{k} {1e6 * x:.1f}" for k, x in figures.items()))

    if args.closed_loop:
        print("the whole control step (Simulation.step), CPU us, median of the rounds")
        print(f"{'N':>6} {'double_int':>11} {'unicycle':>10} {'CPU ratio':>10}  "
              f"{'from':<12} {'close pairs at the end':>13}  wheels scaled")
        for n in args.sizes:
            for same in (True, False):
                rounds, close, scaled = closed_loop(n, args.rounds, max(10, 1000 // n), same)
                t = np.array(rounds)
                print(f"{n:>6} {1e6 * np.median(t[:, 0]):>11.1f} {1e6 * np.median(t[:, 1]):>10.1f} "
                      f"{np.median(t[:, 1] / t[:, 0]):>10.2f}  "
                      f"{'same states' if same else 'own runs':<12} {close[0]:>6} {close[1]:>6}"
                      f"  {100 * scaled:9.1f} %")


if __name__ == "__main__":
    main()
