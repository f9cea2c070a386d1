"""The stage list of a run: the six core stages, and after each the stages of the
disturbances that act there (none unless the scenario's ``disturbances:`` block sets them).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers.protocol import Controller, Sensor
from sim.pipeline.actuation import ActuationDelay, ActuatorNoise, GainError, RateLimit, Saturation
from sim.pipeline.environment import Wind
from sim.pipeline.faults import Faults
from sim.pipeline.network import MessageNetwork
from sim.pipeline.sensing import Dropout, HeadingBias, PoseNoise, SensingDelay
from sim.pipeline.stages import (
    Actuate,
    Communicate,
    Control,
    Judge,
    Physics,
    Sense,
    leader_reference,
)
from sim.pipeline.step import Stage
from sim.pipeline.streams import stream
from sim.scenario import Setup
from sim.scenario.disturbances import Disturbances, latency_steps
from sim.world.space import World

__all__ = ["Pipeline", "assemble"]


@dataclass
class Pipeline:
    """The stages of one control step, in order, and the core ones by name (their timers).

    ``disturbances`` are the stages a ``disturbances:`` block added, with the name of the
    block each belongs to; each has a ``summary()`` for summary.json (none without the
    block).
    """

    stages: list[Stage]
    sense: Sense
    communicate: Communicate
    control: Control
    disturbances: list[tuple[str, Any]] = field(default_factory=list)

    def names(self) -> list[str]:
        """The stages' class names, in order."""
        return [type(x).__name__ for x in self.stages]


def assemble(setup: Setup, world: World, controller: Controller, sensor: Sensor) -> Pipeline:
    """The pipeline of ``setup``: core stages, with its disturbances' stages in place."""
    d = setup.disturbances or Disturbances()
    early, late = _sensing_before(setup, d), _sensing_after(setup, d)
    sense = Sense(sensor, exact=not early)  # the stages after it replace what it measured
    communicate = Communicate(controller, sensor)
    control = Control(controller, sensor, leader_reference(setup.leaders))
    comms, actuation = _comms(setup, d, sensor), _actuation(setup, d)
    faults, environment = _faults(setup, d), _environment(setup, d)
    stages: list[Stage] = [Physics(world, setup.dt, setup.substeps), Judge(world), *early,
                           sense, *late, communicate, *comms, control, Actuate(),
                           *actuation, *faults, *environment]
    groups = {"sensing": early + late, "comms": comms, "actuation": actuation,
              "faults": faults, "environment": environment}
    return Pipeline(stages, sense, communicate, control,
                    [(name, x) for name, xs in groups.items() for x in xs])


def _sensing_before(setup: Setup, d: Disturbances) -> list[Any]:
    se, out = d.sensing, list[Any]()
    k = latency_steps(se.latency, setup.dt)
    if k:
        out.append(SensingDelay(k))
    if se.noise or se.heading_noise:
        out.append(PoseNoise(se.noise, se.heading_noise, setup.n,
                             stream(setup.seed, "sensing.noise")))
    return out


def _sensing_after(setup: Setup, d: Disturbances) -> list[Any]:
    se, out = d.sensing, list[Any]()
    bias = se.heading_bias
    if isinstance(bias, list) or bias:
        theta = (np.array(bias, float) if isinstance(bias, list) else
                 bias * stream(setup.seed, "sensing.heading_bias").standard_normal(setup.n))
        out.append(HeadingBias(theta, setup.law.sensing[:, 0]))
    if se.dropout:
        out.append(Dropout(se.dropout, len(setup.law.sensing),
                           stream(setup.seed, "sensing.dropout")))
    return out


def _comms(setup: Setup, d: Disturbances, sensor: Sensor) -> list[Any]:
    c = d.comms
    silent = [(i, f.at) for f, i in zip(d.faults, setup.fault_agents, strict=True)
              if f.kind == "silent"]
    hi = c.latency[1] if isinstance(c.latency, tuple) else c.latency
    if not (latency_steps(hi, setup.dt) or c.loss or silent):
        return []
    return [MessageNetwork(sensor.channels[:, 1], setup.dt, c.latency, c.loss, silent,
                           stream(setup.seed, "comms"))]


def _actuation(setup: Setup, d: Disturbances) -> list[Any]:
    a, n, out = d.actuation, setup.n, list[Any]()
    if a.gain_noise:
        out.append(GainError(a.gain_noise, n, stream(setup.seed, "actuation.gain_noise")))
    if a.noise:
        out.append(ActuatorNoise(a.noise, n, stream(setup.seed, "actuation.noise")))
    if a.rate_limit:
        out.append(RateLimit(a.rate_limit, setup.dt, n))
    if a.max_accel:
        out.append(Saturation(a.max_accel))
    k = latency_steps(a.latency, setup.dt)
    if k:
        out.append(ActuationDelay(k, n))
    return out


def _faults(setup: Setup, d: Disturbances) -> list[Any]:
    if not d.faults:
        return []
    return [Faults(d.faults, setup.fault_agents, setup.names, setup.dt)]


def _environment(setup: Setup, d: Disturbances) -> list[Any]:
    e = d.environment
    if e.wind == (0.0, 0.0) and (e.gust is None or not e.gust.std):
        return []
    return [Wind(e, setup.lengths, setup.widths, setup.masses, setup.dt,
                 stream(setup.seed, "environment.gust"))]
