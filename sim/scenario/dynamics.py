"""The ``dynamics:`` block: how the boxes move under the controller's command (docs/scenarios.md,
"Dynamics"). Absent, every box is the double integrator of eq. (2).

One block for the whole fleet, or a list with one block per agent (in the order of
``agents:``); every entry of a list names the same model. :func:`per_agent` resolves it into
one block per agent with its preset applied.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal, Union

import numpy as np
from annotated_types import MaxLen, MinLen
from numpy.typing import NDArray
from pydantic import Discriminator, Field, Tag, model_validator

from sim.scenario.errors import Where, fail, fmt
from sim.scenario.fields import MAX_AGENTS, Model, Name, Pos, is_list, tagger
from sim.world.dynamics import MODELS

__all__ = ["PRESETS", "UNICYCLE_FIELDS", "DynamicsBlock", "DynamicsSpec", "limits", "model_of",
           "per_agent"]

#: The fields only a differential-drive (unicycle) model has.
UNICYCLE_FIELDS = ("projection", "max_angular_speed", "max_wheel_speed", "wheel_radius",
                   "wheel_base", "max_force", "max_torque")
_REQUIRED = ("projection", "max_wheel_speed", "wheel_radius", "wheel_base")
#: Robots whose figures a block may start from: the Robotarium's GRITSbot
#: (rps/robotarium_abc.py). Its robots are velocity-commanded; the preset copies geometry
#: and limits, not that model, and the mass is the agents' own.
PRESETS: dict[str, dict[str, float]] = {
    "gritsbot": {"wheel_radius": 0.016, "wheel_base": 0.105, "max_speed": 0.2,
                 "max_wheel_speed": 12.5, "max_angular_speed": 3.64, "projection": 0.05},
}
_WHEEL_RTOL = 1e-12  # max_speed may equal max_wheel_speed * wheel_radius up to rounding


class DynamicsSpec(Model):
    """The dynamics model of the fleet (or of one agent), by its name in
    :data:`sim.world.dynamics.MODELS`, with its limits."""

    model: Name = Field(
        "double_integrator",
        description="double_integrator: eq. 2, F = m u at the centre, no torque (the "
        "default); unicycle: a differential-drive box that moves only along its heading, "
        "driven through the point projection ahead of its centre.",
        json_schema_extra={"enum": list(MODELS)},
    )
    preset: Literal["gritsbot"] | None = Field(
        None, description="unicycle: start from a robot's figures (gritsbot: the Robotarium's "
        "wheel radius 0.016 m, base 0.105 m, 0.2 m/s, 12.5 rad/s per wheel, 3.64 rad/s, "
        "projection 0.05 m); every field given overrides it."
    )
    max_speed: Pos | None = Field(
        None, description="Speed limit (m/s). double_integrator: the actuation keeps |v| at "
        "most this, counted when it acts; unicycle: the forward speed (default "
        "max_wheel_speed x wheel_radius, and never above it)."
    )
    projection: Pos | None = Field(
        None, description="unicycle: distance (m) ahead of the centre of the point the "
        "controller drives."
    )
    max_angular_speed: Pos | None = Field(
        None, description="unicycle: angular speed limit (rad/s; default what the wheels "
        "allow, 2 max_wheel_speed wheel_radius / wheel_base)."
    )
    max_wheel_speed: Pos | None = Field(None, description="unicycle: wheel speed limit (rad/s).")
    wheel_radius: Pos | None = Field(None, description="unicycle: wheel radius (m).")
    wheel_base: Pos | None = Field(
        None, description="unicycle: distance between the wheels (m); the axle is at the "
        "box's centre."
    )
    max_force: Pos | None = Field(None, description="unicycle: bound on the drive force (N).")
    max_torque: Pos | None = Field(None, description="unicycle: bound on the torque (N m).")

    @model_validator(mode="after")
    def _consistent(self) -> DynamicsSpec:
        # The table, not a Literal: a model is added by one row of MODELS.
        if self.model not in MODELS:
            raise fail(("model",), self.model, f"one of {', '.join(MODELS)}")
        if self.model not in ("double_integrator", "unicycle") and self.max_speed is not None:
            raise fail(("max_speed",), self.max_speed,
                       f"no max_speed for model {self.model} (double_integrator and unicycle "
                       "have one)")
        if self.model != "unicycle":
            for name in ("preset", *UNICYCLE_FIELDS):
                if getattr(self, name) is not None:
                    raise fail((name,), getattr(self, name),
                               f"no {name} for model {self.model} (a unicycle field)")
            return self
        full = self.resolved()
        for name in _REQUIRED:
            if getattr(full, name) is None:
                raise fail((name,), None, f"a number > 0 for model unicycle (or a preset: "
                           f"{', '.join(PRESETS)})")
        assert full.max_wheel_speed is not None and full.wheel_radius is not None
        wheels = full.max_wheel_speed * full.wheel_radius
        if full.max_speed is not None and full.max_speed > wheels * (1.0 + _WHEEL_RTOL):
            raise fail(("max_speed",), full.max_speed,
                       f"at most what the wheels allow, max_wheel_speed x wheel_radius = "
                       f"{fmt(wheels)} m/s")
        return self

    def resolved(self) -> DynamicsSpec:
        """This block with its preset's figures filled in where no field is given."""
        if self.preset is None:
            return self
        given = self.model_dump(exclude_unset=True, exclude={"preset"})
        return DynamicsSpec.model_construct(**{**PRESETS[self.preset], **given,
                                               "model": self.model})


DynamicsBlock = Annotated[
    Union[  # noqa: UP007
        Annotated[list[DynamicsSpec], Tag("list"), MinLen(1), MaxLen(MAX_AGENTS)],
        Annotated[DynamicsSpec, Tag("block")],
    ],
    Discriminator(
        tagger(list=is_list, block=lambda v: isinstance(v, dict)),
        custom_error_type="dynamics",
        custom_error_message="a block {model, ...} for the whole fleet, or a list of them, "
        "one per agent",
    ),
]


def per_agent(block: DynamicsSpec | list[DynamicsSpec] | None, n: int,
              where: Where) -> tuple[DynamicsSpec, ...]:
    """One resolved block per agent (presets applied); none without a block (the double
    integrator).

    Raises
    ------
    ScenarioError
        A list whose length is not ``n``, or whose entries name different models.
    """
    if block is None:
        return ()
    if not isinstance(block, list):
        return (block.resolved(),) * n
    if len(block) != n:
        raise where.error(("dynamics",), f"got a list of {len(block)} blocks; allowed: one "
                          f"block per agent ({n}), or a single block for the whole fleet")
    for k, spec in enumerate(block):
        if spec.model != block[0].model:
            raise where.error(("dynamics", k, "model"),
                              f"got {spec.model!r}; allowed: {block[0].model!r}, the model "
                              "of dynamics[0] (one model per fleet)")
    return tuple(spec.resolved() for spec in block)


def model_of(specs: tuple[DynamicsSpec, ...]) -> str:
    """The model of :func:`per_agent`'s blocks."""
    return specs[0].model if specs else "double_integrator"


def limits(specs: tuple[DynamicsSpec, ...]) -> dict[str, NDArray[np.float64]]:
    """Per-agent arrays of the resolved blocks' figures: ``max_speed`` (``inf``: none) for
    every model and, for the unicycle, its fields, with the defaults the wheels set
    (forward speed ``max_wheel_speed wheel_radius``, angular speed twice that over
    ``wheel_base``) and ``inf`` for an absent force or torque bound."""
    def col(name: str) -> NDArray[np.float64]:
        return np.array([math.inf if getattr(s, name) is None else getattr(s, name)
                         for s in specs], float)

    out = {"max_speed": col("max_speed") if specs else np.zeros(0)}
    if model_of(specs) == "unicycle":
        out |= {name: col(name) for name in UNICYCLE_FIELDS}
        wheels = out["max_wheel_speed"] * out["wheel_radius"]
        out["max_speed"] = np.minimum(out["max_speed"], wheels)
        out["max_angular_speed"] = np.minimum(out["max_angular_speed"],
                                              2.0 * wheels / out["wheel_base"])
    return out
