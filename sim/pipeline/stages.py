"""The six stages every control step runs, in this order within one ``step()``:

physics (advance over the interval the last actuation held), judge (pymunk's audit of the
state reached), sense, communicate, control (what the controller wants), actuate (what the
robots will do). The disturbances of a scenario add stages of their own after the one they
act on (:mod:`sim.pipeline.assemble`); these know nothing of them.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from controllers.protocol import Controller, LeaderRef, Measurement, Sensor
from sim.pipeline.step import Step, check_finite, checked_control
from sim.scenario.trajectory import Trajectory
from sim.world.dynamics import State
from sim.world.space import World

__all__ = ["Actuate", "Communicate", "Control", "Judge", "Physics", "Sense", "leader_reference",
           "no_state"]

_C = NDArray[np.complex128]
_F = NDArray[np.float64]


class Physics:
    """pymunk advances one control step under the held actuation (zero-order hold over the
    substeps), then the true state is read back from the bodies."""

    def __init__(self, world: World, dt: float, substeps: int) -> None:
        self.world, self.dt, self.substeps = world, dt, substeps

    def __call__(self, s: Step) -> None:
        if s.u is not None:
            self.world.step(s.u if s.push is None else s.u + s.push, self.dt, self.substeps)
        s.p, s.phi, s.v, s.omega = self.world.state()
        check_finite(s.t, "state", s.p, s.phi, s.v)
        s.seen_p, s.seen_phi, s.seen_v = s.p, s.phi, s.v


class Judge:
    """pymunk's audit: the clearance of every close pair at ``t`` and the contacts since the
    previous step. It never uses the controllers' geometry."""

    def __init__(self, world: World) -> None:
        self.world = world
        self._seen = 0

    def __call__(self, s: Step) -> None:
        w = self.world
        s.clearance = w.clearance(s.p, s.phi)
        s.contacts = tuple(w.contacts[self._seen:])
        self._seen = len(w.contacts)


class Sense:
    """The sensors: distances, relative positions and relative velocities of what they see.

    ``exact`` (no sensing stage before this one): what they see is the true state, and one
    measurement serves the controller and the records (the stages after this one, compass
    bias and dropout, replace ``Step.measured`` and leave ``Step.truth`` as measured).
    ``recall`` steps of true measurements are kept (a sensing delay's reach): where what the
    sensors see is a true state of those steps, the very arrays (a delay without noise),
    its measurement serves again, the same values as measuring it twice.
    """

    def __init__(self, sensor: Sensor, exact: bool, recall: int = 0) -> None:
        self.sensor, self.exact = sensor, exact
        self.seconds = 0.0
        self._past: deque[tuple[_C, _F, _C, Measurement]] | None = (
            deque(maxlen=recall + 1) if recall else None)

    def __call__(self, s: Step) -> None:
        t0 = time.perf_counter()
        truth = s.truth = self.sensor.measure(s.p, s.phi, s.v)
        s.measured = truth if self.exact else self._sensed(s, truth)
        if s.k:  # the first step loads the compiled kernels: not the sensor's cost
            self.seconds += time.perf_counter() - t0

    def _sensed(self, s: Step, truth: Measurement) -> Measurement:
        """The measurement of what the sensors see: the one made of it, where that is a
        true state of the last ``recall`` steps; else measured."""
        if self._past is not None:
            self._past.append((s.p, s.phi, s.v, truth))
            for p, phi, v, m in self._past:
                if p is s.seen_p and phi is s.seen_phi and v is s.seen_v:
                    return m
        return self.sensor.measure(s.seen_p, s.seen_phi, s.seen_v)


class Communicate:
    """Every agent broadcasts; each channel delivers the sender's message at once (a
    communication stage may delay or drop it)."""

    def __init__(self, controller: Controller, sensor: Sensor) -> None:
        self.controller, self.sensor = controller, sensor
        self.controller_seconds = self.sensor_seconds = 0.0

    def __call__(self, s: Step) -> None:
        t0 = time.perf_counter()
        s.messages = self.controller.broadcast()
        t1 = time.perf_counter()
        s.inbox = self.sensor.deliver(s.messages)
        if s.k:
            self.controller_seconds += t1 - t0
            self.sensor_seconds += time.perf_counter() - t1


class Control:
    """The controller reads its observation and says what it wants: accelerations held
    over ``[t, t + dt)`` and a report. Its own position and velocity are those of the point
    its dynamics model drives (the centre, for the double integrator); the geometry it
    senses is that of the boxes."""

    def __init__(self, controller: Controller, sensor: Sensor,
                 leader_ref: Callable[[float], LeaderRef | None],
                 point: Callable[[State], tuple[NDArray[np.complex128],
                                                NDArray[np.complex128]]]) -> None:
        self.controller, self.sensor, self.leader_ref = controller, sensor, leader_ref
        self.point = point  # the point the command drives (the dynamics model's)
        self.n = sensor.task.n
        self.who = type(controller).__name__
        self.seconds = 0.0

    def __call__(self, s: Step) -> None:
        assert s.measured is not None
        p, v = self.point(State(s.p, s.phi, s.v, s.omega))
        obs = s.observation = self.sensor.observation(s.t, p, s.phi, v, s.measured,
                                                      s.inbox, self.leader_ref(s.t),
                                                      omega=s.omega)
        t0 = time.perf_counter()
        returned = self.controller.step(obs)
        if s.k:
            self.seconds += time.perf_counter() - t0
        s.a, s.report = checked_control(s.t, returned, self.n, self.who)


class Actuate:
    """What the robots do: the controller's accelerations, as given (an actuation stage may
    limit, perturb or delay them)."""

    def __call__(self, s: Step) -> None:
        s.u = s.a


def leader_reference(leaders: tuple[tuple[int, Trajectory], ...]
                     ) -> Callable[[float], LeaderRef | None]:
    """Leaders' reference position, velocity and acceleration as a function of time."""
    if not leaders:
        return lambda t: None
    trajectories = [traj for _, traj in leaders]

    def at(t: float) -> LeaderRef:
        refs = [traj.reference(t) for traj in trajectories]
        p, v, a = (np.array([r[q] for r in refs], complex) for q in range(3))
        return p, v, a

    return at


def no_state(n: int) -> NDArray[np.complex128]:
    """p~, v~ of a controller without them."""
    return np.full(n, np.nan, complex)
