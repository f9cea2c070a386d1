"""The ``controller:`` block: what computes the accelerations (docs/controllers.md)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Literal

from pydantic import Field, Strict, StringConstraints, model_validator

from controllers.registry import BUILTIN, PYTHON, kinds, row
from sim.scenario.errors import fail
from sim.scenario.fields import Bool, Model, Name, Num

__all__ = ["ControllerSpec"]

Target = Annotated[str, Strict(), StringConstraints(
    max_length=200, pattern=r"^[A-Za-z_][A-Za-z0-9_.]*:[A-Za-z_][A-Za-z0-9_]*$")]
Option = Bool | Annotated[int, Strict()] | Num | Name | list[Num] | None
if TYPE_CHECKING:
    KindName = str
else:  # the registry's kinds, read when the schema is built
    KindName = Literal[kinds()]


class ControllerSpec(Model):
    """The controller of a run; absent = the paper's law."""

    kind: KindName = Field(
        "paper", description="; ".join([*(f"{k}: {r.summary}" for k, r in BUILTIN.items()),
                                        f"{PYTHON}: your class (target)."])
    )
    target: Target | None = Field(
        None, description="For kind python: 'package.module:Class', a subclass of "
        "controllers.protocol.Controller importable from the run's Python path."
    )
    options: dict[Name, Option] = Field(
        default_factory=dict, max_length=64, description="Keyword arguments of the "
        "controller's constructor (cbf: a1, a2, r_safe, r_safe_obstacle, u_max, u_max_sides, "
        "mode, sensing_radius, barrier, v_max; orca: neighbor_dist, max_neighbors, "
        "time_horizon, time_horizon_obst, max_speed, radius_margin, pref_gain, u_max; see "
        "docs/controllers.md)."
    )

    @model_validator(mode="after")
    def _target(self) -> ControllerSpec:
        user = row(self.kind) is None  # a user class: no row of the registry
        if user and self.target is None:
            raise fail(("target",), None, "a 'package.module:Class' for kind python")
        if not user and self.target is not None:
            raise fail(("target",), self.target, f"no target for kind {self.kind}")
        return self
