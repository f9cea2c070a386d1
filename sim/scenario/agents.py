"""The bodies of a scenario: agents (a list, or a generator block) and static obstacles."""

from __future__ import annotations

from typing import Annotated, Literal, Union

from annotated_types import Ge, Le, MaxLen, MinLen
from pydantic import Discriminator, Field, Strict, Tag, model_validator

from sim.scenario.errors import fail
from sim.scenario.fields import (
    MAX_AGENTS,
    Colour,
    Count,
    Heading,
    Index,
    Model,
    Name,
    NonNeg,
    Num,
    Pos,
    Size,
    Vec2,
    is_list,
    tagger,
)

__all__ = [
    "AgentSpec",
    "Agents",
    "FormationGenerator",
    "Generator",
    "GridGenerator",
    "ObstacleSpec",
    "RandomGenerator",
    "RingGenerator",
]


class AgentSpec(Model):
    """One agent given explicitly."""

    pose: tuple[Num, Num, Num] = Field(
        description="Initial pose [x, y, phi]: centre and heading (rad, body x-axis, CCW)."
    )
    velocity: Vec2 = Field((0.0, 0.0), description="Initial velocity [vx, vy].")
    size: Size = Field(description="[l, w]: length along body x and width along body y, > 0.")
    mass: Pos = Field(1.0, description="Mass (force = mass x acceleration).")
    name: Name | None = Field(None, description="Name in reports (default 'a<index>').")
    colour: Colour | None = Field(
        None, description="'#rrggbb' or [r, g, b] (0..255); default from a fixed palette."
    )


class _GeneratorBase(Model):
    count: Annotated[int, Strict(), Ge(2), Le(MAX_AGENTS)] = Field(
        description=f"Number of agents (2 to {MAX_AGENTS})."
    )
    size: Size = Field(description="[l, w] of every agent, > 0.")
    mass: Pos = Field(1.0, description="Mass of every agent.")
    velocity: Vec2 = Field((0.0, 0.0), description="Initial velocity [vx, vy] of every agent.")
    heading: Heading = Field(
        0.0,
        description="Initial heading (rad): one number for all, 'random' (uniform in "
        "[-pi, pi), seeded), or a list with one heading per agent.",
    )
    noise: NonNeg = Field(
        0.0, description="Standard deviation of Gaussian noise added to each position coordinate "
        "(seeded)."
    )
    swap: list[tuple[Index, Index]] = Field(
        default_factory=list,
        description="Pairs [i, j] of agents whose initial positions are exchanged (after noise).",
    )

    @model_validator(mode="after")
    def _check_lists(self) -> _GeneratorBase:
        if isinstance(self.heading, list) and len(self.heading) != self.count:
            raise fail(("heading",), self.heading,
                       f"one heading per agent ({self.count} numbers), 'random' or a number")
        for k, (i, j) in enumerate(self.swap):
            for m, x in enumerate((i, j)):
                if x >= self.count:
                    raise fail(("swap", k, m), x, f"an agent index 0..{self.count - 1}")
            if i == j:
                raise fail(("swap", k), [i, j], "two different agents")
        return self


class RingGenerator(_GeneratorBase):
    """``count`` agents evenly spaced on a circle: ``centre + radius exp(2 pi i k / count)``."""

    generator: Literal["ring"] = Field(description="Agent generator: ring.")
    radius: Pos = Field(description="Radius of the ring.")
    centre: Vec2 = Field((0.0, 0.0), description="Centre of the ring [x, y].")


class GridGenerator(_GeneratorBase):
    """Agents on a grid: ``origin + (k mod cols) sx + i (k div cols) sy``."""

    generator: Literal["grid"] = Field(description="Agent generator: grid.")
    cols: Count = Field(description="Agents per row.")
    spacing: Size = Field(description="[sx, sy]: distance between columns and between rows.")
    origin: Vec2 = Field((0.0, 0.0), description="Position of agent 0 [x, y].")


class RandomGenerator(_GeneratorBase):
    """Agents placed uniformly at random in a region, no two closer than ``min_gap``."""

    generator: Literal["random"] = Field(description="Agent generator: random.")
    region: tuple[Num, Num, Num, Num] = Field(
        description="[xmin, ymin, xmax, ymax]: the region where the centres are drawn."
    )
    min_gap: NonNeg = Field(
        0.0, description="Least signed distance between two agents (seeded rejection sampling)."
    )

    @model_validator(mode="after")
    def _check_region(self) -> RandomGenerator:
        xmin, ymin, xmax, ymax = self.region
        if not (xmin < xmax and ymin < ymax):
            raise fail(("region",), list(self.region), "[xmin, ymin, xmax, ymax] with "
                       "xmin < xmax and ymin < ymax")
        return self


class FormationGenerator(_GeneratorBase):
    """Agents at the desired formation: ``p0 = scale exp(i rotation) beta + offset``."""

    generator: Literal["formation"] = Field(description="Agent generator: formation.")
    scale: Pos = Field(1.0, description="Scale of beta.")
    rotation: Num = Field(0.0, description="Rotation of beta (rad).")
    offset: Vec2 = Field((0.0, 0.0), description="Translation [x, y].")


Generator = Annotated[
    RingGenerator | GridGenerator | RandomGenerator | FormationGenerator,
    Field(discriminator="generator"),
]
Agents = Annotated[
    Union[  # noqa: UP007
        Annotated[list[AgentSpec], Tag("list"), MinLen(2), MaxLen(MAX_AGENTS)],
        Annotated[Generator, Tag("generator")],
    ],
    Discriminator(
        tagger(list=is_list, generator=lambda v: isinstance(v, dict)),
        custom_error_type="agents",
        custom_error_message="a list of agents ({pose, size, ...}) or a generator block "
        "({generator: ring|grid|random|formation, count, size, ...})",
    ),
]


class ObstacleSpec(Model):
    """A static rectangular obstacle."""

    centre: Vec2 = Field(description="Centre [x, y].")
    heading: Num = Field(0.0, description="Heading (rad, body x-axis, CCW).")
    size: Size = Field(description="[l, w], > 0.")
    name: Name | None = Field(None, description="Name in reports (default 'o<index>').")
