"""A scenario you can step: ``reset``, ``step``, ``done``, ``result``, ``close``.

One :meth:`Simulation.step` is one control step, an explicit pipeline of stages
(:mod:`sim.pipeline.stages`): pymunk advances under the held actuation, pymunk's audit
judges the state reached, the sensors measure it, the agents communicate, the controller
says what it wants, the actuators say what the robots do. What the step computed comes
out as one :class:`~sim.core.info.StepInfo`, which the recorder, the stall detector
and the video read. :func:`sim.run` is this loop plus the outputs.
"""

from __future__ import annotations

import time
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controllers.laplacian import FormationFit
from controllers.protocol import Controller, Sensor, observed
from controllers.registry import make_controller
from sim.core.errors import shown
from sim.core.info import StepInfo
from sim.core.summary import Status
from sim.diagnose.margins import Margins, comms_latency, warn_setup
from sim.diagnose.margins import margins as predict_margins
from sim.diagnose.prediction import Prediction, predict, warn, warn_settling
from sim.diagnose.stall import StallDetector, held_pairs, stall_detector
from sim.pipeline.assemble import Pipeline, assemble
from sim.pipeline.engine import COMPILED, Engine
from sim.pipeline.stages import no_state
from sim.pipeline.step import SimulationError, Stage, Step
from sim.record.causes import CauseRecorder, rules
from sim.record.metrics import StepRecorder
from sim.record.results import Result
from sim.record.summary import build_summary
from sim.scenario import Scenario, Setup, load
from sim.scenario.dynamics import limits, model_of
from sim.world.dynamics import load as load_dynamics
from sim.world.space import World

__all__ = ["Simulation", "SimulationError", "StepInfo", "resolve"]

class Simulation:
    """One scenario in pymunk under its controller, stepped by the caller.

    Parameters
    ----------
    scenario : path, Scenario or Setup
        What to simulate.
    seed : int, optional
        Overrides the scenario's seed (one run of a sweep).
    engine : Engine
        What computes the built-in controllers' law and the sensor's distances: the
        compiled kernels (default) or :data:`~sim.pipeline.engine.REFERENCE`, the numpy
        reference (same numbers).
    margins : bool
        Predict the latency margin and the compass-bias limit (:mod:`sim.diagnose.margins`)
        for ``summary.json``'s ``prediction``; they are predicted anyway when the scenario
        sets a fixed ``disturbances.comms.latency`` (and a latency beyond half the margin
        is warned about).
    contacts : bool
        False lets the boxes pass through each other and the obstacles (no contact can
        happen or be recorded): the benchmark's reference run (:mod:`sim.benchmark.reference`).

    Examples
    --------
    >>> sim = Simulation("scenarios/theorem1_swap.yaml")   # doctest: +SKIP
    >>> while not sim.done:
    ...     info = sim.step()
    >>> sim.result().passed
    """

    def __init__(self, scenario: str | Path | Scenario | Setup, *,
                 seed: int | None = None, engine: Engine = COMPILED,
                 margins: bool = False, contacts: bool = True) -> None:
        self._source = scenario
        self.engine = engine
        self._margins = margins
        self._contacts = contacts
        self.reset(seed=seed)

    def reset(self, seed: int | None = None) -> None:
        """Start over from the initial state (``seed`` redraws a randomized scenario)."""
        s = self.setup = resolve(self._source, seed)
        self._source = s
        dynamics = load_dynamics(model_of(s.dynamics))
        self.world = World(s.p0, s.phi0, s.v0, s.lengths, s.widths, s.masses, s.obstacles,
                           clearance_radius=s.clearance_radius,
                           dynamics=partial(dynamics, limits=limits(s.dynamics)),
                           contacts=self._contacts)
        spec = s.controller
        self.controller: Controller = make_controller(spec.kind, spec.target, spec.options,
                                                      engine=self.engine.law)
        self.world.dynamics.accept(self.controller.command)
        # observed: what the audit compares and what the controller senses
        task = observed(s.task(), self.controller)
        self.controller.reset(task)
        self.sensor = Sensor(task, self.engine.proximity)
        self.pipeline: Pipeline = assemble(s, self.world, self.controller, self.sensor)
        self._step = Step()
        # observe() runs the stages before this index, step() the rest
        self._split = self.pipeline.stages.index(self.pipeline.control) + 1
        self._observed = False
        self._no_state = no_state(s.n)  # p~, v~ of a controller without them
        # the linear law's final formation
        self.prediction: Prediction = predict(s, self.engine.separation)
        warn(self.prediction, s.names, obstacle_names=s.obstacle_names)
        warn_settling(self.prediction, s.expect.settle_tolerance, s.duration)
        # the margins are predicted when asked for or when messages are late; they analyse
        # the sampled double integrator (controllers.dynamics.HoldMap)
        self.margins: Margins | None = (
            predict_margins(s) if dynamics.model.sampled
            and (self._margins or comms_latency(s) is not None) else None)
        if self.margins is not None:
            warn_setup(s, self.margins)
        self.stalls: StallDetector = stall_detector(s, self.prediction.decay_rate)
        g = s.gains  # a barrier that is off holds nobody
        self._barriers = (g.R_a if g.avoidance else -np.inf, g.r_m if g.maintenance else np.inf)
        self._fit = FormationFit(s.law.beta)
        self.steps = round(s.duration / s.dt)
        self.recorder = StepRecorder(self.steps + 1, s.n, s.links, s.gains.R_a, s.gains.R_m)
        self.causes = CauseRecorder(s.gains, s.lengths, s.widths, s.obstacles, s.links,
                                    rules(spec.kind, self.controller, s.gains))
        self._samples = _Samples(self.steps, max(1, round(1.0 / (s.sample_hz * s.dt))), s.n,
                                 omega=bool(s.dynamics))
        self._k = 0
        self._failure: str | None = None
        self._interrupted = self._closed = False
        self._wall0 = time.perf_counter()

    @property
    def done(self) -> bool:
        """True once the last step (t = duration) was taken, or the state diverged."""
        return self._k > self.steps or self._failure is not None or self._closed

    @property
    def t(self) -> float:
        """Time of the next step."""
        return self._k * self.setup.dt

    @property
    def controller_seconds(self) -> float:
        """Time in the controller's ``broadcast`` and ``step``, all steps but the first."""
        return self.pipeline.communicate.controller_seconds + self.pipeline.control.seconds

    @property
    def sensor_seconds(self) -> float:
        """Time in the sensors and the channels, all steps but the first."""
        return self.pipeline.sense.seconds + self.pipeline.communicate.sensor_seconds

    def observe(self) -> Step:
        """Run the next control step up to and including its controller; :meth:`step`
        finishes it.

        Between the two a caller may replace ``Step.a``, the command the actuators receive
        this step (:mod:`sim.env` puts a policy's actions there); the returned
        :class:`~sim.pipeline.step.Step` is otherwise read-only. Calling it again before
        :meth:`step` returns the same step.

        Raises
        ------
        SimulationError
            As :meth:`step`.
        """
        st = self._step
        if self._observed:
            return st
        if self.done:
            why = "closed" if self._closed else "done"
            raise RuntimeError(f"the simulation is {why}; call reset() to start over")
        st.k, st.t = self._k, self._k * self.setup.dt
        st.events = {}
        self._run(self.pipeline.stages[: self._split])
        self._observed = True
        return st

    def step(self) -> StepInfo:
        """Advance to the next control step and compute its control (or finish the step
        :meth:`observe` began).

        Raises
        ------
        SimulationError
            When the state or the control becomes non-finite; :meth:`result` then reports
            ``status == "diverged"`` with what was recorded until then.
        """
        st = self.observe()
        self._run(self.pipeline.stages[self._split:])
        self._observed = False
        info = self._info(st)
        self.recorder.record(info, self.setup.dt)
        self.causes.record(info, self.recorder)
        self._k += 1
        return info

    def _run(self, stages: list[Stage]) -> None:
        try:
            for stage in stages:
                stage(self._step)
        except SimulationError as exc:
            self._failure = str(exc)
            raise

    def _info(self, st: Step) -> StepInfo:
        """The StepInfo of the step the stages just ran; samples it, feeds the stall
        detector."""
        s = self.setup
        assert st.observation is not None and st.report is not None
        assert st.truth is not None and st.clearance is not None and st.u is not None
        # p~, v~ as the messages carried them (the law updates the leaders' v~ in place)
        pt = st.messages.get("p_tilde", self._no_state)
        vt = st.messages.get("v_tilde", self._no_state)
        if self._k % self._samples.stride == 0 or self._k == self.steps:
            self._samples.add(st.t, st.p, st.phi, st.v, pt, vt, st.a, st.omega)
            # the stall window is seconds long: the sampling rate resolves it
            ref = st.observation.leader_ref
            driven = ref is not None and bool(np.any(ref[1] != 0) or np.any(ref[2] != 0))
            self.stalls.update(st.t, float(self._fit(st.p)[2]), np.abs(st.v),
                               held_pairs(st.truth.near, s.links, *self._barriers),
                               driven=driven)
        return StepInfo(st.t, st.p, st.phi, st.v, st.a, st.u, pt, vt, st.observation,
                        st.report, st.truth.near, st.clearance, st.contacts,
                        self.stalls.since, st.events, st.failed)

    def interrupt(self) -> None:
        """Mark the run as stopped by the user: :meth:`result` reports ``"interrupted"``."""
        self._interrupted = True

    def result(self) -> Result:
        """The summary and sampled trajectory of what has run so far.

        ``status`` is ``"completed"`` after the last step, ``"diverged"`` after a
        :class:`SimulationError`, ``"interrupted"`` after :meth:`interrupt`, and ``"stopped"``
        when the caller stopped stepping early.
        """
        status: Status
        if self._failure is not None:
            status, reason = "diverged", self._failure
        elif self._interrupted:
            status, reason = "interrupted", "interrupted by the user (Ctrl-C)"
        elif self._k > self.steps:
            status, reason = "completed", None
        else:
            status, reason = "stopped", f"stopped at t = {self.t:g} s of {self.setup.duration:g} s"
        traj = self.trajectory()
        wall = time.perf_counter() - self._wall0
        disturbances = (self._disturbances_block(traj) if self.setup.disturbances is not None
                        else None)
        summary = build_summary(self.setup, self.recorder, self.world.contacts, traj,
                                status, reason, wall, self.prediction, self.stalls.stalls(),
                                self._controller_block(), self.causes.block(), disturbances,
                                self.margins,
                                self._dynamics_block() if self.setup.dynamics else None)
        return Result(self.setup, summary, traj, list(self.world.contacts))

    def _disturbances_block(self, traj: dict[str, NDArray[np.generic]]) -> dict[str, Any]:
        """summary.json's ``disturbances``: the block as given, and what each stage did."""
        s = self.setup
        assert s.disturbances is not None
        out: dict[str, Any] = {"given": s.disturbances.model_dump(mode="json"),
                               "steps": self.recorder.k}
        for name, stage in self.pipeline.disturbances:
            if name == "faults":
                out["faults"] = stage.summary()
            else:
                out.setdefault(name, {}).update(stage.summary())
        if s.fault_agents:
            out["surviving"] = self._surviving(traj)
        return out

    def _dynamics_block(self) -> dict[str, Any]:
        """summary.json's ``dynamics``: the model and what its limits did."""
        out: dict[str, Any] = {"model": model_of(self.setup.dynamics),
                               **self.world.dynamics.summary()}
        for stage in self.pipeline.dynamics:
            out |= stage.summary()
        return out

    def _surviving(self, traj: dict[str, NDArray[np.generic]]) -> dict[str, Any]:
        """The agents without a fault, and their final formation error."""
        survive = np.ones(self.setup.n, bool)
        survive[list(self.setup.fault_agents)] = False
        p = traj["p"]
        error = None
        if survive.sum() >= 2 and len(p):
            error = float(FormationFit(self.setup.law.beta[survive])(p[-1, survive])[2])
        return {"agents": np.flatnonzero(survive).tolist(), "final_formation_error": error}

    def _controller_block(self) -> dict[str, Any]:
        """summary.json's ``controller``: what ran, what it reported, what it cost."""
        spec, rec = self.setup.controller, self.recorder
        agent_steps = max((rec.k - 1) * self.setup.n, 1)  # the timed steps: all but the first
        return {"kind": spec.kind, "target": spec.target, "options": dict(spec.options),
                "class": type(self.controller).__name__, "counts": dict(rec.counts),
                "maxima": dict(rec.maxima), "peak_u": rec.peak_u,
                "us_per_agent_step": 1e6 * self.controller_seconds / agent_steps,
                "sensor_us_per_agent_step": 1e6 * self.sensor_seconds / agent_steps}

    def trajectory(self) -> dict[str, NDArray[np.generic]]:
        """The sampled trajectory and per-step series (the arrays of ``trajectory.npz``)."""
        s = self.setup
        out = self._samples.arrays()
        out["formation_error"] = np.asarray(self._fit(out["p"])[2])
        out.update(self.recorder.trimmed())
        c = self.world.contacts
        out["contact_t"] = np.array([x.t for x in c], float)
        out["contact_kind"] = np.array([x.kind for x in c], np.int64)
        out["contact_i"] = np.array([x.i for x in c], np.int64)
        out["contact_j"] = np.array([x.j for x in c], np.int64)
        out["contact_point"] = np.array([x.point for x in c], complex)
        out["lengths"], out["widths"] = s.lengths, s.widths
        out["beta"], out["links"], out["sensing"] = s.law.beta, s.links, s.law.sensing
        out["obstacles_c"], out["obstacles_phi"] = s.obstacles.c, s.obstacles.phi
        out["obstacles_l"], out["obstacles_w"] = s.obstacles.l, s.obstacles.w
        return out

    def close(self) -> None:
        """Stop stepping and drop the pymunk spaces; :meth:`result` still works."""
        self._closed = True
        self.world.close()

class _Samples:
    """The trajectory sampled every ``stride``-th control step, and at the last one.

    ``omega`` (the angular rates) is recorded for a scenario with a ``dynamics:`` block; a
    trajectory without one has the arrays, and so the digest, it has without the block.
    """

    def __init__(self, steps: int, stride: int, n: int, *, omega: bool) -> None:
        self.stride = stride
        m = steps // stride + 2
        self.count = 0
        self.data: dict[str, NDArray[np.generic]] = {"t": np.full(m, np.nan),
                                                     "phi": np.zeros((m, n))}
        for key in ("p", "v", "p_tilde", "v_tilde", "u"):
            self.data[key] = np.zeros((m, n), complex)
        if omega:
            self.data["omega"] = np.zeros((m, n))

    def add(self, t: float, p: NDArray[np.complex128], phi: NDArray[np.float64],
            v: NDArray[np.complex128], pt: NDArray[np.complex128], vt: NDArray[np.complex128],
            a: NDArray[np.complex128], omega: NDArray[np.float64]) -> None:
        m, d = self.count, self.data
        d["t"][m] = t
        d["p"][m], d["phi"][m], d["v"][m] = p, phi, v
        d["p_tilde"][m], d["v_tilde"][m], d["u"][m] = pt, vt, a
        if "omega" in d:
            d["omega"][m] = omega
        self.count += 1

    def arrays(self) -> dict[str, NDArray[np.generic]]:
        return {k: x[: self.count] for k, x in self.data.items()}


def resolve(scenario: str | Path | Scenario | Setup, seed: int | None = None) -> Setup:
    """A Setup from a path, a loaded Scenario or a Setup (``seed`` overrides the file's)."""
    if isinstance(scenario, Setup):
        if seed is not None and seed != scenario.seed:
            return scenario.scenario.build(seed=seed)
        return scenario
    if isinstance(scenario, str | Path):
        scenario = load(scenario)
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario: got {type(scenario).__name__} {shown(scenario)}; allowed: "
                        "a path to a scenario file, a Scenario (sim.scenario.loads) or a Setup")
    return scenario.build(seed=seed)
