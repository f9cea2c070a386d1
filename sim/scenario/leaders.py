"""Leader-follower mode: the leaders and their reference trajectories."""

from __future__ import annotations

from typing import Annotated, Literal

from annotated_types import MinLen
from pydantic import Field, model_validator

from sim.scenario.errors import fail
from sim.scenario.fields import AgentRef, Model, Num, Vec2

__all__ = ["LeaderSpec", "LinearSpec", "TrajectorySpec", "WaypointsSpec"]


class LinearSpec(Model):
    """Constant velocity from the leader's initial position."""

    kind: Literal["linear"] = Field(description="Trajectory kind: linear.")
    velocity: Vec2 = Field(description="Velocity [vx, vy].")


class WaypointsSpec(Model):
    """Waypoints joined by smoothstep segments (the reference stops at each one)."""

    kind: Literal["waypoints"] = Field(description="Trajectory kind: waypoints.")
    points: Annotated[list[tuple[Num, Num, Num]], MinLen(1)] = Field(
        description="[[t, x, y], ...], times strictly increasing; held before the first and "
        "after the last."
    )

    @model_validator(mode="after")
    def _increasing(self) -> WaypointsSpec:
        for k in range(1, len(self.points)):
            if not self.points[k][0] > self.points[k - 1][0]:
                raise fail(("points", k, 0), self.points[k][0],
                           f"a time > {self.points[k - 1][0]!r} (strictly increasing)")
        return self


TrajectorySpec = Annotated[LinearSpec | WaypointsSpec, Field(discriminator="kind")]


class LeaderSpec(Model):
    """A leader of leader-follower mode: which agent, and its reference trajectory."""

    agent: AgentRef = Field(description="The leading agent (index or name).")
    trajectory: TrajectorySpec = Field(description="Reference: {kind: linear | waypoints, ...}.")
