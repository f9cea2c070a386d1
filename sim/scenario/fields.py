"""Field types shared by the scenario models, their bounds, and the models' common base.

Numbers are strict (``true`` is not 1), finite and bounded by :data:`LIMIT`; unions are
chosen by the Python type of the input (a discriminator), so an error names what the
field allows instead of listing every member's complaint.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated, Any, Literal, Union

from annotated_types import Ge, Gt, Le, Lt
from pydantic import BaseModel, ConfigDict, Discriminator, Strict, StringConstraints, Tag

__all__ = [
    "HEX_PATTERN", "LIMIT", "MAX_AGENTS", "AgentRef", "Bool", "Byte", "Colour", "Count",
    "Heading", "Hex",
    "Index", "Int", "Model", "Name", "NonNeg", "Num", "PerAgentVec", "Pos", "Size", "Text",
    "Vec2", "Weights", "auto", "is_list", "tagger",
]

#: Bound on every coordinate, size and gain: far beyond any sensible scenario, small enough
#: that squares and products stay finite.
LIMIT = 1e9
#: Most agents a scenario may have (and bound on every agent index): far beyond what fits
#: in memory, which decides below it (sim.scenario.memory refuses a scenario whose run
#: would not fit, before allocating). The checks are sparse above 200 agents, near-linear
#: in the agents (docs/performance.md).
MAX_AGENTS = 10_000_000

Num = Annotated[float, Strict(), Ge(-LIMIT), Le(LIMIT)]
Pos = Annotated[float, Strict(), Gt(0), Le(LIMIT)]
NonNeg = Annotated[float, Strict(), Ge(0), Le(LIMIT)]
Int = Annotated[int, Strict(), Ge(-(2**31)), Lt(2**31)]
Index = Annotated[int, Strict(), Ge(0), Lt(MAX_AGENTS)]
Count = Annotated[int, Strict(), Ge(1), Le(MAX_AGENTS)]
Bool = Annotated[bool, Strict()]
Name = Annotated[str, Strict(), StringConstraints(min_length=1, max_length=200)]
Text = Annotated[str, Strict(), StringConstraints(max_length=100_000)]
Vec2 = tuple[Num, Num]
Size = tuple[Pos, Pos]
Byte = Annotated[int, Strict(), Ge(0), Le(255)]
HEX_PATTERN = r"^#[0-9a-fA-F]{6}$"
Hex = Annotated[str, Strict(), StringConstraints(pattern=HEX_PATTERN)]


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def tagger(**tests: Callable[[Any], bool]) -> Callable[[Any], str | None]:
    """Discriminator for a union chosen by the Python type of the input."""

    def tag(v: Any) -> str | None:
        for name, test in tests.items():
            if test(v):
                return name
        return None

    return tag


def _is_index(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


#: An agent named by its index or by its ``name:`` (``sim.scenario.errors.agent_index``
#: resolves it against the scenario's agents).
AgentRef = Annotated[Union[Annotated[Index, Tag("index")],  # noqa: UP007
                           Annotated[Name, Tag("name")]],
                     Discriminator(tagger(index=_is_index, name=lambda x: isinstance(x, str)),
                                   custom_error_type="agent",
                                   custom_error_message="an agent index or name")]


def is_list(v: Any) -> bool:
    """A YAML sequence (or a tuple, for models built in Python)."""
    return isinstance(v, list | tuple)


def _is_nested_list(v: Any) -> bool:
    return is_list(v) and (len(v) == 0 or is_list(v[0]))


def _is_flat_list(v: Any) -> bool:
    return is_list(v) and len(v) > 0 and not is_list(v[0])


def auto(kind: str) -> Any:
    """``float > 0 | "auto"``; ``kind`` says what 'auto' gives."""
    return Annotated[
        Union[Annotated[Pos, Tag("number")], Annotated[Literal["auto"], Tag("auto")]],  # noqa: UP007
        Discriminator(
            tagger(number=_is_number, auto=lambda v: v == "auto"),
            custom_error_type="auto_or_number",
            custom_error_message=f"a number > 0 or 'auto' ({kind})",
        ),
    ]


Heading = Annotated[
    Union[  # noqa: UP007
        Annotated[Num, Tag("number")],
        Annotated[Literal["random"], Tag("random")],
        Annotated[list[Num], Tag("list")],
    ],
    Discriminator(
        tagger(number=_is_number, random=lambda v: v == "random", list=is_list),
        custom_error_type="heading",
        custom_error_message="a number (rad), 'random', or a list of numbers (one per agent)",
    ),
]
Colour = Annotated[
    Union[Annotated[Hex, Tag("hex")], Annotated[tuple[Byte, Byte, Byte], Tag("rgb")]],  # noqa: UP007
    Discriminator(
        tagger(hex=lambda v: isinstance(v, str), rgb=is_list),
        custom_error_type="colour",
        custom_error_message="a '#rrggbb' string or [r, g, b] with integers 0..255",
    ),
]
Weights = Annotated[
    Union[Annotated[Pos, Tag("number")], Annotated[list[Pos], Tag("list")]],  # noqa: UP007
    Discriminator(
        tagger(number=_is_number, list=is_list),
        custom_error_type="weights",
        custom_error_message="a number > 0 or a list of numbers > 0 (one per edge)",
    ),
]
PerAgentVec = Annotated[
    Union[Annotated[Vec2, Tag("same")], Annotated[list[Vec2], Tag("per agent")]],  # noqa: UP007
    Discriminator(
        tagger(same=_is_flat_list, **{"per agent": _is_nested_list}),
        custom_error_type="vector",
        custom_error_message="[x, y] (the same for every agent) or a list of [x, y], one per agent",
    ),
]


class Model(BaseModel):
    """Base of every block: unknown keys are errors, values frozen and finite."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
