"""``rectform bench``: where a closed-loop step spends its time, per agent-step.

A closed-loop step is what a run does every control step: the state read, the controller
(the distances and the law), pymunk's audit, the physics (the forces held over the
substeps) and the recorder of the run's metrics (:class:`~sim.record.metrics.StepRecorder`).

Agents sit on a unit grid (constant density) in a formation of the same shape, boxes
0.6 x 0.3 with small random headings, R_a = 0.6: row neighbours are 0.4 apart, so the
avoidance term acts on those pairs. The audit radius is the scenario default, R_a. Each size
is timed in the same process against a bare pymunk step of the same bodies, in the same
motion and at rest (:func:`measure`).

The controller is the compiled one that runs use (:mod:`controllers.kernels`). Beside it,
:func:`measure_controllers` times every built-in controller of the protocol (paper, nominal,
cbf, centralized cbf) on the same grid, side by side.
"""

from __future__ import annotations

import copy
import itertools
import time
from collections.abc import Mapping
from dataclasses import dataclass
from importlib.util import find_spec
from typing import Any

import numpy as np

from controllers.composite import CompositeController, Rectangles, SafetyGains
from controllers.formation import AUTO_ALPHA_FACTOR, FormationLaw
from controllers.graph import segment_sum
from controllers.kernels import CompiledController
from controllers.kernels.controller import CompiledProximity
from controllers.laplacian import complex_weights
from controllers.protocol import Controller, Sensor, Task
from controllers.registry import BUILTIN, BenchVariant, make_controller
from controllers.sensing import Proximity
from sim.record.metrics import StepRecorder
from sim.world.space import World

GAINS = SafetyGains(r_a=0.1, R_a=0.6, mu1=4.0392, mu3=5.0, r_m=4.5, R_m=6.0, mu2=0.099633,
                    mu4=1.0, eps=0.2)
DT, SUBSTEPS = 0.01, 10
STAGES = ("state", "controller", "audit", "physics", "recorder")  # of a closed-loop step
SIZES = (10, 100, 1000, 10000)  # rectform bench's default sizes
CONTROLLER_SIZES = (10, 100, 1000)  # ... and those of its controllers side by side
# Above this size the grid's law is assembled from the same weights (grid_law): its ring
# over the grid's rows is 2-rooted but, beyond a few thousand agents, too ill-conditioned
# for FormationLaw.build (sigma_3 under the threshold of controllers.spectrum), and this
# benchmark times the per-step work, which does not depend on it.
BUILD_MAX = 2000


def grid_controller(n: int, seed: int = 0
                    ) -> tuple[CompositeController, np.ndarray, np.ndarray]:
    """A composite controller for n agents on a unit grid, and their noisy poses."""
    cols = int(np.ceil(np.sqrt(n)))
    k = np.arange(n)
    beta = (k % cols) + 1j * (k // cols)
    sensing = np.array([(i, (i + o) % n) for i in range(n) for o in (1, 2)], np.int64)
    law = grid_law(beta, sensing, np.random.default_rng(seed))
    links = np.unique(np.sort(sensing, axis=1), axis=0)
    ctrl = CompiledController(law, GAINS, np.full(n, 0.6), np.full(n, 0.3), links=links,
                               report_radius=GAINS.R_a)
    ctrl.reset(v_tilde0=np.full(n, 0.3 + 0j))
    rng = np.random.default_rng(seed)
    p = beta + 0.02 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    phi = 0.05 * rng.standard_normal(n)
    return ctrl, p, phi


def grid_law(beta: np.ndarray, sensing: np.ndarray, rng: np.random.Generator
             ) -> FormationLaw:
    """``FormationLaw.build(beta, sensing, rng=rng)``, assembled without its dense checks
    above ``BUILD_MAX`` agents.

    There the ring's weights come from the same :func:`complex_weights` (every agent has
    two in-neighbours, so the weights are exact and the graph 2-rooted), communication is
    the undirected closure with unit weights, and alpha is ``AUTO_ALPHA_FACTOR`` times the
    bound with ``lambda_max(L^H L) <= ||L||_1 ||L||_inf`` (row and column sums of |L_s|).
    """
    n = len(beta)
    if n <= BUILD_MAX:
        return FormationLaw.build(beta, sensing, rng=rng)
    sens = sensing[np.lexsort((sensing[:, 1], sensing[:, 0]))]
    s = complex_weights(beta, sens, rng)
    i, j = sens[:, 0], sens[:, 1]
    diag = np.abs(segment_sum(i, s, n))
    rows = diag + segment_sum(i, np.abs(s), n)
    cols = diag + segment_sum(j, np.abs(s), n)
    lam = float(rows.max() * cols.max())
    alpha = AUTO_ALPHA_FACTOR * (np.sqrt(1 + 4 * lam) - 1) / 2
    key = np.unique(np.concatenate([i * n + j, j * n + i]))
    comm = np.column_stack([key // n, key % n]).astype(np.int64)
    return FormationLaw(n=n, beta=beta, sensing=sens, s=s, comm=comm, a=np.ones(len(comm)),
                        alpha=alpha, leaders=np.zeros(0, np.int64))


def measure(n: int, steps: int, repeats: int = 7) -> dict[str, Any]:
    """Time ``steps`` closed-loop control steps of n agents, split by stage.

    A first ``steps`` steps set the agents in motion; every round then replays the next
    ``steps`` from that same state (world and controller), so that all rounds do the same
    work. After each closed-loop round pymunk alone steps the same bodies for as long:
    coasting from that state (``bare_pymunk``, the ratio's reference) and at rest
    (``bare_pymunk_at_rest``). Bodies in relative motion cost chipmunk more per step than
    bodies at rest, so only the first is the cost of these bodies' physics. The bare rounds
    alternate with the closed-loop rounds, so that load from other processes inflates no
    side alone. Each figure is the median over the rounds (the machine is shared: a best of
    rounds rewards the round that ran while others slept); ``total`` is the sum of the
    stages' medians and ``ratio_per_round`` the median of each round's total over the bare
    round beside it.
    """
    ctrl, p0, phi0 = grid_controller(n)

    def make() -> World:
        return World(p0, phi0, np.zeros(n, complex), ctrl.lengths, ctrl.widths, np.ones(n),
                     Rectangles(), clearance_radius=GAINS.R_a)

    world, start, coast, rest = make(), make(), make(), make()
    _loop(world, ctrl, steps)  # into motion, caches warm
    start.take_motion(world)
    ctrl0 = copy.deepcopy(ctrl)
    rounds: dict[str, list[float]] = {key: [] for key in (*STAGES, "bare_pymunk",
                                                          "bare_pymunk_at_rest")}
    contacts = 0
    for _ in range(repeats):
        world.take_motion(start)
        coast.take_motion(start)
        before = len(world.contacts)
        acc = _loop(world, copy.deepcopy(ctrl0), steps)
        contacts = len(world.contacts) - before  # the same in every round
        for key, w in (("bare_pymunk", coast), ("bare_pymunk_at_rest", rest)):
            t0 = time.perf_counter()
            for _ in range(steps * SUBSTEPS):
                w.space.step(DT / SUBSTEPS)
            acc[key] = time.perf_counter() - t0  # SUBSTEPS steps each
        for key, x in acc.items():
            rounds[key].append(x)
    med = {key: float(np.median(x)) for key, x in rounds.items()}
    med["total"] = sum(med[key] for key in STAGES)
    per = {key: 1e6 * x / steps / n for key, x in med.items()}
    totals = np.sum([rounds[key] for key in STAGES], axis=0)
    return {
        "n": n, "steps": steps, "repeats": repeats, "substeps": SUBSTEPS,
        "contacts": contacts, "us_per_agent_step": per,
        "ratio_to_bare_pymunk": med["total"] / med["bare_pymunk"],
        "ratio_to_bare_pymunk_at_rest": med["total"] / med["bare_pymunk_at_rest"],
        "ratio_per_round": float(np.median(totals / np.array(rounds["bare_pymunk"]))),
    }


def _loop(world: World, ctrl: CompositeController, steps: int) -> dict[str, float]:
    """``steps`` closed-loop steps: seconds spent in each of ``STAGES``."""
    acc = dict.fromkeys(STAGES, 0.0)
    rec = StepRecorder(steps, world.n, ctrl.links, GAINS.R_a, GAINS.R_m)
    for k in range(steps):
        t0 = time.perf_counter()
        p, phi, v, _ = world.state()
        t1 = time.perf_counter()
        a, diag = ctrl.step(p, phi, v, DT)
        t2 = time.perf_counter()
        clearance = world.clearance(p, phi)
        t3 = time.perf_counter()
        world.step(a, DT, SUBSTEPS)
        t4 = time.perf_counter()
        rec.add(k * DT, DT, diag.near, clearance, v, a,
                {"avoid_violations": diag.avoid_violations,
                 "maint_violations": diag.maint_violations}, {}, {})
        t5 = time.perf_counter()
        for key, dt in zip(STAGES, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4),
                           strict=True):
            acc[key] += dt
    return acc


def bench(sizes: list[int], steps: int = 50,
          controller_sizes: tuple[int, ...] | list[int] = CONTROLLER_SIZES,
          stage_sizes: tuple[int, ...] | list[int] = ()) -> dict[str, Any]:
    """Figures for each size (same process, same bodies for the bare pymunk step), each
    controller's time at each of ``controller_sizes`` (:func:`measure_controllers`), and
    every stage of a run at each of ``stage_sizes`` (:func:`measure_stages`).

    Sizes from 10,000 on take 3 rounds instead of 7 (each round is seconds long).
    """
    return {"dt": DT, "substeps": SUBSTEPS,
            "sizes": [measure(n, max(steps, 2000 // n), 7 if n < 10000 else 3)
                      for n in sizes],
            "controllers": [measure_controllers(n, max(20, 2000 // n), kinds=_available(n))
                            for n in controller_sizes],
            "stages": _stages(stage_sizes)}


def _stages(sizes: tuple[int, ...] | list[int]) -> list[dict[str, Any]]:
    """:func:`measure_stages` at each size, after one small run that loads the imports."""
    if sizes:
        measure_stages(100, 1)
    return [measure_stages(n) for n in sizes]


@dataclass(frozen=True)
class Timed:
    """One controller :func:`measure_controllers` times: its kind and options, the law's
    engine and the sensor's distances (numpy or compiled), the largest fleet it is timed at
    (None: any), the modules it needs, and whether it solves QPs (a ``qps`` column)."""

    kind: str
    options: Mapping[str, Any]
    engine: type[CompositeController]
    proximity: type[Proximity]
    max_n: int | None
    modules: tuple[str, ...]
    qps: bool


def controllers() -> dict[str, Timed]:
    """What ``rectform bench`` times, by name, from the registry's rows
    (:data:`controllers.registry.BUILTIN`, each row's ``bench`` variants); a variant timed
    on the compiled law too gets a ``<name>_numba`` twin, which is what runs use (the
    simulator builds the built-ins on the compiled law)."""
    out: dict[str, Timed] = {}
    for kind, r in BUILTIN.items():
        qps = "filter" in r.terms
        for b in r.bench or (BenchVariant(kind),):
            modules = (*r.modules, *b.modules)
            out[b.name] = Timed(kind, b.options, CompositeController, Proximity, b.max_n,
                                modules, qps)
            if b.compiled:
                out[f"{b.name}_numba"] = Timed(kind, b.options, CompiledController,
                                               CompiledProximity, b.max_n, modules, False)
    return out


def _available(n: int | None = None) -> tuple[str, ...]:
    """:func:`controllers` but those whose modules are missing (an optional extra, the
    centralized cbf's QP solver daqp) or, given ``n``, whose largest fleet is below n (the
    centralized cbf: one dense QP of most of the agents, rounds of minutes above 100)."""
    return tuple(k for k, c in controllers().items()
                 if all(find_spec(m) is not None for m in c.modules)
                 and (n is None or c.max_n is None or n <= c.max_n))


def _control_loop(ctrl: Controller, sensor: Sensor, p: np.ndarray, phi: np.ndarray,
                  v: np.ndarray, steps: int) -> tuple[float, float, int, np.ndarray, np.ndarray]:
    """Closed-loop steps on a double integrator: seconds observing, seconds controlling
    (broadcast + step), QPs solved, final p, v."""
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


def measure_controllers(n: int, steps: int, repeats: int = 3,
                        kinds: tuple[str, ...] | None = None) -> dict[str, Any]:
    """Microseconds per agent-step of each controller (:func:`controllers`) at n agents.

    Agents on the grid of :func:`grid_controller`, each controller in its own closed loop on
    a numpy double integrator (no pymunk), from the same state with scattered velocities
    (0.3 m/s per component, rms), so that neighbours close in and the filter acts. Each
    controller's figure is its ``broadcast`` + ``step``; ``observe`` (``observe_numba``) is
    the shared :class:`~controllers.protocol.Sensor` with numpy (compiled) distances; so
    ``paper`` + ``observe`` is what ``CompositeController.step`` costs and ``paper_numba``
    + ``observe_numba`` what the simulator's compiled law costs. ``<name>_qps``: QPs solved
    per step. Best of ``repeats`` rounds, each replaying the same steps.
    """
    base, p0, phi = grid_controller(n)
    task = Task(base.law, GAINS, base.lengths, base.widths, base.links, dt=DT,
                report_radius=GAINS.R_a, v_tilde0=np.full(n, 0.3 + 0j))
    rng = np.random.default_rng(1)  # scattered velocities: neighbours close in, the CBF acts
    v0 = 0.3 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    out: dict[str, Any] = {"n": n, "steps": steps, "repeats": repeats}
    observe = {Proximity: np.inf, CompiledProximity: np.inf}
    table = controllers()
    for name in kinds or _available():
        timed = table[name]
        ctrl = make_controller(timed.kind, options=timed.options, engine=timed.engine)
        proximity = timed.proximity
        ctrl.reset(task)
        sensor = Sensor(task, proximity)
        # into motion (and caches warm), then every round replays the same steps
        *_, p, v = _control_loop(ctrl, sensor, p0, phi, v0, steps)
        start = copy.deepcopy((ctrl, sensor))
        best, solved = np.inf, 0
        for _ in range(repeats):
            c, s = copy.deepcopy(start)
            t_obs, t_ctrl, solved, *_ = _control_loop(c, s, p, phi, v, steps)
            best = min(best, t_ctrl)
            observe[proximity] = min(observe[proximity], t_obs)
        out[name] = 1e6 * best / steps / n
        out[f"{name}_qps"] = solved / steps
    out["observe"] = 1e6 * observe[Proximity] / steps / n
    out["observe_numba"] = 1e6 * observe[CompiledProximity] / steps / n
    return out


def print_controllers(rows: list[dict[str, Any]]) -> None:
    """The side-by-side table of :func:`measure_controllers` figures, one line per size."""
    if not rows:
        return
    table = controllers()
    names = [k for k in table if any(k in r for r in rows)]
    qps = [k for k in names if table[k].qps]
    print(f"controller microseconds per agent-step, best of {rows[0]['repeats']} rounds "
          "(closed loop on a double integrator; observe = the shared sensor; "
          "qps = QPs solved per step)")
    head = ["N", "observe", "obs_numba", *names,
            *(f"{k} qps" for k in qps)]
    width = [max(11, len(h)) for h in head]
    print(" ".join(f"{h:>{w}}" for h, w in zip(head, width, strict=True)))
    for r in rows:
        cells = [str(r["n"]), f"{r['observe']:.2f}", f"{r['observe_numba']:.2f}",
                 *(f"{r[k]:.2f}" if k in r else "-" for k in names),
                 *(f"{r[f'{k}_qps']:.1f}" if k in r else "-" for k in qps)]
        print(" ".join(f"{c:>{w}}" for c, w in zip(cells, width, strict=True)), flush=True)


#: The swarm of :func:`measure_stages`: a ring of n boxes 1 m apart, each sensing the next
#: two (circulant [1, 2]); sigma_3 = 0.66 (2 pi / n)^2, resolved up to well past 100,000.
RING = """
name: ring_{n}
agents: {{generator: formation, count: {n}, size: [0.6, 0.3], heading: 0.0, scale: 1.0}}
formation: {{polygon: {{radius: {radius}}}}}
sensing: {{circulant: [1, 2]}}
gains: {{alpha: auto, mu3: 5.0, mu4: 1.0, r_a: 0.1, R_a: 0.3, r_m: 4.5, R_m: 6.0, eps: 0.2}}
timing: {{duration: 1.0}}
"""
#: The stages of :func:`measure_stages`: once per scenario, then once per control step.
BUILD_STAGES = ("build", "validate", "prediction")
STEP_STAGES = ("step", "audit", "render")
#: Control steps :func:`measure_stages` times per size: each per-step figure is their median.
STAGE_STEPS = 15
#: The per-step target: a growth exponent at most this between 10,000 and 100,000 agents.
LINEAR_EXPONENT = 1.15


def measure_stages(n: int, steps: int = STAGE_STEPS) -> dict[str, Any]:
    """Seconds of every stage of a run of the :data:`RING` scenario of n agents, and bare
    pymunk's seconds per control step of the same boxes, in the same process.

    ``build``: ``Scenario.build`` (every check, the law); ``prediction``: the predicted
    final formation and settling time; ``validate``: what ``rectform validate`` does, the
    two together (each run once). Per control step, after one untimed step and frame:
    ``step`` (``Simulation.step``: pymunk, the controller, the audit, the records),
    ``audit`` (its clearance probe alone), ``render`` (one video frame at 1280 x 720) and
    ``bare_pymunk`` (the same bodies, in the same motion, stepped by pymunk alone for one
    control step: its substeps), timed one after the other in each of ``steps`` steps.
    Each per-step figure is the median over the steps; ``ratio`` holds each stage's ratio
    to bare pymunk: per step (the two timed a moment apart, under the same load) and then
    the median, for the build stages against bare pymunk's median.
    """
    import math
    import warnings

    from sim.diagnose.prediction import predict
    from sim.pipeline.simulation import Simulation
    from sim.scenario import loads
    from sim.video.frames import scene
    from sim.video.renderer import Renderer
    from sim.video.scene import Frame

    sc = loads(RING.format(n=n, radius=n / (2 * math.pi)))
    out: dict[str, Any] = {"n": n, "steps": steps}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the ring settles in days: the settling warning
        t0 = time.perf_counter()
        setup = sc.build()
        t1 = time.perf_counter()
        pred = predict(setup)
        pred.settle_time(setup.expect.settle_tolerance)
        t2 = time.perf_counter()
        sim = Simulation(setup)
    out |= {"build": t1 - t0, "prediction": t2 - t1, "validate": t2 - t0,
            "sigma_3": setup.law.spectrum.sigma_low}
    timed = (*STEP_STAGES, "bare_pymunk")
    seconds: dict[str, list[float]] = {key: [] for key in timed}
    renderer = Renderer(scene(setup))
    bare = World(setup.p0, setup.phi0, setup.v0, setup.lengths, setup.widths, setup.masses,
                 Rectangles(), clearance_radius=setup.clearance_radius)
    try:
        sim.step()  # the first step loads the kernels, the first frame the text
        renderer.draw(Frame(t=0.0, p=setup.p0, phi=setup.phi0))
        for _ in range(steps):
            t0 = time.perf_counter()
            sim.step()
            t1 = time.perf_counter()
            p, phi, _, _ = sim.world.state()
            sim.world.clearance(p, phi)
            t2 = time.perf_counter()
            renderer.draw(Frame(t=0.0, p=p, phi=phi))
            t3 = time.perf_counter()
            bare.take_motion(sim.world)
            t4 = time.perf_counter()
            for _ in range(setup.substeps):
                bare.space.step(setup.dt / setup.substeps)
            t5 = time.perf_counter()
            for key, dt in zip(timed, (t1 - t0, t2 - t1, t3 - t2, t5 - t4), strict=True):
                seconds[key].append(dt)
    finally:
        renderer.close()
        sim.close()
    base = np.array(seconds["bare_pymunk"])
    out |= {key: float(np.median(x)) for key, x in seconds.items()}
    ratio = {key: float(np.median(np.array(seconds[key]) / base)) for key in STEP_STAGES}
    ratio |= {key: out[key] / out["bare_pymunk"] for key in BUILD_STAGES}
    return out | {"ratio": ratio}


def growth(a: dict[str, Any], b: dict[str, Any], key: str, ratio: bool = False) -> float:
    """The growth exponent of ``key`` (its ratio to bare pymunk, with ``ratio``) between the
    rows ``a`` and ``b`` of :func:`measure_stages`: log(b / a) / log(n_b / n_a)."""
    x, y = (a["ratio"][key], b["ratio"][key]) if ratio else (a[key], b[key])
    return float(np.log(y / x) / np.log(b["n"] / a["n"]))


def print_stages(rows: list[dict[str, Any]]) -> None:
    """The table of :func:`measure_stages`: seconds, the ratio to bare pymunk's control step,
    and each stage's growth exponent between consecutive sizes; where bare pymunk itself
    grows faster than :data:`LINEAR_EXPONENT`, also each per-step stage's exponent relative
    to it (that of its ratio to bare pymunk: the growth that is not pymunk's)."""
    if not rows:
        return
    stages = (*BUILD_STAGES, *STEP_STAGES)
    steps = "/".join(sorted({str(r["steps"]) for r in rows}))
    print(f"stage seconds (x bare pymunk's control step of the same boxes, same run); ring of "
          f"n boxes, circulant [1, 2]; per-step stages: median of {steps} control steps, the "
          "ratio the median of the per-step ratios; build stages: one run each")
    print(f"{'N':>7} {'sigma_3':>9} {'bare s':>9} "
          + " ".join(f"{k:>20}" for k in stages))
    for r in rows:
        cells = [f"{r[k]:9.3g} ({r['ratio'][k]:7.3g}x)" for k in stages]
        print(f"{r['n']:>7} {r['sigma_3']:>9.2g} {r['bare_pymunk']:>9.3g} "
              + " ".join(f"{c:>20}" for c in cells))
    for a, b in itertools.pairwise(rows):
        print(f"growth exponent {a['n']} -> {b['n']}: " + ", ".join(
            f"{k} {growth(a, b, k):.2f}" for k in stages)
            + f", bare {growth(a, b, 'bare_pymunk'):.2f}")
        if growth(a, b, "bare_pymunk") > LINEAR_EXPONENT:
            print(f"  bare pymunk grows faster than {LINEAR_EXPONENT} here; relative to it "
                  "(the exponent of stage / bare: 0 grows as pymunk does): " + ", ".join(
                      f"{k} {growth(a, b, k, ratio=True):+.2f}" for k in STEP_STAGES))


def print_bench(figures: dict[str, Any]) -> None:
    repeats = "/".join(sorted({str(r["repeats"]) for r in figures["sizes"]}, reverse=True))
    print(f"microseconds per agent-step, median of {repeats} alternated rounds "
          f"(control dt {figures['dt']} s, "
          f"{figures['substeps']} physics substeps)")
    cols = (*STAGES, "total", "bare_pymunk", "bare_pymunk_at_rest")
    heads = (*STAGES, "total", "bare", "bare@rest")
    print(f"{'N':>6} " + " ".join(f"{c:>10}" for c in heads)
          + f" {'x bare':>7} {'x @rest':>7} {'per round':>9}")
    for r in figures["sizes"]:
        us = r["us_per_agent_step"]
        print(f"{r['n']:>6} " + " ".join(f"{us[c]:>10.2f}" for c in cols)
              + f" {r['ratio_to_bare_pymunk']:>7.2f} {r['ratio_to_bare_pymunk_at_rest']:>7.2f}"
              + f" {r['ratio_per_round']:>9.2f}")
    print("bare: pymunk alone, the same bodies coasting from the same poses and velocities;"
          " bare@rest: the same bodies at rest; per round: the median of each round's total"
          " over the bare round beside it")
    if figures.get("controllers"):
        print()
        print_controllers(figures["controllers"])
    if figures.get("stages"):
        print()
        print_stages(figures["stages"])
