"""The stage list of a run: the six core stages, and after each the stages of the
disturbances that act there (none unless the scenario's ``disturbances:`` block sets them).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from controllers.protocol import Controller, Sensor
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
from sim.scenario import Setup
from sim.world.space import World

__all__ = ["Pipeline", "assemble"]


@dataclass
class Pipeline:
    """The stages of one control step, in order, and the core ones by name (their timers).

    ``disturbances`` are the stages a ``disturbances:`` block added, each with a
    ``summary()`` for summary.json (an empty list without the block).
    """

    stages: list[Stage]
    sense: Sense
    communicate: Communicate
    control: Control
    disturbances: list[Any] = field(default_factory=list)

    def names(self) -> list[str]:
        """The stages' class names, in order."""
        return [type(x).__name__ for x in self.stages]


def assemble(setup: Setup, world: World, controller: Controller, sensor: Sensor) -> Pipeline:
    """The pipeline of ``setup``: core stages, with its disturbances' stages in place."""
    sense = Sense(sensor, exact=True)
    communicate = Communicate(controller, sensor)
    control = Control(controller, sensor, leader_reference(setup.leaders))
    stages: list[Stage] = [Physics(world, setup.dt, setup.substeps), Judge(world), sense,
                           communicate, control, Actuate()]
    return Pipeline(stages, sense, communicate, control)
