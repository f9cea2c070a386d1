"""What the PettingZoo environment adds to a control step: ``env.step`` under the scenario's
own law (``ControllerPolicy``), against ``Simulation.step`` of the same scenario.

    python benchmarks/bench_env.py [--scenarios scenarios/theorem1_swap.yaml ...] [--steps 200]

Both run in the same process, the same steps, after one warm-up step (the compiled kernels
load). The environment's step is the simulation's step plus the policy's call (the same law
again), the per-agent observations and the reward; the figures are the median wall time per
step and their ratio.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
import warnings
from pathlib import Path

import sim
from sim.env import ControllerPolicy, parallel_env
from sim.scenario import Setup, load


def simulation_steps(setup: Setup) -> list[float]:
    run = sim.Simulation(setup)
    run.step()
    out = []
    while not run.done:
        t0 = time.perf_counter()
        run.step()
        out.append(time.perf_counter() - t0)
    return out


def env_steps(setup: Setup) -> list[float]:
    env = parallel_env(setup)
    env.reset()
    policy = ControllerPolicy(env)
    out = []
    while env.agents:
        t0 = time.perf_counter()
        env.step(policy(env.observation, env.agents))
        out.append(time.perf_counter() - t0)
    return out[1:]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", type=Path,
                    default=[Path("scenarios/theorem1_swap.yaml"),
                             Path("scenarios/swarm_100.yaml")])
    ap.add_argument("--steps", type=int, default=200)
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # short runs settle late
    print(f"{'scenario':<16} {'n':>5} {'sim ms/step':>12} {'env ms/step':>12} {'ratio':>6}")
    for path in args.scenarios:
        base = load(path).build()
        setup = dataclasses.replace(base, duration=args.steps * base.dt)
        a = statistics.median(simulation_steps(setup)) * 1e3
        b = statistics.median(env_steps(setup)) * 1e3
        print(f"{path.stem:<16} {setup.n:>5} {a:>12.3f} {b:>12.3f} {b / a:>6.2f}")


if __name__ == "__main__":
    main()
