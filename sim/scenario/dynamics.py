"""The ``dynamics:`` block: how the boxes move under the controller's command (docs/scenarios.md,
"Dynamics"). Absent, every box is the double integrator of eq. (2)."""

from __future__ import annotations

from pydantic import Field, model_validator

from sim.scenario.errors import fail
from sim.scenario.fields import Model, Name
from sim.world.dynamics import MODELS

__all__ = ["DynamicsSpec"]


class DynamicsSpec(Model):
    """The fleet's dynamics model, by its name in :data:`sim.world.dynamics.MODELS`."""

    model: Name = Field(
        "double_integrator",
        description="double_integrator: eq. 2, F = m u at the centre, no torque (the default).",
        json_schema_extra={"enum": list(MODELS)},
    )

    @model_validator(mode="after")
    def _known(self) -> DynamicsSpec:
        # The table, not a Literal: a model is added by one row of MODELS.
        if self.model not in MODELS:
            raise fail(("model",), self.model, f"one of {', '.join(MODELS)}")
        return self
