"""A scenario you can step: ``reset``, ``step``, ``done``, ``result``, ``close``.

The control loop of the paper's agents, one control step per :meth:`Simulation.step`: the
pymunk world advances under the pending control (zero-order hold over the physics substeps),
the controller reads the poses back from the bodies and computes the next control, and
pymunk's audit measures every close pair. :func:`sim.run` is this loop plus the outputs.
"""

from __future__ import annotations

import cmath
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from controllers.kernels import CompiledController
from controllers.kernels.controller import CompiledProximity
from controllers.laplacian import FormationFit
from controllers.protocol import Controller, Observation, Report, Sensor
from controllers.registry import make_controller
from sim.diagnose.prediction import Prediction, predict, warn
from sim.diagnose.stall import StallDetector, held_pairs, stall_detector
from sim.record.metrics import StepRecorder
from sim.record.results import Result
from sim.record.summary import build_summary
from sim.scenario import Scenario, Setup, load
from sim.world.space import Clearance, Contact, World


class SimulationError(RuntimeError):
    """The state or the control became non-finite; the run stops, keeping its records."""


@dataclass(frozen=True)
class StepInfo:
    """One control step: the state read back from pymunk at ``t`` and the control computed.

    Attributes
    ----------
    t : float
        Time of the step (s).
    p, v : numpy.ndarray of complex, shape (n,)
        Centres and velocities read from the bodies.
    phi : numpy.ndarray of float, shape (n,)
        Headings.
    u : numpy.ndarray of complex, shape (n,)
        Accelerations the controller commands over ``[t, t + dt)``.
    p_tilde, v_tilde : numpy.ndarray of complex, shape (n,)
        The formation law's auxiliary states at ``t`` (eq. 4).
    observation : Observation
        What the agents knew: own states, sensed relative positions, the signed distances of
        every pair within the sensing radius and of the links, the messages heard.
    report : Report
        What the controller said: agents whose safety term acted, event counts (e.g. QP
        infeasibilities), and ``detail`` (the paper's law: its ``Diagnostics``, the three
        control terms, G and zeta).
    clearance : Clearance
        pymunk's clearance of every pair within the audit radius.
    contacts : tuple of Contact
        pymunk ``begin`` events since the previous step.
    stalled_since : float or None
        Start of the stall under way (the formation error stopped improving while a barrier
        holds some agents), None when there is none.
    """

    t: float
    p: NDArray[np.complex128]
    phi: NDArray[np.float64]
    v: NDArray[np.complex128]
    u: NDArray[np.complex128]
    p_tilde: NDArray[np.complex128]
    v_tilde: NDArray[np.complex128]
    observation: Observation
    report: Report
    clearance: Clearance
    contacts: tuple[Contact, ...]
    stalled_since: float | None


class Simulation:
    """One scenario in pymunk under the composite law, stepped by the caller.

    Parameters
    ----------
    scenario : path, Scenario or Setup
        What to simulate.
    seed : int, optional
        Overrides the scenario's seed (one run of a sweep).

    Examples
    --------
    >>> sim = Simulation("scenarios/theorem1_swap.yaml")   # doctest: +SKIP
    >>> while not sim.done:
    ...     info = sim.step()
    >>> sim.result().passed
    """

    def __init__(self, scenario: str | Path | Scenario | Setup, *,
                 seed: int | None = None) -> None:
        self._source = scenario
        self.reset(seed=seed)

    def reset(self, seed: int | None = None) -> None:
        """Start over from the initial state (``seed`` redraws a randomized scenario)."""
        s = self.setup = resolve(self._source, seed)
        self._source = s
        self.world = World(s.p0, s.phi0, s.v0, s.lengths, s.widths, s.masses, s.obstacles,
                           clearance_radius=s.clearance_radius)
        task = s.task()
        spec = s.controller
        # the built-ins compute the law with the compiled kernels (same outputs as numpy)
        self.controller: Controller = make_controller(spec.kind, spec.target, spec.options,
                                                      engine=CompiledController)
        self.controller.reset(task)
        self.sensor = Sensor(task, CompiledProximity)
        self._no_state = np.full(s.n, np.nan, complex)  # p~, v~ of a controller without them
        self.controller_seconds = self.sensor_seconds = 0.0
        self.prediction: Prediction = predict(s)  # the linear law's final formation
        warn(self.prediction, s.names)
        self.stalls: StallDetector = stall_detector(s)
        g = s.gains  # a barrier that is off holds nobody
        self._barriers = (g.R_a if g.avoidance else -np.inf, g.r_m if g.maintenance else np.inf)
        self._fit = FormationFit(s.law.beta)
        self.steps = round(s.duration / s.dt)
        self.recorder = StepRecorder(self.steps + 1, s.n, s.links, s.gains.R_a, s.gains.R_m)
        self._samples = _Samples(self.steps, max(1, round(1.0 / (s.sample_hz * s.dt))), s.n)
        self._k = 0
        self._u: NDArray[np.complex128] | None = None
        self._seen_contacts = 0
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

    def step(self) -> StepInfo:
        """Advance to the next control step and compute its control.

        Raises
        ------
        SimulationError
            When the state or the control becomes non-finite; :meth:`result` then reports
            ``status == "diverged"`` with what was recorded until then.
        """
        if self.done:
            why = "closed" if self._closed else "done"
            raise RuntimeError(f"the simulation is {why}; call reset() to start over")
        s, world, ctrl = self.setup, self.world, self.controller
        if self._u is not None:
            world.step(self._u, s.dt, s.substeps)
        t = self._k * s.dt
        try:
            p, phi, v = world.state()
            _check_finite(t, "state", p, phi, v)
            t0 = time.perf_counter()
            messages = ctrl.broadcast()
            t1 = time.perf_counter()
            obs = self.sensor.observe(t, p, phi, v, messages, self._leader_ref(t))
            t2 = time.perf_counter()
            a, report = ctrl.step(obs)
            if self._k:  # the first step loads the compiled kernels: not the controller's cost
                self.controller_seconds += time.perf_counter() - t2 + (t1 - t0)
                self.sensor_seconds += t2 - t1
            a = _checked_control(t, a, s.n, type(ctrl).__name__)
        except SimulationError as exc:
            self._failure = str(exc)
            raise
        clearance = world.clearance(p, phi)  # pymunk's own measure of every close pair
        self.recorder.record(t, p, v, a, obs.near, report.counts, report.maxima, clearance,
                             s.dt)
        # p~, v~ as the messages carried them (the law updates the leaders' v~ in place)
        pt = messages.get("p_tilde", self._no_state)
        vt = messages.get("v_tilde", self._no_state)
        if self._k % self._samples.stride == 0 or self._k == self.steps:
            self._samples.add(t, p, phi, v, pt, vt, a)
            # the stall window is seconds long: the sampling rate resolves it
            self.stalls.update(t, float(self._fit(p)[2]), np.abs(v),
                               held_pairs(obs.near, s.links, *self._barriers))
        new = tuple(world.contacts[self._seen_contacts:])
        self._seen_contacts = len(world.contacts)
        self._u = a
        self._k += 1
        return StepInfo(t, p, phi, v, a, pt, vt, obs, report, clearance, new,
                        self.stalls.since)

    def interrupt(self) -> None:
        """Mark the run as stopped by the user: :meth:`result` reports ``"interrupted"``."""
        self._interrupted = True

    def result(self) -> Result:
        """The summary and sampled trajectory of what has run so far.

        ``status`` is ``"completed"`` after the last step, ``"diverged"`` after a
        :class:`SimulationError`, ``"interrupted"`` after :meth:`interrupt`, and ``"stopped"``
        when the caller stopped stepping early.
        """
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
        summary = build_summary(self.setup, self.recorder, self.world.contacts, traj,
                                status, reason, wall, self.prediction, self.stalls.stalls(),
                                self._controller_block())
        return Result(self.setup, summary, traj, list(self.world.contacts))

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

    def _leader_ref(self, t: float) -> tuple[NDArray[np.complex128], NDArray[np.complex128],
                                             NDArray[np.complex128]] | None:
        """Leaders' reference position, velocity and acceleration at ``t``."""
        if not self.setup.leaders:
            return None
        refs = [traj.reference(t) for _, traj in self.setup.leaders]
        p, v, a = (np.array([r[q] for r in refs], complex) for q in range(3))
        return p, v, a


class _Samples:
    """The trajectory sampled every ``stride``-th control step, and at the last one."""

    def __init__(self, steps: int, stride: int, n: int) -> None:
        self.stride = stride
        m = steps // stride + 2
        self.count = 0
        self.data: dict[str, NDArray[np.generic]] = {"t": np.full(m, np.nan),
                                                     "phi": np.zeros((m, n))}
        for key in ("p", "v", "p_tilde", "v_tilde", "u"):
            self.data[key] = np.zeros((m, n), complex)

    def add(self, t: float, p: NDArray[np.complex128], phi: NDArray[np.float64],
            v: NDArray[np.complex128], pt: NDArray[np.complex128], vt: NDArray[np.complex128],
            a: NDArray[np.complex128]) -> None:
        m, d = self.count, self.data
        d["t"][m] = t
        d["p"][m], d["phi"][m], d["v"][m] = p, phi, v
        d["p_tilde"][m], d["v_tilde"][m], d["u"][m] = pt, vt, a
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
    return scenario.build(seed=seed)


def _checked_control(t: float, a: object, n: int, who: str) -> NDArray[np.complex128]:
    """The controller's accelerations as ``(n,)`` complex, finite (else SimulationError)."""
    out = np.asarray(a)
    if out.shape != (n,) or out.dtype.kind not in "iufcm":  # np.issubdtype(np.number)
        raise SimulationError(f"{who}.step returned accelerations of shape {out.shape} and "
                              f"dtype {out.dtype} at t = {t:.4f} s; allowed: ({n},) complex")
    _check_finite(t, "control", out)
    return out.astype(np.complex128, copy=False)


def _check_finite(t: float, what: str, *arrays: NDArray[np.generic]) -> None:
    # One sum per array: finite unless some value is not (or a sum overflowed, which the
    # element test below then clears). np.add.reduce: ndarray.sum's Python wrapper costs
    # more than the sum at small n.
    total = 0j
    for x in arrays:
        total += np.add.reduce(x, axis=None)
    if cmath.isfinite(total):
        return
    for x in arrays:
        bad = np.flatnonzero(~np.isfinite(x))
        if len(bad):
            raise SimulationError(
                f"non-finite {what} at t = {t:.4f} s for agent {int(bad[0])} "
                f"({len(bad)} value(s)); the run stopped and kept what it recorded. "
                "Try a smaller timing.dt, more timing.substeps, or a larger gains.eps.")
