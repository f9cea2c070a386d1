"""Controller time per agent-step of paper, cbf and nominal, side by side.

Agents on a unit grid (``sim.bench.grid_controller``: boxes 0.6 x 0.3, R_a = 0.6, row
neighbours 0.4 apart), each controller in its own closed loop on a numpy double integrator
(no pymunk), from the same state with scattered velocities (0.3 m/s per component, rms),
so that neighbours close in and the filter acts. ``observe`` is the
:class:`~controllers.protocol.Sensor` (distances of every pair within the sensing radius),
shared by all controllers (``obs_numba``: the compiled one, which ``paper_numba`` uses);
each controller's column is its ``broadcast`` + ``step``; ``paper`` + ``observe`` is what
``CompositeController.step`` costs, ``paper_numba`` + ``obs_numba`` what the simulator's
compiled law costs. Best of ``repeats`` rounds, each replaying the same steps.
Run: ``python benchmarks/bench_controllers.py [N ...]``.
"""

from __future__ import annotations

import copy
import sys
import time

import numpy as np

from controllers.composite import CompositeController
from controllers.kernels import CompiledController
from controllers.kernels.controller import CompiledProximity
from controllers.protocol import Controller, Sensor, Task
from controllers.registry import make_controller
from controllers.sensing import Proximity
from sim.bench import GAINS, grid_controller

DT = 0.01
# name: kind, options, the law's engine and the sensor's distances (numpy or compiled)
CONTROLLERS = {
    "paper": ("paper", {}, CompositeController, Proximity),
    "paper_numba": ("paper", {}, CompiledController, CompiledProximity),
    "nominal": ("nominal", {}, CompositeController, Proximity),
    "cbf": ("cbf", {}, CompositeController, Proximity),
    "cbf_central": ("cbf", {"mode": "centralized"}, CompositeController, Proximity),
}


def _loop(ctrl: Controller, sensor: Sensor, p: np.ndarray, phi: np.ndarray, v: np.ndarray,
          steps: int) -> tuple[float, float, int, np.ndarray, np.ndarray]:
    """Closed-loop steps: seconds observing, seconds controlling, QPs solved, final p, v."""
    t_obs = t_ctrl = 0.0
    solved = 0
    for k in range(steps):
        t0 = time.perf_counter()
        msg = ctrl.broadcast()
        t1 = time.perf_counter()
        obs = sensor.observe(k * DT, p, phi, v, msg)
        t2 = time.perf_counter()
        a, report = ctrl.step(obs)
        t3 = time.perf_counter()
        t_obs += t2 - t1
        t_ctrl += (t1 - t0) + (t3 - t2)
        solved += report.counts.get("qp_solved", 0)
        p, v = p + DT * v + 0.5 * DT**2 * a, v + DT * a
    return t_obs, t_ctrl, solved, p, v


def measure(n: int, steps: int, repeats: int = 3, kinds: tuple[str, ...] = tuple(CONTROLLERS)
            ) -> dict[str, object]:
    """Microseconds per agent-step for each controller at n agents."""
    base, p0, phi = grid_controller(n)
    task = Task(base.law, GAINS, base.lengths, base.widths, base.links, dt=DT,
                report_radius=GAINS.R_a, v_tilde0=np.full(n, 0.3 + 0j))
    rng = np.random.default_rng(1)  # scattered velocities: neighbours close in, the CBF acts
    v0 = 0.3 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    out: dict[str, object] = {"n": n, "steps": steps}
    observe = {Proximity: np.inf, CompiledProximity: np.inf}
    for name in kinds:
        kind, options, engine, proximity = CONTROLLERS[name]
        ctrl = make_controller(kind, options=options, engine=engine)
        ctrl.reset(task)
        sensor = Sensor(task, proximity)
        # into motion (and caches warm), then every round replays the same steps
        *_, p, v = _loop(ctrl, sensor, p0, phi, v0, steps)
        start = copy.deepcopy((ctrl, sensor))
        best, solved = np.inf, 0
        for _ in range(repeats):
            c, s = copy.deepcopy(start)
            t_obs, t_ctrl, solved, *_ = _loop(c, s, p, phi, v, steps)
            best = min(best, t_ctrl)
            observe[proximity] = min(observe[proximity], t_obs)
        out[name] = 1e6 * best / steps / n
        out[f"{name}_qps"] = solved / steps
    out["observe"] = 1e6 * observe[Proximity] / steps / n
    out["observe_numba"] = 1e6 * observe[CompiledProximity] / steps / n
    return out


def main(argv: list[str]) -> None:
    sizes = [int(a) for a in argv] or [10, 100, 1000]
    names = tuple(CONTROLLERS)
    print("microseconds per agent-step (controller only; observe = the shared sensor), "
          "best of 3; qps = QPs solved per step")
    head = ["N", "observe", "obs_numba", *names, "cbf qps", "central qps"]
    print(" ".join(f"{h:>11}" for h in head))
    for n in sizes:
        r = measure(n, steps=max(20, 2000 // n))
        cells = [f"{n:>11}", f"{r['observe']:>11.2f}", f"{r['observe_numba']:>11.2f}",
                 *(f"{r[k]:>11.2f}" for k in names),
                 f"{r['cbf_qps']:>11.1f}", f"{r['cbf_central_qps']:>11.1f}"]
        print(" ".join(cells), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
