"""The stage list of a run: the six core stages, and after each the stages of the
disturbances that act there (none unless the scenario's ``disturbances:`` block sets them).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers.protocol import Controller, Sensor
from sim.pipeline.actuation import SpeedLimit
from sim.pipeline.sensing import SensingDelay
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
from sim.scenario.disturbances import SLOTS, STAGES, Disturbances, latency_steps, stages
from sim.scenario.dynamics import limits, model_of
from sim.world.space import World

__all__ = ["ARGS", "Pipeline", "assemble"]


@dataclass
class Pipeline:
    """The stages of one control step, in order, and the core ones by name (their timers).

    ``disturbances`` are the stages a ``disturbances:`` block added, with the name of the
    block each belongs to; each has a ``summary()`` for summary.json (none without the
    block). ``dynamics`` are the stages of the ``dynamics:`` block (the double
    integrator's speed limit), for summary.json's ``dynamics`` block.
    """

    stages: list[Stage]
    sense: Sense
    communicate: Communicate
    control: Control
    disturbances: list[tuple[str, Any]] = field(default_factory=list)
    dynamics: list[SpeedLimit] = field(default_factory=list)

    def names(self) -> list[str]:
        """The stages' class names, in order."""
        return [type(x).__name__ for x in self.stages]


def assemble(setup: Setup, world: World, controller: Controller, sensor: Sensor) -> Pipeline:
    """The pipeline of ``setup``: core stages, with its disturbances' stages in place
    (:data:`sim.scenario.disturbances.STAGES`, each built by its class from :data:`ARGS`)."""
    d = setup.disturbances or Disturbances()
    slots: dict[str, list[Any]] = {slot: [] for slot in SLOTS}
    for name in stages(d, setup.dt):
        row = STAGES[name]
        module, _, cls = row.target.partition(":")
        slots[row.slot].append(getattr(importlib.import_module(module), cls)(
            *ARGS[name](setup, d, sensor)))
    early, late = slots["sensing_before"], slots["sensing_after"]
    delay = next((x.k for x in early if isinstance(x, SensingDelay)), 0)  # Sense recalls
    sense = Sense(sensor, exact=not early, recall=delay)
    communicate = Communicate(controller, sensor)
    control = Control(controller, sensor, leader_reference(setup.leaders),
                      world.dynamics.controlled)
    own = _speed_limit(setup)
    stages_: list[Stage] = [Physics(world, setup.dt, setup.substeps), Judge(world), *early,
                            sense, *late, communicate, *slots["comms"], control, Actuate(),
                            *slots["actuation"], *own, *slots["faults"], *slots["environment"]]
    groups = {"sensing": early + late, "comms": slots["comms"],
              "actuation": slots["actuation"], "faults": slots["faults"],
              "environment": slots["environment"]}
    return Pipeline(stages_, sense, communicate, control,
                    [(name, x) for name, xs in groups.items() for x in xs], own)


def _speed_limit(setup: Setup) -> list[Any]:
    """The double integrator's own speed limit (``dynamics.max_speed``), where one is set."""
    if model_of(setup.dynamics) != "double_integrator":
        return []
    cap = limits(setup.dynamics)["max_speed"]
    return [SpeedLimit(cap, setup.dt)] if np.isfinite(cap).any() else []


def _bias(setup: Setup, d: Disturbances, sensor: Sensor) -> tuple[Any, ...]:
    bias = d.sensing.heading_bias
    theta = (np.array(bias, float) if isinstance(bias, list) else
             bias * stream(setup.seed, "sensing.heading_bias").standard_normal(setup.n))
    return theta, setup.law.sensing[:, 0]


def _comms(setup: Setup, d: Disturbances, sensor: Sensor) -> tuple[Any, ...]:
    c = d.comms
    silent = [(i, f.at) for f, i in zip(d.faults, setup.fault_agents, strict=True)
              if f.kind == "silent"]
    return (sensor.channels[:, 1], setup.dt, c.latency, c.loss, silent,
            stream(setup.seed, "comms"))


Args = Callable[[Setup, Disturbances, Sensor], tuple[Any, ...]]
#: The constructor's arguments of each disturbance stage (:data:`STAGES`), by name.
ARGS: dict[str, Args] = {
    "sensing.latency": lambda s, d, _: (latency_steps(d.sensing.latency, s.dt),),
    "sensing.noise": lambda s, d, _: (d.sensing.noise, d.sensing.heading_noise, s.n,
                                      stream(s.seed, "sensing.noise")),
    "sensing.heading_bias": _bias,
    "sensing.dropout": lambda s, d, _: (d.sensing.dropout, len(s.law.sensing),
                                        stream(s.seed, "sensing.dropout")),
    "comms": _comms,
    "actuation.gain_noise": lambda s, d, _: (d.actuation.gain_noise, s.n,
                                             stream(s.seed, "actuation.gain_noise")),
    "actuation.noise": lambda s, d, _: (d.actuation.noise, s.n,
                                        stream(s.seed, "actuation.noise")),
    "actuation.rate_limit": lambda s, d, _: (d.actuation.rate_limit, s.dt, s.n),
    "actuation.max_accel": lambda s, d, _: (d.actuation.max_accel,),
    "actuation.latency": lambda s, d, _: (latency_steps(d.actuation.latency, s.dt), s.n),
    "faults": lambda s, d, _: (d.faults, s.fault_agents, s.names, s.dt),
    "environment": lambda s, d, _: (d.environment, s.lengths, s.widths, s.masses, s.dt,
                                    stream(s.seed, "environment.gust")),
}
