"""Scenario files: pydantic models of the YAML, loading with line numbers, checks, building.

A scenario file is YAML validated by :class:`Scenario` (every block ``extra="forbid"``).
:func:`load` / :func:`loads` parse it (keeping the YAML line of every key and list item so
that errors name it) and :meth:`Scenario.build` resolves it into a :class:`Setup`: numpy
arrays, the :class:`~controllers.formation.FormationLaw`, the
:class:`~controllers.composite.SafetyGains` and the obstacles, after the semantic checks
(docs/paper.md §3, §4). Every problem is a :class:`ScenarioError` whose lines read
``file:line: field.path: got VALUE; allowed: WHAT``.

Randomness: the ``seed`` (or the ``seed`` argument of :meth:`Scenario.build`) governs every
random choice through three independent streams spawned from one
``numpy.random.SeedSequence``: the agent generators, the complex weights of the formation
law, and the ``randomize:`` draws.
"""

from __future__ import annotations

import math
import types
import warnings
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import numpy as np
import yaml
from annotated_types import Ge, Gt, Le, Lt, MinLen
from numpy.typing import NDArray
from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    Strict,
    StringConstraints,
    Tag,
    ValidationError,
    model_validator,
)
from pydantic_core import PydanticCustomError

from controllers.avoidance import MU1_FRACTION, check_mu1, mu1_auto, mu3_bound
from controllers.composite import Rectangles, SafetyGains
from controllers.connectivity import MU2_FRACTION, check_mu2, mu2_auto
from controllers.formation import AUTO_ALPHA_FACTOR, FormationLaw
from controllers.geometry import (
    bounding_radius,
    candidate_pairs,
    candidate_pairs_between,
    signed_distance,
)
from controllers.laplacian import GraphError
from sim.randomize import Draw, draw
from sim.trajectory import Linear, Trajectory, Waypoints

__all__ = [
    "AgentSpec",
    "Audit",
    "CommunicationSpec",
    "Expect",
    "FormationGenerator",
    "FormationSpec",
    "GainsSpec",
    "GridGenerator",
    "InitialSpec",
    "Issue",
    "LeaderSpec",
    "LinearSpec",
    "NormalDist",
    "ObstacleSpec",
    "RandomGenerator",
    "RandomizeSpec",
    "RingGenerator",
    "Scenario",
    "ScenarioError",
    "ScenarioWarning",
    "SensingSpec",
    "Setup",
    "Timing",
    "UniformDist",
    "Video",
    "WaypointsSpec",
    "json_schema",
    "load",
    "loads",
]

#: Bound on every coordinate, size and gain: far beyond any sensible scenario, small enough
#: that squares and products stay finite.
LIMIT = 1e9
#: Bound on counts and indices.
MAX_AGENTS = 100_000
#: Colours of agents that give none (matplotlib's tab10).
PALETTE = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf",
)
#: Tries per agent of the ``random`` generator's rejection sampling.
RANDOM_TRIES = 2000
#: The two tan barriers' constants: default, range check, default's fraction of the bound.
_BARRIERS = {"mu1": (mu1_auto, check_mu1, MU1_FRACTION),
             "mu2": (mu2_auto, check_mu2, MU2_FRACTION)}


# --------------------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Issue:
    """One problem of a scenario: where it is, which field, what is wrong and allowed.

    Attributes
    ----------
    source : str
        File name (or the label given to :func:`loads`).
    line : int or None
        1-based YAML line, when it can be known.
    path : str
        Dotted field path, list items as ``[k]`` (``agents[3].pose``); empty for the file.
    message : str
        ``got VALUE; allowed: WHAT`` or a sentence naming the value and what is allowed.
    code : str
        Kind of problem (``"schema"``, ``"yaml"``, ``"overlap"``, ``"gains"``, ...).
    """

    source: str
    line: int | None
    path: str
    message: str
    code: str = "schema"

    def __str__(self) -> str:
        where = self.source if self.line is None else f"{self.source}:{self.line}"
        return f"{where}: {self.path}: {self.message}" if self.path else f"{where}: {self.message}"


class ScenarioError(ValueError):
    """An invalid scenario; ``str`` has one line per problem (see :class:`Issue`).

    Parameters
    ----------
    issues : Issue, str or sequence of them
        The problems; ``issues`` keeps them as a tuple of :class:`Issue`.
    """

    def __init__(self, issues: Issue | str | Sequence[Issue | str]) -> None:
        if isinstance(issues, Issue | str):
            issues = [issues]
        self.issues: tuple[Issue, ...] = tuple(
            i if isinstance(i, Issue) else Issue("<scenario>", None, "", str(i), "other")
            for i in issues
        )
        super().__init__("\n".join(dict.fromkeys(str(i) for i in self.issues)))

    def __reduce__(self) -> tuple[type[ScenarioError], tuple[tuple[Issue, ...]]]:
        return type(self), (self.issues,)


class ScenarioWarning(UserWarning):
    """A valid scenario whose parameters do not give the guarantees of docs/paper.md §4."""


def _fmt(v: Any, limit: int = 80) -> str:
    """Format a value the way YAML would show it (``null``, ``true``, ``[1, 2]``)."""

    def rec(x: Any) -> str:
        if x is None:
            return "null"
        if isinstance(x, bool | np.bool_):
            return "true" if x else "false"
        if isinstance(x, int | np.integer):
            return str(int(x))
        if isinstance(x, float | np.floating):
            return repr(float(x))
        if isinstance(x, str):
            return repr(x)
        if isinstance(x, dict):
            return "{" + ", ".join(f"{rec(k)}: {rec(w)}" for k, w in x.items()) + "}"
        if isinstance(x, list | tuple):
            return "[" + ", ".join(rec(w) for w in x) + "]"
        if isinstance(x, BaseModel):
            return rec(x.model_dump())
        return repr(x)

    try:
        text = rec(v)
    except RecursionError:
        text = "<recursive value>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _g(x: float) -> str:
    """A bound or a measured value, 6 significant digits."""
    return f"{x:.6g}"


def _dotted(path: Sequence[str | int]) -> str:
    out = ""
    for el in path:
        out += f"[{el}]" if isinstance(el, int) else (f".{el}" if out else str(el))
    return out


@dataclass(frozen=True)
class _Where:
    """Source label and YAML line map of a scenario: turns a field path into an Issue."""

    source: str
    lines: dict[tuple[str | int, ...], int]

    def line(self, path: Sequence[str | int]) -> int | None:
        path = tuple(path)
        while True:
            if path in self.lines:
                return self.lines[path]
            if not path:
                return None
            path = path[:-1]

    def issue(self, path: Sequence[str | int], message: str, code: str = "check") -> Issue:
        return Issue(self.source, self.line(path), _dotted(path), message, code)

    def error(self, path: Sequence[str | int], message: str, code: str = "check") -> ScenarioError:
        return ScenarioError(self.issue(path, message, code))


def _fail(at: tuple[str | int, ...], got: Any, allowed: str) -> PydanticCustomError:
    """An error raised by a model validator, for the sub-field ``at`` of the model."""
    return PydanticCustomError("rectform", "{allowed}", {"at": at, "got": got, "allowed": allowed})


# --------------------------------------------------------------------------------------
# Field types
# --------------------------------------------------------------------------------------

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


def _tagger(**tests: Callable[[Any], bool]) -> Callable[[Any], str | None]:
    """Discriminator for a union chosen by the Python type of the input."""

    def tag(v: Any) -> str | None:
        for name, test in tests.items():
            if test(v):
                return name
        return None

    return tag


def _is_list(v: Any) -> bool:
    return isinstance(v, list | tuple)


def _is_nested_list(v: Any) -> bool:
    return _is_list(v) and (len(v) == 0 or _is_list(v[0]))


def _is_flat_list(v: Any) -> bool:
    return _is_list(v) and len(v) > 0 and not _is_list(v[0])


def _auto(kind: str) -> Any:
    """``float > 0 | "auto"``."""
    return Annotated[
        Union[Annotated[Pos, Tag("number")], Annotated[Literal["auto"], Tag("auto")]],  # noqa: UP007
        Discriminator(
            _tagger(number=_is_number, auto=lambda v: v == "auto"),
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
        _tagger(number=_is_number, random=lambda v: v == "random", list=_is_list),
        custom_error_type="heading",
        custom_error_message="a number (rad), 'random', or a list of numbers (one per agent)",
    ),
]
Colour = Annotated[
    Union[Annotated[Hex, Tag("hex")], Annotated[tuple[Byte, Byte, Byte], Tag("rgb")]],  # noqa: UP007
    Discriminator(
        _tagger(hex=lambda v: isinstance(v, str), rgb=_is_list),
        custom_error_type="colour",
        custom_error_message="a '#rrggbb' string or [r, g, b] with integers 0..255",
    ),
]
Weights = Annotated[
    Union[Annotated[Pos, Tag("number")], Annotated[list[Pos], Tag("list")]],  # noqa: UP007
    Discriminator(
        _tagger(number=_is_number, list=_is_list),
        custom_error_type="weights",
        custom_error_message="a number > 0 or a list of numbers > 0 (one per edge)",
    ),
]
PerAgentVec = Annotated[
    Union[Annotated[Vec2, Tag("same")], Annotated[list[Vec2], Tag("per agent")]],  # noqa: UP007
    Discriminator(
        _tagger(same=_is_flat_list, **{"per agent": _is_nested_list}),
        custom_error_type="vector",
        custom_error_message="[x, y] (the same for every agent) or a list of [x, y], one per agent",
    ),
]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


# --------------------------------------------------------------------------------------
# Agents
# --------------------------------------------------------------------------------------


class AgentSpec(_Model):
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


class _GeneratorBase(_Model):
    count: Annotated[int, Strict(), Ge(2), Le(MAX_AGENTS)] = Field(
        description="Number of agents (at least 2)."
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
            raise _fail(("heading",), self.heading,
                        f"one heading per agent ({self.count} numbers), 'random' or a number")
        for k, (i, j) in enumerate(self.swap):
            for m, x in enumerate((i, j)):
                if x >= self.count:
                    raise _fail(("swap", k, m), x, f"an agent index 0..{self.count - 1}")
            if i == j:
                raise _fail(("swap", k), [i, j], "two different agents")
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
            raise _fail(("region",), list(self.region), "[xmin, ymin, xmax, ymax] with "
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
        Annotated[list[AgentSpec], Tag("list"), MinLen(2)],
        Annotated[Generator, Tag("generator")],
    ],
    Discriminator(
        _tagger(list=_is_list, generator=lambda v: isinstance(v, dict)),
        custom_error_type="agents",
        custom_error_message="a list of agents ({pose, size, ...}) or a generator block "
        "({generator: ring|grid|random|formation, count, size, ...})",
    ),
]


# --------------------------------------------------------------------------------------
# Formation, graphs, leaders
# --------------------------------------------------------------------------------------


def _exactly_one(model: BaseModel, names: Sequence[str]) -> None:
    given = [k for k in names if getattr(model, k) is not None]
    if len(given) != 1:
        raise _fail((), {k: getattr(model, k) for k in given} if given else None,
                    "exactly one of " + ", ".join(names))


class PolygonSpec(_Model):
    """Regular n-gon: ``beta_k = radius exp(2 pi i k / n)``."""

    radius: Pos = Field(description="Circumradius of the polygon.")


class FormationGridSpec(_Model):
    """Grid: ``beta_k = (k mod cols) sx + i (k div cols) sy``."""

    cols: Count = Field(description="Points per row.")
    spacing: Size = Field(description="[sx, sy]: column and row spacing.")


class FormationSpec(_Model):
    """The desired formation beta (one point per agent): exactly one of the three forms."""

    points: Annotated[list[Vec2], MinLen(1)] | None = Field(
        None, description="beta given point by point: [[x, y], ...], distinct, one per agent."
    )
    polygon: PolygonSpec | None = Field(None, description="A regular n-gon, n = agent count.")
    grid: FormationGridSpec | None = Field(None, description="A grid of n points.")

    @model_validator(mode="after")
    def _one(self) -> FormationSpec:
        _exactly_one(self, ("points", "polygon", "grid"))
        return self


class SensingSpec(_Model):
    """The directed sensing graph (row ``(i, j)``: agent i measures agent j): exactly one form."""

    in_neighbours: list[list[Index]] | None = Field(
        None, description="One list per agent: the agents it senses (N_i+)."
    )
    edges: list[tuple[Index, Index]] | None = Field(
        None, description="Edges [i, j]: agent i senses agent j."
    )
    circulant: Annotated[list[Int], MinLen(1)] | None = Field(
        None, description="Offsets o: N_i+ = {(i + o) mod n}."
    )

    @model_validator(mode="after")
    def _one(self) -> SensingSpec:
        _exactly_one(self, ("in_neighbours", "edges", "circulant"))
        return self


class CommunicationSpec(_Model):
    """The undirected communication graph of the velocity consensus (weights a_ij > 0)."""

    edges: list[tuple[Index, Index]] | None = Field(
        None, description="Undirected pairs [i, j]; default: the undirected closure of sensing."
    )
    weights: Weights = Field(
        1.0, description="a_ij: one number for every pair, or one per listed edge."
    )

    @model_validator(mode="after")
    def _lengths(self) -> CommunicationSpec:
        if isinstance(self.weights, list):
            if self.edges is None:
                raise _fail(("weights",), self.weights,
                            "a single number when edges are not listed")
            if len(self.weights) != len(self.edges):
                raise _fail(("weights",), self.weights,
                            f"one weight per edge ({len(self.edges)} numbers) or one number")
        return self


class LinearSpec(_Model):
    """Constant velocity from the leader's initial position."""

    kind: Literal["linear"] = Field(description="Trajectory kind: linear.")
    velocity: Vec2 = Field(description="Velocity [vx, vy].")


class WaypointsSpec(_Model):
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
                raise _fail(("points", k, 0), self.points[k][0],
                            f"a time > {self.points[k - 1][0]!r} (strictly increasing)")
        return self


TrajectorySpec = Annotated[LinearSpec | WaypointsSpec, Field(discriminator="kind")]


class LeaderSpec(_Model):
    """A leader of leader-follower mode: which agent, and its reference trajectory."""

    agent: Index = Field(description="Index of the leading agent.")
    trajectory: TrajectorySpec = Field(description="Reference: {kind: linear | waypoints, ...}.")


# --------------------------------------------------------------------------------------
# Gains, initial state, obstacles, timing, audit, expect, video
# --------------------------------------------------------------------------------------


class GainsSpec(_Model):
    """Gains of the law (docs/paper.md §3, §4). Distances are signed rectangle distances."""

    alpha: _auto("1.5x the stability bound") = Field(  # type: ignore[valid-type]
        "auto", description="p~ damping; must exceed the stability bound (docs/paper.md §3); "
        "'auto' = "
        "1.5x the bound."
    )
    mu1: _auto("0.9 pi / (2 (R_a^2 - r_a^2))") = Field(  # type: ignore[valid-type]
        "auto", description="Avoidance barrier constant, 0 < mu1 < pi / (2 (R_a^2 - r_a^2)); "
        "'auto' = 0.9x that bound."
    )
    mu2: _auto("0.999 pi / (2 (R_m^2 - r_m^2))") = Field(  # type: ignore[valid-type]
        "auto", description="Maintenance barrier constant, 0 < mu2 < pi / (2 (R_m^2 - r_m^2)); "
        "'auto' = 0.999x that bound."
    )
    mu3: NonNeg = Field(
        description="Avoidance push; collision-free needs mu3 > v_n^2 / (4 (R_a - r_a)) for the "
        "closing speeds v_n (docs/paper.md §4)."
    )
    mu4: NonNeg = Field(description="Maintenance pull.")
    r_a: Pos = Field(description="Avoidance: collision distance (barrier pole), r_a < R_a.")
    R_a: Pos = Field(description="Avoidance: activation distance, R_a < r_m.")
    r_m: Pos = Field(description="Maintenance: activation distance, r_m < R_m.")
    R_m: Pos = Field(description="Maintenance: distance at which a link is lost.")
    eps: NonNeg = Field(0.0, description="Boundary layer of sgn (0 = the paper's sgn).")
    delta: Pos = Field(
        1e-3, description="Barriers are evaluated at least delta away from their poles; "
        "delta < R_a - r_a and delta < R_m - r_m."
    )
    avoidance: Bool = Field(True, description="Collision avoidance term on (eq. 5).")
    maintenance: Bool = Field(True, description="Communication maintenance term on (eq. 7).")
    leader_kp: Pos = Field(4.0, description="Leader tracking: position gain.")
    leader_kd: Pos = Field(4.0, description="Leader tracking: velocity gain.")


class InitialSpec(_Model):
    """Initial state of the formation law's observers (leaders: p~ = 0, v~ = reference v)."""

    v_tilde: PerAgentVec = Field(
        (0.0, 0.0), description="v~(0): [x, y] for every agent, or one [x, y] per agent; sets "
        "the drift of the formation."
    )
    p_tilde: PerAgentVec = Field(
        (0.0, 0.0), description="p~(0): [x, y] for every agent, or one [x, y] per agent."
    )


class ObstacleSpec(_Model):
    """A static rectangular obstacle."""

    centre: Vec2 = Field(description="Centre [x, y].")
    heading: Num = Field(0.0, description="Heading (rad, body x-axis, CCW).")
    size: Size = Field(description="[l, w], > 0.")
    name: Name | None = Field(None, description="Name in reports (default 'o<index>').")


class Timing(_Model):
    """Time axis of a run."""

    duration: Pos = Field(description="Simulated time (s).")
    dt: Pos = Field(0.01, description="Control step (s); the control is held over the substeps.")
    substeps: Annotated[int, Strict(), Ge(1), Le(10_000)] = Field(
        10, description="Physics substeps per control step."
    )
    sample_hz: Pos = Field(30.0, description="Sampling rate of the recorded trajectory (Hz).")

    @model_validator(mode="after")
    def _dt(self) -> Timing:
        if self.dt > self.duration:
            raise _fail(("dt",), self.dt, f"dt <= duration ({self.duration!r})")
        return self


class Audit(_Model):
    """Independent clearance audit."""

    clearance_radius: Pos | None = Field(
        None, description="pymunk measures the clearance of every pair closer than this "
        "(default R_a); the audit's cost grows with the number of such pairs."
    )


class Expect(_Model):
    """What a run must show; each given entry is checked and reported."""

    collision_free: Bool | None = Field(None, description="No contact at all (pymunk's audit).")
    connectivity_maintained: Bool | None = Field(
        None, description="No maintained link ever reaches R_m."
    )
    formation_error_below: Pos | None = Field(
        None, description="Final formation error (docs/paper.md §5) below this."
    )
    settle_time_below: Pos | None = Field(
        None, description="The formation error settles below settle_tolerance before this (s)."
    )
    settle_tolerance: Pos = Field(0.05, description="Formation error that counts as settled.")
    contacts_at_least: Annotated[int, Strict(), Ge(0)] | None = Field(
        None, description="At least this many contacts (negative controls)."
    )
    links_lost_at_least: Annotated[int, Strict(), Ge(0)] | None = Field(
        None, description="At least this many links lost (negative controls)."
    )


VideoSide = Annotated[int, Strict(), Ge(16), Le(7680), Field(multiple_of=16)]


class Video(_Model):
    """Rendering of the run."""

    fps: Annotated[int, Strict(), Ge(1), Le(240)] = Field(30, description="Frames per second.")
    size: tuple[VideoSide, VideoSide] = Field(
        (1280, 720), description="[width, height] in pixels, each a multiple of 16."
    )
    camera: Literal["auto", "fit", "follow"] = Field(
        "auto", description="auto, fit (everything in view) or follow (the formation)."
    )
    trail: NonNeg = Field(3.0, description="Length of the drawn trails (s).")
    quality: Annotated[int, Strict(), Ge(1), Le(10)] = Field(
        6, description="H.264 quality 1..10 (imageio; CRF = (1 - q/10) 51): 6 keeps the "
        "30 s 720p theorem1_swap video near 1.6 MB; higher is larger.")


# --------------------------------------------------------------------------------------
# Randomize
# --------------------------------------------------------------------------------------


class NormalDist(_Model):
    """Normal distribution ``mean + sigma z``, optionally clipped."""

    dist: Literal["normal"] = Field(description="Distribution: normal.")
    sigma: NonNeg = Field(description="Standard deviation.")
    mean: Num = Field(0.0, description="Mean.")
    clip: tuple[Num, Num] | None = Field(None, description="[lo, hi]: draws are clipped to it.")

    @model_validator(mode="after")
    def _clip(self) -> NormalDist:
        if self.clip is not None and not self.clip[0] < self.clip[1]:
            raise _fail(("clip",), list(self.clip), "[lo, hi] with lo < hi")
        return self


class UniformDist(_Model):
    """Uniform distribution on ``[low, high)``."""

    dist: Literal["uniform"] = Field(description="Distribution: uniform.")
    low: Num = Field(description="Lower end.")
    high: Num = Field(description="Upper end, > low.")

    @model_validator(mode="after")
    def _order(self) -> UniformDist:
        if not self.low < self.high:
            raise _fail(("high",), self.high, f"high > low ({self.low!r})")
        return self


Dist = Annotated[NormalDist | UniformDist, Field(discriminator="dist")]
GainName = Literal[
    "alpha", "mu1", "mu2", "mu3", "mu4", "r_a", "R_a", "r_m", "R_m", "eps", "delta",
    "leader_kp", "leader_kd",
]


class RandomizeSpec(_Model):
    """Random perturbations of the scenario, drawn per run from the seed (Monte-Carlo)."""

    position: Dist | None = Field(None, description="Added to each position, per agent and axis.")
    velocity: Dist | None = Field(None, description="Added to each velocity, per agent and axis.")
    heading: Dist | None = Field(None, description="Added to each heading (rad), per agent.")
    size: Dist | None = Field(
        None, description="Factor on l and on w (independently per agent and dimension); "
        "needs a positive centre (normal: mean > 0, e.g. mean: 1)."
    )
    gains: dict[GainName, Dist] = Field(
        default_factory=dict, description="Gains drawn per run; a draw replaces the gain."
    )
    max_attempts: Annotated[int, Strict(), Ge(1), Le(10_000)] = Field(
        50, description="Draws tried until one gives a valid scenario (e.g. no overlap)."
    )

    @model_validator(mode="after")
    def _positive_size(self) -> RandomizeSpec:
        d = self.size
        if isinstance(d, NormalDist) and not d.mean > 0:
            raise _fail(("size", "mean"), d.mean, "mean > 0 (a factor on l and w; e.g. mean: 1)")
        if isinstance(d, NormalDist) and d.clip is not None and not d.clip[1] > 0:
            raise _fail(("size", "clip"), list(d.clip), "[lo, hi] with hi > 0")
        if isinstance(d, UniformDist) and not d.high > 0:
            raise _fail(("size", "high"), d.high, "high > 0 (a factor on l and w)")
        return self


# --------------------------------------------------------------------------------------
# The scenario
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Agents:
    p: NDArray[np.complex128]
    phi: NDArray[np.float64]
    v: NDArray[np.complex128]
    l: NDArray[np.float64]  # noqa: E741
    w: NDArray[np.float64]
    m: NDArray[np.float64]
    names: tuple[str, ...]
    colours: NDArray[np.uint8]
    explicit: bool  # given as a list (errors can name agents[i])


class Scenario(_Model):
    """A scenario file (YAML). See the field descriptions, or ``rectform schema``."""

    name: Name | None = Field(None, description="Scenario name (default: the file stem).")
    description: Text | None = Field(None, description="Free text.")
    seed: Annotated[int, Strict(), Ge(0), Lt(2**63)] = Field(
        0, description="Governs every random choice: generators, complex weights for more than "
        "2 in-neighbours, randomize draws."
    )
    agents: Agents = Field(
        description="A list of agents, or a generator {generator: ring|grid|random|formation, "
        "count, size, ...}."
    )
    formation: FormationSpec = Field(
        description="Desired formation beta: {points} | {polygon: {radius}} | {grid: {cols, "
        "spacing}}."
    )
    sensing: SensingSpec = Field(
        description="Sensing graph: {in_neighbours} | {edges} | {circulant}; must be 2-rooted."
    )
    communication: CommunicationSpec | None = Field(
        None, description="Communication graph (default: undirected closure of sensing, a = 1)."
    )
    leaders: list[LeaderSpec] | None = Field(
        None, description="Leader-follower mode: exactly 2 leaders with their trajectories."
    )
    gains: GainsSpec = Field(description="Gains of the law.")
    initial: InitialSpec = Field(default_factory=InitialSpec, description="Initial p~, v~.")
    obstacles: list[ObstacleSpec] = Field(
        default_factory=list, description="Static rectangular obstacles."
    )
    timing: Timing = Field(description="duration, dt, substeps, sample_hz.")
    audit: Audit = Field(default_factory=Audit, description="Clearance audit settings.")
    expect: Expect = Field(default_factory=Expect, description="What the run must show.")
    video: Video = Field(default_factory=Video, description="Rendering settings.")
    randomize: RandomizeSpec | None = Field(
        None, description="Random perturbations per run (sweeps, rectform run --seed)."
    )

    _source: str = PrivateAttr("<scenario>")
    _path: Path | None = PrivateAttr(None)
    _lines: dict[tuple[str | int, ...], int] = PrivateAttr(default_factory=dict)

    # -- public ------------------------------------------------------------------------

    @property
    def source(self) -> str:
        """The file (or label) the scenario was read from."""
        return self._source

    @property
    def path(self) -> Path | None:
        """The file the scenario was loaded from, if any."""
        return self._path

    def line(self, *path: str | int) -> int | None:
        """YAML line of a field (or of its nearest enclosing block), if known."""
        return self._where().line(path)

    def with_video(self, source: str = "command line", **changes: Any) -> Scenario:
        """This scenario with fields of its ``video:`` block replaced (``rectform run
        --fps/--size``), checked by the same model as the file's own block.

        Parameters
        ----------
        source : str
            Where the changes come from, for error messages.
        **changes
            ``Video`` fields: ``fps``, ``size``, ``camera``, ``trail``, ``quality``.

        Raises
        ------
        ScenarioError
            A value the ``video:`` block does not allow (named as ``video.<field>``).
        """
        data = {**self.video.model_dump(), **changes}
        try:
            video = Video.model_validate(data)
        except ValidationError as e:
            raise ScenarioError(_issues(e, {"video": data}, _Where(source, {}),
                                        prefix=("video",))) from None
        return self.model_copy(update={"video": video})

    def build(self, seed: int | None = None) -> Setup:
        """Resolve the scenario into arrays, the law and the gains, after every check.

        Parameters
        ----------
        seed : int, optional
            Overrides the file's ``seed`` (``rectform run --seed``, sweeps).

        Returns
        -------
        Setup
            Everything a run needs.

        Raises
        ------
        ScenarioError
            When a semantic check fails (each names the field, the value and what is
            allowed), or when no ``randomize:`` draw in ``max_attempts`` is valid.

        Warns
        -----
        ScenarioWarning
            When mu3 is below the safety bound of docs/paper.md §4 for the initial closing speeds,
            or when two boxes start within r_a of each other.
        """
        at = self._where()
        if seed is None:
            seed = self.seed
        elif isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not (
            0 <= seed < 2**63
        ):
            raise at.error(("seed",), f"got {_fmt(seed)} (seed argument); allowed: an integer "
                           "0 <= seed < 2^63", "seed")
        seed = int(seed)
        ss_agents, ss_weights, ss_draws = np.random.SeedSequence(seed).spawn(3)

        n = len(self.agents) if isinstance(self.agents, list) else self.agents.count
        beta = self._beta(n, at)
        nominal = self._agents(n, beta, np.random.default_rng(ss_agents), at)
        obstacles, obstacle_names = self._obstacles()
        self._check_names(nominal, obstacle_names, at)
        sensing = self._sensing(n, at)
        comm, a = self._communication(n, sensing, at)
        leader_idx = self._leader_indices(n, at)
        p_tilde0 = self._per_agent(self.initial.p_tilde, n, ("initial", "p_tilde"), at)
        v_tilde0 = self._per_agent(self.initial.v_tilde, n, ("initial", "v_tilde"), at)

        def law_for(alpha: float | str) -> FormationLaw:
            return self._law(beta, sensing, comm, a, alpha, leader_idx, ss_weights, at)

        rz = self.randomize
        draws_gains = bool(rz and rz.gains)
        draws_geometry = bool(rz and (rz.position or rz.heading or rz.size
                                   or "R_m" in rz.gains))
        fixed_law = None
        if rz is not None:  # checks the draws cannot change fail now, not after every attempt
            if not draws_gains:
                self._safety(self.gains, frozenset(), at)
            if not (rz.gains and "alpha" in rz.gains):
                fixed_law = law_for(self.gains.alpha)
            if not draws_geometry:
                self._check_geometry(nominal, self._safety(self.gains, frozenset(), at),
                                     self._links(fixed_law or law_for(self.gains.alpha)),
                                     obstacles, at)

        rng = np.random.default_rng(ss_draws)
        failures: Counter[str] = Counter()
        last: ScenarioError | None = None
        for _ in range(rz.max_attempts if rz else 1):
            d = draw(rz, n, rng) if rz else Draw.identity(n)
            try:
                agents = self._perturb(nominal, d, at)
                gspec = self._drawn_gains(d.gains, at)
                safety = self._safety(gspec, frozenset(d.gains), at)
                law = fixed_law if fixed_law is not None else law_for(gspec.alpha)
                links = self._links(law)
                self._check_geometry(agents, safety, links, obstacles, at)
            except ScenarioError as e:
                if rz is None:
                    raise
                failures[e.issues[0].code] += 1
                last = e
                continue
            break
        else:
            assert rz is not None and last is not None
            tally = ", ".join(f"{k}: {c}" for k, c in failures.most_common())
            raise at.error(
                ("randomize",),
                f"no valid draw in {rz.max_attempts} attempts ({tally}); allowed: a randomize "
                "block that can produce a valid scenario (smaller spreads or more "
                f"max_attempts); the last draw failed with: {last.issues[0]}",
                "randomize",
            )

        self._warn(agents, safety, obstacles, at)
        leaders = tuple(
            (idx, self._trajectory(spec.trajectory, complex(agents.p[idx])))
            for idx, spec in zip(leader_idx, self.leaders or (), strict=True)
        )
        p_tilde0, v_tilde0 = p_tilde0.copy(), v_tilde0.copy()
        for idx, traj in leaders:
            p_tilde0[idx] = 0.0
            v_tilde0[idx] = traj.reference(0.0)[1]
        timing = self.timing
        return Setup(
            name=self.name or (self._path.stem if self._path else _stem(self._source)),
            source=self._path,
            seed=seed,
            p0=_ro(agents.p),
            phi0=_ro(agents.phi),
            v0=_ro(agents.v),
            lengths=_ro(agents.l),
            widths=_ro(agents.w),
            masses=_ro(agents.m),
            colours=_ro(agents.colours),
            names=agents.names,
            law=law,
            gains=safety,
            obstacles=obstacles,
            obstacle_names=obstacle_names,
            links=_ro(links),
            leaders=leaders,
            leader_kp=gspec.leader_kp,
            leader_kd=gspec.leader_kd,
            p_tilde0=_ro(p_tilde0),
            v_tilde0=_ro(v_tilde0),
            duration=timing.duration,
            dt=timing.dt,
            substeps=timing.substeps,
            sample_hz=timing.sample_hz,
            clearance_radius=(
                self.audit.clearance_radius
                if self.audit.clearance_radius is not None else safety.R_a
            ),
            expect=self.expect,
            video=self.video,
            scenario=self,
        )

    # -- resolution --------------------------------------------------------------------

    def _where(self) -> _Where:
        return _Where(self._source, self._lines)

    def _beta(self, n: int, at: _Where) -> NDArray[np.complex128]:
        f = self.formation
        k = np.arange(n)
        if f.points is not None:
            if len(f.points) != n:
                raise at.error(("formation", "points"), f"got {len(f.points)} points; allowed: "
                               f"one point per agent ({n}, as in agents)", "count")
            beta = np.array([x + 1j * y for x, y in f.points], complex)
            _, first, counts = np.unique(beta, return_index=True, return_counts=True)
            if np.any(counts > 1):
                dup = np.flatnonzero(beta == beta[first[np.argmax(counts > 1)]])
                raise at.error(("formation", "points", int(dup[1])),
                               f"got {_fmt(list(f.points[dup[1]]))}, the same point as "
                               f"formation.points[{dup[0]}]; allowed: distinct points", "formation")
            return beta
        if f.polygon is not None:
            return f.polygon.radius * np.exp(2j * np.pi * k / n)
        assert f.grid is not None
        sx, sy = f.grid.spacing
        return (k % f.grid.cols) * sx + 1j * (k // f.grid.cols) * sy

    def _agents(self, n: int, beta: NDArray[np.complex128], rng: np.random.Generator,
                at: _Where) -> _Agents:
        spec = self.agents
        palette = np.array([[int(h[i:i + 2], 16) for i in (1, 3, 5)] for h in PALETTE], np.uint8)
        colours = palette[np.arange(n) % len(palette)]
        if isinstance(spec, list):
            for i, ag in enumerate(spec):
                if ag.colour is not None:
                    colours[i] = _rgb(ag.colour)
            return _Agents(
                p=np.array([ag.pose[0] + 1j * ag.pose[1] for ag in spec], complex),
                phi=np.array([ag.pose[2] for ag in spec], float),
                v=np.array([ag.velocity[0] + 1j * ag.velocity[1] for ag in spec], complex),
                l=np.array([ag.size[0] for ag in spec], float),
                w=np.array([ag.size[1] for ag in spec], float),
                m=np.array([ag.mass for ag in spec], float),
                names=tuple(ag.name or f"a{i}" for i, ag in enumerate(spec)),
                colours=colours,
                explicit=True,
            )
        g = spec
        k = np.arange(n)
        if g.heading == "random":
            phi = rng.uniform(-np.pi, np.pi, n)
        else:
            phi = np.broadcast_to(np.asarray(g.heading, float), (n,)).copy()
        l = np.full(n, g.size[0])  # noqa: E741
        w = np.full(n, g.size[1])
        if isinstance(g, RingGenerator):
            p = complex(*g.centre) + g.radius * np.exp(2j * np.pi * k / n)
        elif isinstance(g, GridGenerator):
            sx, sy = g.spacing
            p = complex(*g.origin) + (k % g.cols) * sx + 1j * (k // g.cols) * sy
        elif isinstance(g, RandomGenerator):
            p = _place_random(g, phi, l, w, rng, at)
        else:
            p = g.scale * np.exp(1j * g.rotation) * beta + complex(*g.offset)
        p = np.asarray(p, complex)
        if g.noise > 0:
            p = p + g.noise * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
        for i, j in g.swap:
            p[[i, j]] = p[[j, i]]
        return _Agents(
            p=p, phi=phi, v=np.full(n, complex(*g.velocity)), l=l, w=w, m=np.full(n, g.mass),
            names=tuple(f"a{i}" for i in range(n)), colours=colours, explicit=False,
        )

    def _obstacles(self) -> tuple[Rectangles, tuple[str, ...]]:
        obs = self.obstacles
        rect = Rectangles(
            c=_ro(np.array([complex(*o.centre) for o in obs], complex)),
            phi=_ro(np.array([o.heading for o in obs], float)),
            l=_ro(np.array([o.size[0] for o in obs], float)),
            w=_ro(np.array([o.size[1] for o in obs], float)),
        )
        return rect, tuple(o.name or f"o{k}" for k, o in enumerate(obs))

    def _check_names(self, agents: _Agents, obstacle_names: tuple[str, ...], at: _Where) -> None:
        seen: dict[str, tuple[str | int, ...]] = {}
        paths = [("agents", i, "name") if agents.explicit else ("agents",)
                 for i in range(len(agents.names))]
        paths += [("obstacles", k, "name") for k in range(len(obstacle_names))]
        for name, path in zip(agents.names + obstacle_names, paths, strict=True):
            if name in seen:
                raise at.error(path, f"got {name!r}, already the name of {_dotted(seen[name][:2])};"
                               " allowed: a unique name", "name")
            seen[name] = path

    def _sensing(self, n: int, at: _Where) -> NDArray[np.int64]:
        s = self.sensing
        rows: list[tuple[int, int]] = []
        paths: list[tuple[str | int, ...]] = []
        if s.in_neighbours is not None:
            if len(s.in_neighbours) != n:
                raise at.error(("sensing", "in_neighbours"), f"got {len(s.in_neighbours)} lists; "
                               f"allowed: one list per agent ({n}, as in agents)", "count")
            for i, row in enumerate(s.in_neighbours):
                for m, j in enumerate(row):
                    rows.append((i, j))
                    paths.append(("sensing", "in_neighbours", i, m))
        elif s.edges is not None:
            rows = [tuple(e) for e in s.edges]
            paths = [("sensing", "edges", k) for k in range(len(rows))]
        else:
            assert s.circulant is not None
            offsets: dict[int, int] = {}
            for m, o in enumerate(s.circulant):
                r = o % n
                if r == 0 or r in offsets:
                    why = "a multiple of n (a self-loop)" if r == 0 else \
                        f"the same mod n as sensing.circulant[{offsets[r]}]"
                    raise at.error(("sensing", "circulant", m), f"got {o}, {why} with n = {n}; "
                                   "allowed: offsets distinct and nonzero mod n", "graph")
                offsets[r] = m
            return _sorted_edges([(i, (i + o) % n) for o in offsets for i in range(n)])
        _check_edges(rows, paths, n, at, "senses")
        return _sorted_edges(rows)

    def _communication(self, n: int, sensing: NDArray[np.int64], at: _Where
                       ) -> tuple[NDArray[np.int64] | None, NDArray[np.float64] | None]:
        c = self.communication
        if c is None:
            return None, None
        if c.edges is None:
            pairs = [tuple(p) for p in np.unique(np.sort(sensing, axis=1), axis=0).tolist()]
            weights = [float(c.weights)] * len(pairs)  # type: ignore[arg-type]
        else:
            pairs = [tuple(e) for e in c.edges]
            _check_edges(pairs, [("communication", "edges", k) for k in range(len(pairs))],
                         n, at, "communicates with", undirected=True)
            weights = c.weights if isinstance(c.weights, list) else [c.weights] * len(pairs)
        rows = [(i, j) for i, j in pairs] + [(j, i) for i, j in pairs]
        a = np.array(list(weights) * 2, float)
        order = np.lexsort((np.array([r[1] for r in rows]), np.array([r[0] for r in rows]))) \
            if rows else np.zeros(0, np.int64)
        return np.array(rows, np.int64).reshape(-1, 2)[order], a[order]

    def _leader_indices(self, n: int, at: _Where) -> tuple[int, ...]:
        if self.leaders is None:
            return ()
        if len(self.leaders) != 2:
            raise at.error(("leaders",), f"got a list of {len(self.leaders)}; allowed: exactly "
                           "2 leaders (leader-follower mode) or none", "leaders")
        idx = tuple(ld.agent for ld in self.leaders)
        for k, i in enumerate(idx):
            if i >= n:
                raise at.error(("leaders", k, "agent"), f"got {i}; allowed: an agent index "
                               f"0..{n - 1}", "leaders")
        if idx[0] == idx[1]:
            raise at.error(("leaders", 1, "agent"), f"got {idx[1]}, the same agent as "
                           "leaders[0]; allowed: two different agents", "leaders")
        return idx

    def _per_agent(self, value: Any, n: int, path: tuple[str, ...], at: _Where
                   ) -> NDArray[np.complex128]:
        if value and isinstance(value[0], int | float):
            return np.full(n, complex(value[0], value[1]))
        if len(value) != n:
            raise at.error(path, f"got {len(value)} vectors; allowed: one [x, y] for all agents "
                           f"or one per agent ({n})", "count")
        return np.array([complex(x, y) for x, y in value], complex).reshape(n)

    def _law(self, beta: NDArray[np.complex128], sensing: NDArray[np.int64],
             comm: NDArray[np.int64] | None, a: NDArray[np.float64] | None,
             alpha: float | str, leaders: tuple[int, ...], ss: np.random.SeedSequence,
             at: _Where) -> FormationLaw:
        def build(al: float | str) -> FormationLaw:
            return FormationLaw.build(beta, sensing, comm=comm, a=a, alpha=al, leaders=leaders,
                                      rng=np.random.default_rng(ss))

        def graph_error(e: Exception) -> ScenarioError:
            text = str(e)
            path = ("communication",) if "communication" in text else (
                ("leaders",) if "leader" in text else ("sensing",))
            return at.error(path, f"{text}; allowed: a 2-rooted sensing graph whose formation "
                            "is reachable, and velocity consensus (docs/paper.md §3)", "graph")

        try:
            return build(alpha)
        except GraphError as e:
            raise graph_error(e) from None
        except (ValueError, np.linalg.LinAlgError) as e:
            if alpha == "auto":
                raise graph_error(e) from None
            try:  # the alpha, or the graph?
                bound = float(build("auto").alpha_bound)
            except (ValueError, np.linalg.LinAlgError) as e2:
                raise graph_error(e2) from None
            raise at.error(("gains", "alpha"), f"got {_fmt(alpha)}; allowed: alpha > {_g(bound)} "
                           "(the stability bound (sqrt(1 + 4 lambda_max(L^H L)) - 1) / 2, "
                           f"docs/paper.md §3; 'auto' gives {_g(AUTO_ALPHA_FACTOR * bound)})",
                           "alpha") from None

    @staticmethod
    def _links(law: FormationLaw) -> NDArray[np.int64]:
        pairs = np.concatenate([np.asarray(law.sensing, np.int64).reshape(-1, 2),
                                np.asarray(law.comm, np.int64).reshape(-1, 2)])
        if pairs.size == 0:
            return np.zeros((0, 2), np.int64)
        return np.unique(np.sort(pairs, axis=1), axis=0).astype(np.int64)

    # -- draws and checks ----------------------------------------------------------------

    def _perturb(self, nominal: _Agents, d: Draw, at: _Where) -> _Agents:
        if self.randomize is None:
            return nominal
        l = nominal.l * d.size[:, 0]  # noqa: E741
        w = nominal.w * d.size[:, 1]
        bad = np.flatnonzero(~((l > 0) & (w > 0) & (l <= LIMIT) & (w <= LIMIT)))
        if bad.size:
            i = int(bad[0])
            raise at.error(("randomize", "size"), f"drew factors {_fmt(d.size[i].tolist())} for "
                           f"agent {i}: size [{_g(l[i])}, {_g(w[i])}]; allowed: factors > 0",
                           "size")
        return _Agents(p=nominal.p + d.position, phi=nominal.phi + d.heading,
                       v=nominal.v + d.velocity, l=l, w=w, m=nominal.m, names=nominal.names,
                       colours=nominal.colours, explicit=nominal.explicit)

    def _drawn_gains(self, drawn: dict[str, float], at: _Where) -> GainsSpec:
        if not drawn:
            return self.gains
        try:
            return GainsSpec.model_validate({**self.gains.model_dump(), **drawn})
        except ValidationError as e:
            issues = []
            for err in e.errors(include_url=False):
                name = str(err["loc"][0])
                allowed = _allowed_text(err["msg"])
                issues.append(at.issue(("randomize", "gains", name), f"drew {name} = "
                                       f"{_fmt(err['input'])}; allowed: {allowed}", "gains"))
            raise ScenarioError(issues) from None

    def _safety(self, g: GainsSpec, drawn: frozenset[str], at: _Where) -> SafetyGains:
        issues: list[Issue] = []

        def bad(name: str, message: str) -> None:
            note = " (drawn by randomize.gains)" if name in drawn else ""
            path = ("randomize", "gains", name) if name in drawn else ("gains", name)
            issues.append(at.issue(path, f"got {_fmt(getattr(g, name))}{note}; allowed: "
                                   f"{message}", "gains"))

        if not g.r_a < g.R_a:
            bad("r_a", f"r_a < R_a (R_a = {_fmt(g.R_a)})")
        if not g.r_m < g.R_m:
            bad("r_m", f"r_m < R_m (R_m = {_fmt(g.R_m)})")
        if not g.R_a < g.r_m:
            bad("R_a", f"R_a < r_m (r_m = {_fmt(g.r_m)}): avoidance must switch off before "
                "maintenance switches on (docs/paper.md §4)")
        def barrier_mu(mu: str, inner: str, outer: str) -> float:
            """The barrier constant (mu1 or mu2): 'auto' or checked against its range."""
            lo, hi, value = getattr(g, inner), getattr(g, outer), getattr(g, mu)
            if not lo < hi:
                return math.nan  # already reported above
            auto, check, fraction = _BARRIERS[mu]
            if value == "auto":
                return auto(lo, hi)
            try:
                check(lo, hi, value)
                return float(value)
            except ValueError:
                bad(mu, f"0 < {mu} < {_g(auto(lo, hi) / fraction)} (pi / (2 ({outer}^2 - "
                    f"{inner}^2)) with {inner} = {_fmt(lo)}, {outer} = {_fmt(hi)}; 'auto' "
                    f"gives {_g(auto(lo, hi))})")
                return math.nan

        mu1 = barrier_mu("mu1", "r_a", "R_a")
        mu2 = barrier_mu("mu2", "r_m", "R_m")
        if g.r_a < g.R_a and g.r_m < g.R_m:
            room = min(g.R_a - g.r_a, g.R_m - g.r_m)
            if not g.delta < room:
                bad("delta", f"0 < delta < min(R_a - r_a, R_m - r_m) = {_g(room)}")
        if issues:
            raise ScenarioError(issues)
        return SafetyGains(
            r_a=g.r_a, R_a=g.R_a, mu1=mu1, mu3=g.mu3, r_m=g.r_m, R_m=g.R_m, mu2=mu2, mu4=g.mu4,
            eps=g.eps, delta=g.delta, avoidance=g.avoidance, maintenance=g.maintenance,
        )

    def _check_geometry(self, ag: _Agents, safety: SafetyGains, links: NDArray[np.int64],
                        obstacles: Rectangles, at: _Where) -> None:
        def where(i: int) -> tuple[str | int, ...]:
            return ("agents", i) if ag.explicit else ("agents",)

        issues: list[Issue] = []
        r = bounding_radius(ag.l, ag.w)
        i, j = candidate_pairs(ag.p, r, 0.0)
        if i.size:
            sd, _ = signed_distance(ag.p[i], ag.phi[i], ag.l[i], ag.w[i],
                                    ag.p[j], ag.phi[j], ag.l[j], ag.w[j])
            hit = np.flatnonzero(np.atleast_1d(sd) <= 0)
            for k in hit[:5]:
                a_, b_, s_ = int(i[k]), int(j[k]), float(np.atleast_1d(sd)[k])
                issues.append(at.issue(where(a_), f"agents[{a_}] and agents[{b_}] overlap at t=0 "
                                       f"(signed distance {_g(s_)}); allowed: disjoint boxes "
                                       "(signed distance > 0)", "overlap"))
            if hit.size > 5:
                issues.append(at.issue(("agents",), f"... and {hit.size - 5} more overlapping "
                                       "pairs", "overlap"))
        if len(obstacles):
            ro = bounding_radius(obstacles.l, obstacles.w)
            i, k = candidate_pairs_between(ag.p, r, obstacles.c, ro, 0.0)
            if i.size:
                sd, _ = signed_distance(ag.p[i], ag.phi[i], ag.l[i], ag.w[i], obstacles.c[k],
                                        obstacles.phi[k], obstacles.l[k], obstacles.w[k])
                sd = np.atleast_1d(sd)
                for m in np.flatnonzero(sd <= 0)[:5]:
                    issues.append(at.issue(
                        ("obstacles", int(k[m])), f"obstacles[{int(k[m])}] overlaps "
                        f"agents[{int(i[m])}] at t=0 (signed distance {_g(float(sd[m]))}); "
                        "allowed: disjoint (signed distance > 0)", "obstacle"))
        if links.size:
            a_, b_ = links[:, 0], links[:, 1]
            sd, _ = signed_distance(ag.p[a_], ag.phi[a_], ag.l[a_], ag.w[a_],
                                    ag.p[b_], ag.phi[b_], ag.l[b_], ag.w[b_])
            sd = np.atleast_1d(sd)
            for m in np.flatnonzero(sd >= safety.R_m)[:5]:
                p, q = int(a_[m]), int(b_[m])
                issues.append(at.issue(
                    where(p), f"maintained link agents[{p}]-agents[{q}] is at distance "
                    f"{_g(float(sd[m]))} at t=0; allowed: distance < R_m = {_fmt(safety.R_m)} on "
                    "every sensing or communication link", "link"))
        if issues:
            raise ScenarioError(issues)

    def _warn(self, ag: _Agents, safety: SafetyGains, obstacles: Rectangles,
              at: _Where) -> None:
        if not safety.avoidance:
            return
        n = ag.p.size
        vn, i, j = _max_closing_speed(ag.p, ag.v, ag.p, ag.v, same=True)
        vo, io, ko = _max_closing_speed(ag.p, ag.v, obstacles.c, np.zeros(len(obstacles)),
                                        same=False)
        for speed, what in ((vn, f"agents[{i}] and agents[{j}]"),
                            (vo, f"agents[{io}] and obstacles[{ko}]")):
            if speed > 0 and n:
                bound = float(mu3_bound(speed, safety.r_a, safety.R_a))
                if safety.mu3 < bound:
                    warnings.warn(ScenarioWarning(str(at.issue(
                        ("gains", "mu3"), f"got {_fmt(safety.mu3)}; below the safety bound "
                        f"v_n^2 / (4 (R_a - r_a)) = {_g(bound)} for the initial closing speed "
                        f"v_n = {_g(speed)} of {what} (docs/paper.md §4): collision-free is not "
                        "guaranteed", "mu3"))), stacklevel=3)
        r = bounding_radius(ag.l, ag.w)
        a_, b_ = candidate_pairs(ag.p, r, safety.r_a)
        if a_.size:
            sd, _ = signed_distance(ag.p[a_], ag.phi[a_], ag.l[a_], ag.w[a_],
                                    ag.p[b_], ag.phi[b_], ag.l[b_], ag.w[b_])
            sd = np.atleast_1d(sd)
            close = np.flatnonzero(sd <= safety.r_a)
            if close.size:
                m = int(close[np.argmin(sd[close])])
                warnings.warn(ScenarioWarning(str(at.issue(
                    ("agents",), f"agents[{int(a_[m])}] and agents[{int(b_[m])}] start at "
                    f"distance {_g(float(sd[m]))} <= r_a = {_fmt(safety.r_a)}, inside the "
                    "avoidance barrier's pole (docs/paper.md §4)", "barrier"))), stacklevel=3)

    @staticmethod
    def _trajectory(spec: LinearSpec | WaypointsSpec, p0: complex) -> Trajectory:
        if isinstance(spec, LinearSpec):
            return Linear(p0, complex(*spec.velocity))
        return Waypoints(np.array(spec.points, float))


@dataclass(frozen=True)
class Setup:
    """A built scenario: everything a run needs (arrays are read-only).

    Attributes
    ----------
    name : str
        Scenario name (the file stem unless ``name:`` is given).
    source : pathlib.Path or None
        The file it was loaded from.
    seed : int
        The seed it was built with.
    p0, v0 : numpy.ndarray of complex, shape (n,)
        Initial positions and velocities.
    phi0 : numpy.ndarray of float, shape (n,)
        Initial headings.
    lengths, widths, masses : numpy.ndarray of float, shape (n,)
        Box sizes (after any randomize draw) and masses.
    colours : numpy.ndarray of uint8, shape (n, 3)
        RGB colours.
    names : tuple of str
        Agent names.
    law : FormationLaw
        The formation law (eq. 4).
    gains : SafetyGains
        Avoidance and maintenance gains, mu1 and mu2 resolved.
    obstacles : Rectangles
        Static obstacles.
    obstacle_names : tuple of str
        Their names.
    links : numpy.ndarray of int64, shape (K, 2)
        Maintained pairs ``i < j`` (the undirected union of the sensing and communication
        pairs), sorted.
    leaders : tuple of (int, Trajectory)
        Leader-follower mode: leader indices and their reference trajectories.
    leader_kp, leader_kd : float
        Leader tracking gains.
    p_tilde0, v_tilde0 : numpy.ndarray of complex, shape (n,)
        Initial p~ and v~ (leaders: 0 and their reference velocity).
    duration, dt : float
        Simulated time and control step.
    substeps : int
        Physics substeps per control step.
    sample_hz : float
        Sampling rate of the recorded trajectory.
    clearance_radius : float
        Pairs closer than this are audited.
    expect : Expect
        The expectations.
    video : Video
        Rendering settings.
    scenario : Scenario
        The model it was built from.
    """

    name: str
    source: Path | None
    seed: int
    p0: NDArray[np.complex128]
    phi0: NDArray[np.float64]
    v0: NDArray[np.complex128]
    lengths: NDArray[np.float64]
    widths: NDArray[np.float64]
    masses: NDArray[np.float64]
    colours: NDArray[np.uint8]
    names: tuple[str, ...]
    law: FormationLaw
    gains: SafetyGains
    obstacles: Rectangles
    obstacle_names: tuple[str, ...]
    links: NDArray[np.int64]
    leaders: tuple[tuple[int, Trajectory], ...]
    leader_kp: float
    leader_kd: float
    p_tilde0: NDArray[np.complex128]
    v_tilde0: NDArray[np.complex128]
    duration: float
    dt: float
    substeps: int
    sample_hz: float
    clearance_radius: float
    expect: Expect
    video: Video
    scenario: Scenario

    @property
    def n(self) -> int:
        """Number of agents."""
        return int(self.p0.size)


# --------------------------------------------------------------------------------------
# Helpers of build
# --------------------------------------------------------------------------------------


def _ro(a: NDArray[Any]) -> NDArray[Any]:
    a = np.array(a, copy=True)
    a.flags.writeable = False
    return a


def _stem(source: str) -> str:
    return "scenario" if source.startswith("<") else Path(source).stem


def _rgb(colour: str | tuple[int, int, int]) -> list[int]:
    if isinstance(colour, str):
        return [int(colour[i:i + 2], 16) for i in (1, 3, 5)]
    return list(colour)


def _sorted_edges(rows: Sequence[tuple[int, int]]) -> NDArray[np.int64]:
    e = np.array(rows, np.int64).reshape(-1, 2)
    return e[np.lexsort((e[:, 1], e[:, 0]))]


def _check_edges(rows: Sequence[tuple[int, int]], paths: Sequence[tuple[str | int, ...]], n: int,
                 at: _Where, verb: str, undirected: bool = False) -> None:
    seen: dict[tuple[int, int], tuple[str | int, ...]] = {}
    for (i, j), path in zip(rows, paths, strict=True):
        for m, x in enumerate((i, j)):
            if x >= n:
                sub = path if path[1] == "in_neighbours" else (*path, m)
                raise at.error(sub, f"got {x}; allowed: an agent index 0..{n - 1}", "graph")
        if i == j:
            raise at.error(path, f"got {_fmt([i, j])}: agent {i} {verb} itself; allowed: "
                           "two different agents", "graph")
        key = (min(i, j), max(i, j)) if undirected else (i, j)
        if key in seen:
            raise at.error(path, f"got {_fmt([i, j])}, the same edge as {_dotted(seen[key])}; "
                           "allowed: each edge once", "graph")
        seen[key] = path


def _place_random(g: RandomGenerator, phi: NDArray[np.float64], l: NDArray[np.float64],  # noqa: E741
                  w: NDArray[np.float64], rng: np.random.Generator, at: _Where
                  ) -> NDArray[np.complex128]:
    """Seeded rejection sampling: agent k's centre is uniform in the region, redrawn until
    its signed distance to every placed agent is >= min_gap (and > 0)."""
    n = phi.size
    xmin, ymin, xmax, ymax = g.region
    r = bounding_radius(l, w)
    p = np.zeros(n, complex)
    batch = 64
    for k in range(n):
        placed = False
        for _ in range(RANDOM_TRIES // batch):
            c = rng.uniform(xmin, xmax, batch) + 1j * rng.uniform(ymin, ymax, batch)
            if k == 0:
                p[0], placed = c[0], True
                break
            # bounding circles decide most candidates; the exact distance the near ones
            gap = np.abs(c[:, None] - p[None, :k]) - r[k] - r[None, :k]  # (batch, k)
            bs, js = np.nonzero(gap < g.min_gap + 1e-12)
            ok = np.ones(batch, bool)
            if bs.size:
                sd, _ = signed_distance(c[bs], phi[k], l[k], w[k], p[js], phi[js], l[js], w[js])
                sd = np.atleast_1d(sd)
                ok[bs[(sd < g.min_gap) | (sd <= 0)]] = False
            if ok.any():
                p[k], placed = c[np.argmax(ok)], True
                break
        if not placed:
            raise at.error(("agents", "region"), f"got {_fmt(list(g.region))}: could not place "
                           f"agent {k} of {n} with min_gap {_fmt(g.min_gap)} in "
                           f"{RANDOM_TRIES} tries; allowed: a region with room for {n} agents "
                           "(larger region, fewer agents or a smaller min_gap)", "generator")
    return p


def _max_closing_speed(p: NDArray[np.complex128], v: NDArray[np.complex128],
                       q: NDArray[np.complex128], u: NDArray[np.complex128], same: bool
                       ) -> tuple[float, int, int]:
    """Largest closing speed ``-(v_i - u_k) . (p_i - q_k) / |p_i - q_k|`` over pairs (i, k)
    (i != k when ``same``), in row blocks of bounded memory."""
    best, bi, bk = 0.0, -1, -1
    if p.size == 0 or q.size == 0:
        return best, bi, bk
    block = max(1, 2**20 // q.size)
    for start in range(0, p.size, block):
        dp = p[start:start + block, None] - q[None, :]
        dv = v[start:start + block, None] - u[None, :]
        dist = np.abs(dp)
        with np.errstate(invalid="ignore", divide="ignore"):
            vn = -(dv.real * dp.real + dv.imag * dp.imag) / dist
        vn = np.where(dist > 0, vn, 0.0)
        if same:
            rows = np.arange(start, min(start + block, p.size))
            vn[rows - start, rows] = 0.0
        flat = int(np.argmax(vn))
        if vn.flat[flat] > best:
            best = float(vn.flat[flat])
            bi, bk = start + flat // q.size, flat % q.size
    return best, bi, bk


# --------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------


def _index_nodes(node: yaml.Node, path: tuple[str | int, ...],
                 lines: dict[tuple[str | int, ...], int], seen: set[int],
                 dupes: list[tuple[tuple[str | int, ...], int, int]]) -> None:
    if id(node) in seen:
        return
    seen.add(id(node))
    if isinstance(node, yaml.MappingNode):
        first: dict[str, int] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                continue
            key, line = key_node.value, key_node.start_mark.line + 1
            if key in first and key != "<<":
                dupes.append(((*path, key), line, first[key]))
            first.setdefault(key, line)
            lines.setdefault((*path, key), line)
            _index_nodes(value_node, (*path, key), lines, seen, dupes)
    elif isinstance(node, yaml.SequenceNode):
        for k, item in enumerate(node.value):
            lines.setdefault((*path, k), item.start_mark.line + 1)
            _index_nodes(item, (*path, k), lines, seen, dupes)


def _parse(text: str, source: str) -> tuple[Any, dict[tuple[str | int, ...], int]]:
    loader = yaml.SafeLoader(text)
    dupes: list[tuple[tuple[str | int, ...], int, int]] = []
    data: Any = None
    try:
        node = loader.get_single_node()
        if node is None:
            return None, {}
        lines: dict[tuple[str | int, ...], int] = {(): node.start_mark.line + 1}
        _index_nodes(node, (), lines, set(), dupes)
        if not dupes:
            data = loader.construct_document(node)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        what = " ".join(x for x in (e.context, e.problem) if x)
        raise ScenarioError(Issue(source, mark.line + 1 if mark else None, "",
                                  f"YAML syntax error: {what}", "yaml")) from None
    except yaml.YAMLError as e:
        raise ScenarioError(Issue(source, None, "", f"YAML error: {e}", "yaml")) from None
    except (ValueError, TypeError, OverflowError, RecursionError) as e:
        raise ScenarioError(Issue(source, None, "", f"YAML value cannot be read: {e}",
                                  "yaml")) from None
    finally:
        loader.dispose()
    if dupes:
        raise ScenarioError([
            Issue(source, line, _dotted(path), f"duplicate key {path[-1]!r} (first at line "
                  f"{first}); allowed: each key once", "yaml")
            for path, line, first in dupes
        ])
    return data, lines


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or pathlib.Path
        The YAML file.

    Returns
    -------
    Scenario
        The validated model (call :meth:`Scenario.build` for the semantic checks).

    Raises
    ------
    ScenarioError
        Unreadable file, YAML syntax error, or schema violation (all of them, one per line).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(Issue(str(path), None, "", f"cannot read the file: {e}",
                                  "file")) from None
    return _validate(text, str(path), path)


def loads(text: str, source: str = "<string>") -> Scenario:
    """Validate a scenario given as YAML text.

    Parameters
    ----------
    text : str
        The YAML document.
    source : str
        Label used in error messages (and, unless it starts with ``<``, the default name).

    Returns
    -------
    Scenario
        The validated model.

    Raises
    ------
    ScenarioError
        YAML syntax error or schema violation.
    """
    return _validate(text, source, None)


def _validate(text: str, source: str, path: Path | None) -> Scenario:
    data, lines = _parse(text, source)
    where = _Where(source, lines)
    if not isinstance(data, dict):
        raise where.error((), f"got {_fmt(data)}; allowed: a mapping with the keys "
                          f"{', '.join(Scenario.model_fields)}", "schema")
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as e:
        raise ScenarioError(_issues(e, data, where)) from None
    except RecursionError:
        raise where.error((), "the document is recursive (a YAML alias refers to itself); "
                          "allowed: a tree", "schema") from None
    scenario._source = source
    scenario._path = path
    scenario._lines = lines
    return scenario


def json_schema() -> dict[str, Any]:
    """The JSON Schema of scenario files (``rectform schema``), for editors."""
    schema = Scenario.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "rectform scenario"
    return schema


# --------------------------------------------------------------------------------------
# pydantic errors -> Issues
# --------------------------------------------------------------------------------------


def _is_union(tp: Any) -> bool:
    return get_origin(tp) in (Union, types.UnionType)


def _strip(tp: Any) -> Any:
    """Remove Annotated wrappers and Optional."""
    while True:
        if get_origin(tp) is Annotated:
            tp = get_args(tp)[0]
        elif _is_union(tp) and len([m for m in get_args(tp) if m is not type(None)]) == 1:
            tp = next(m for m in get_args(tp) if m is not type(None))
        else:
            return tp


def _is_model(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _member(tp: Any, tag: Any) -> Any:
    """The member of a tagged union selected by ``tag`` (None if there is none)."""
    for m in get_args(tp):
        meta = get_args(m)[1:] if get_origin(m) is Annotated else ()
        if any(isinstance(x, Tag) and x.tag == tag for x in meta):
            return m
        sm = _strip(m)
        if _is_model(sm):
            for f in sm.model_fields.values():
                if get_origin(f.annotation) is Literal and tag in get_args(f.annotation):
                    return m
    return None


def _union_tags(tp: Any) -> list[Any]:
    out = []
    for m in get_args(tp):
        sm = _strip(m)
        if _is_model(sm):
            for f in sm.model_fields.values():
                if get_origin(f.annotation) is Literal:
                    out.extend(get_args(f.annotation))
                    break
    return out


def _walk(loc: Sequence[str | int]) -> tuple[tuple[str | int, ...], Any, Any]:
    """Map a pydantic error location to (field path, enclosing model, type at the end).

    Union tags are dropped from the path; ``[key]`` (a dict key error) is skipped.
    """
    tp: Any = Scenario
    parent: Any = None
    path: list[str | int] = []
    for el in loc:
        if el == "[key]":
            continue
        tp = _strip(tp)
        if _is_model(tp):
            parent = tp
            path.append(el)
            field = tp.model_fields.get(el) if isinstance(el, str) else None
            tp = field.annotation if field is not None else None
        elif get_origin(tp) in (list, tuple) and isinstance(el, int):
            args = get_args(tp)
            path.append(el)
            tp = args[0] if len(args) == 1 or (len(args) == 2 and args[1] is Ellipsis) else (
                args[el] if el < len(args) else None)
        elif get_origin(tp) is dict:
            path.append(el)
            tp = get_args(tp)[1]
        elif _is_union(tp):
            tp = _member(tp, el)  # a tag: not part of the path
        else:
            path.append(el)
            tp = None
    return tuple(path), parent, _strip(tp) if tp is not None else None


def _lookup(data: Any, path: Sequence[str | int]) -> Any:
    for el in path:
        try:
            data = data[el]
        except (KeyError, IndexError, TypeError):
            return None
    return data


def _allowed_text(msg: str) -> str:
    for prefix in ("Value error, ", "Input should be "):
        if msg.startswith(prefix):
            msg = msg[len(prefix):]
    return msg


def _issues(err: ValidationError, data: Any, at: _Where,
            prefix: tuple[str, ...] = ()) -> list[Issue]:
    """One Issue per pydantic error; ``prefix`` is the path of the validated model under a
    scenario (``("video",)`` for a ``Video``), and ``data`` what the scenario holds."""
    issues: list[Issue] = []
    for e in err.errors(include_url=False):
        loc = prefix + tuple(e["loc"])
        path, parent, tp = _walk(loc)
        kind, ctx, value = e["type"], e.get("ctx") or {}, e.get("input")
        if kind == "rectform":
            path = path + tuple(ctx.get("at", ()))
            message = f"got {_fmt(ctx.get('got'))}; allowed: {ctx.get('allowed')}"
        elif kind == "extra_forbidden":
            keys = ", ".join(parent.model_fields) if parent is not None else "?"
            message = f"unknown key {path[-1]!r}; allowed keys: {keys}"
        elif kind == "invalid_key":
            message = f"got key {_fmt(value)}; allowed: string keys"
        elif kind == "missing" and path and isinstance(path[-1], int):
            seq = _lookup(data, path[:-1])
            want = len(get_args(_strip(_walk(loc[:-1])[2]) or ())) or "more"
            path = path[:-1]
            message = f"got {_fmt(seq)}; allowed: a list of {want} items"
        elif kind == "missing":
            message = f"missing required key {path[-1]!r}"
        elif kind in ("union_tag_not_found", "union_tag_invalid"):
            key = str(ctx.get("discriminator", "'?'")).strip("'")
            tags = ctx.get("expected_tags") or ", ".join(repr(t) for t in _union_tags(tp))
            if kind == "union_tag_not_found":
                message = f"missing required key {key!r}; allowed: {tags}"
            else:
                message = f"got {_fmt(ctx.get('tag'))}; allowed: {tags}"
            path = (*path, key)
        elif kind in ("model_type", "model_attributes_type", "dict_type") and _is_model(tp):
            message = f"got {_fmt(value)}; allowed: a mapping with the keys " + \
                ", ".join(tp.model_fields)
        elif kind in ("too_short", "too_long") and ctx.get("field_type") == "Tuple":
            n = ctx.get("max_length", ctx.get("min_length"))
            message = f"got {_fmt(value)}; allowed: a list of {n} items"
        elif kind == "tuple_type" and get_origin(tp) is tuple:
            message = f"got {_fmt(value)}; allowed: a list of {len(get_args(tp))} items"
        elif kind == "list_type":
            message = f"got {_fmt(value)}; allowed: a list"
        elif kind == "string_pattern_mismatch" and ctx.get("pattern") == HEX_PATTERN:
            message = f"got {_fmt(value)}; allowed: a colour '#rrggbb' (hex digits)"
        else:
            message = f"got {_fmt(value)}; allowed: {_allowed_text(e['msg'])}"
        issues.append(at.issue(path, message, "schema"))
    return issues
