"""The type of ``summary.json``: what one run shows, and its ``schema_version``.

:class:`Summary` is a ``TypedDict``, so a summary stays the plain ``dict`` that
:func:`sim.record.summary.build_summary` makes and ``json`` reads: building one costs no
validation or copy (a sweep makes thousands), while mypy checks every key a consumer reads
against this one definition. pydantic turns the same type into a JSON Schema
(:func:`json_schema`, ``rectform schema --summary``) and is imported only then.

Complex numbers are ``complex`` in memory and ``[re, im]`` in the file; non-finite floats
are written as ``null`` (NaN) or ``"inf"`` (:func:`sim.record.results.jsonable`).
"""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal, NotRequired

# pydantic reads TypedDicts of typing_extensions on Python 3.11 (typing's lacks what it needs).
from typing_extensions import TypedDict

from sim.core.errors import shown

#: The version of the layout below; a summary of another version is refused
#: (:func:`check_version`). It changes when a key is removed, renamed or changes meaning;
#: a key added within a version is optional (``NotRequired``), so that every reader of the
#: version still reads every summary of it.
SCHEMA_VERSION = 1

#: complex in memory, [re, im] in summary.json.
Complex = complex | tuple[float, float]
Status = Literal["completed", "diverged", "interrupted", "stopped"]


def as_complex(x: Complex) -> complex:
    """A complex number of a summary, in memory (complex) or read back ([re, im])."""
    return x if isinstance(x, complex) else complex(x[0], x[1])


class SummaryError(ValueError):
    """A file that is not a summary this rectform reads."""


class SummaryVersionError(SummaryError):
    """A summary of a ``schema_version`` this rectform does not read."""


class Parameters(TypedDict):
    """The law's parameters and the run's settings, as the scenario resolved them."""

    n: int
    mode: Literal["leaderless", "leader-follower"]
    leaders: list[int]
    alpha: float
    alpha_bound: float
    r_a: float
    R_a: float
    mu1: float
    mu3: float
    r_m: float
    R_m: float
    mu2: float
    mu4: float
    eps: float
    delta: float
    avoidance: bool
    obstacle_avoidance: bool
    maintenance: bool
    dt: float
    substeps: int
    duration: float
    clearance_radius: float
    sensing_edges: int
    maintained_links: int
    obstacles: int


class ContactRecord(TypedDict):
    """One contact pymunk reported (agent i with agent or obstacle j)."""

    t: float
    kind: Literal["agent-agent", "agent-obstacle"]
    i: int
    j: int
    point: Complex
    depth: float


class Clearance(TypedDict):
    """The least clearance (m) as the controllers and as pymunk measured it; None when no
    pair came within the audit radius."""

    controllers: float | None
    pymunk: float | None


class MinClearance(TypedDict):
    agents: Clearance
    obstacles: Clearance
    audit_radius: float
    max_disagreement: float | None
    pairs_compared: int


class Links(TypedDict):
    """The maintained links: the longest (m), R_m, and those lost."""

    max_distance: float | None
    R_m: float
    lost: int
    lost_pairs: list[list[int]]


class Formation(TypedDict):
    """The final formation: its error, the fitted w1 and when the error settled."""

    final_error: float
    w1: Complex
    abs_w1: float
    arg_w1: float
    settle_time: float | None
    settle_tolerance: float
    velocity_consensus_error: float
    #: README's records of sensitive runs: the median over this many perturbed starts.
    median_of: NotRequired[int]


class EntrySpeed(TypedDict):
    """The worst closing speeds (m/s) at R_a, the mu3 set and the mu3 they need."""

    worst_agents: float
    worst_obstacles: float
    mu3: float
    mu3_bound: float


class Chattering(TypedDict):
    mean: float
    max: float


class BarrierViolations(TypedDict):
    avoidance: int
    maintenance: int


class Stall(TypedDict):
    """One stall (:mod:`sim.diagnose.stall`)."""

    start: float
    end: float
    ongoing: bool
    kind: str
    pairs: dict[str, list[list[int]]]
    pair_counts: dict[str, int]
    error: float
    speed: dict[str, float]


class Expectation(TypedDict):
    """One promise of the scenario's ``expect:`` block, and what the run showed.

    A run that did not complete judges none: ``passed`` is None, ``not_judged`` says how
    it ended (``"interrupted at t = 2.31 s"``) and ``observed`` is what was measured until
    then.
    """

    name: str
    expected: bool | float | int
    observed: bool | float | int | None
    passed: bool | None
    not_judged: NotRequired[str]


class PeakSpeed(TypedDict):
    """The largest speed of any agent at any control step (m/s), whose and when."""

    value: float
    agent: int
    t: float


class Names(TypedDict):
    """The name of every agent and obstacle, by index (``aK`` / ``oK`` where the scenario
    gives none): what a report shows beside the indices of contacts and speeds."""

    agents: list[str]
    obstacles: list[str]


class Failures(TypedDict):
    """What preceded contacts and lost links (:mod:`sim.record.causes`)."""

    events: int
    by_cause: dict[str, int]
    first: list[dict[str, Any]]


class ControlRun(TypedDict):
    """One negative control of a certificate and how often it broke it."""

    control: str
    broke: int
    runs: int
    discriminates: bool


class Held(TypedDict):
    held: int
    runs: int


class Certificate(TypedDict):
    """A certificate's verdict (``rectform run --controls``, :mod:`sim.certificates`)."""

    discriminates: bool
    scenario: Held
    controls: list[ControlRun]


class Summary(TypedDict):
    """``summary.json``: one run, what pymunk and the metrics measured, and its verdict.

    ``controller`` (:class:`sim.pipeline.simulation.Simulation`), ``prediction``
    (:func:`sim.diagnose.prediction.summary`), ``disturbances`` and ``drawn`` (the values
    randomize drew) are the blocks of their own modules.
    """

    schema_version: int
    scenario: str
    source: str | None
    seed: int | None
    status: Status
    reason: str | None
    trajectory_sha256: str
    versions: dict[str, str]
    platform: dict[str, Any]
    parameters: Parameters
    collision_free: bool
    contact_count: int
    contacts: list[ContactRecord]
    min_clearance: MinClearance
    links: Links
    formation: Formation
    entry_speed: EntrySpeed
    chattering: Chattering
    control_effort: float
    barrier_violations: BarrierViolations
    controller: dict[str, Any]
    drawn: dict[str, Any]
    prediction: dict[str, Any]
    stalls: list[Stall]
    steps: int
    wall_time: float
    expectations: list[Expectation]
    passed: bool
    failures: Failures
    #: absent in a summary of no step
    peak_speed: NotRequired[PeakSpeed]
    #: every run writes it; a reader shows bare indices without it
    names: NotRequired[Names]
    #: the time (s) of the last control step of a run that did not complete: every
    #: figure is measured up to it
    measured_until: NotRequired[float]
    disturbances: NotRequired[dict[str, Any]]
    dynamics: NotRequired[dict[str, Any]]
    #: ``rectform run --controls``: the perturbed starts, and each certificate's verdict.
    controls: NotRequired[dict[str, Any]]
    certificates: NotRequired[dict[str, Certificate]]


def check_version(data: Any, source: str | Path) -> Summary:
    """``data`` (a parsed summary.json) as a :class:`Summary`.

    Raises
    ------
    SummaryVersionError
        ``data`` is not a mapping, or has another ``schema_version`` (or none), named with
        the version this rectform reads.
    """
    if not isinstance(data, Mapping):
        raise SummaryVersionError(f"{source}: not a summary (a JSON object); allowed: the "
                                  f"summary.json of rectform run, schema_version "
                                  f"{SCHEMA_VERSION}")
    found = data.get("schema_version")
    if found != SCHEMA_VERSION:
        shown = "none" if found is None else repr(found)
        raise SummaryVersionError(
            f"{source}: summary of schema_version {shown}; this rectform reads schema_version "
            f"{SCHEMA_VERSION} (run the scenario again with this rectform)")
    return data  # type: ignore[return-value]  # the keys are the writer's, of this version


def check_summary(data: Any, source: str | Path) -> Summary:
    """``data``, a summary.json read from a file, as a :class:`Summary`: of this version
    (:func:`check_version`) and of its layout, every required key there and every value of
    its type, so that a reader of a summary meets no key it lacks and no value it cannot
    use. Keys the layout does not know are left alone (a later version's additions).

    Raises
    ------
    SummaryError
        The first field out of the layout: its path, what it holds and what is allowed.
    """
    from pydantic import ValidationError

    summary = check_version(data, source)
    try:
        _adapter().validate_python(summary)
    except ValidationError as exc:
        e = exc.errors(include_url=False)[0]
        where = ".".join(str(k) for k in e["loc"])
        if e["type"] == "missing":
            raise SummaryError(f"{source}: {where}: missing; allowed: a summary with every "
                               "required key (rectform schema --summary)") from None
        wanted = e["msg"].removeprefix("Input should be ")
        raise SummaryError(f"{source}: {where}: got {shown(e['input'])}; allowed: {wanted} "
                           "(rectform schema --summary)") from None
    return summary


@functools.cache
def _adapter() -> Any:
    """pydantic's validator of :class:`Summary`, made once (pydantic imported then)."""
    from pydantic import TypeAdapter

    return TypeAdapter(Summary)


def read_summary(path: str | Path) -> Summary:
    """The summary.json at ``path``, of this :data:`SCHEMA_VERSION` and its layout.

    Raises
    ------
    OSError, ValueError
        The file cannot be read or is no JSON; :class:`SummaryError` (a ValueError) for
        another schema version or a field out of the layout (:func:`check_summary`).
    """
    return check_summary(json.loads(Path(path).read_text(encoding="utf-8")), path)


def json_schema() -> dict[str, Any]:
    """The JSON Schema of summary.json (``rectform schema --summary``)."""
    from pydantic import TypeAdapter

    schema: dict[str, Any] = TypeAdapter(Summary).json_schema(mode="serialization")
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = f"rectform summary.json, schema_version {SCHEMA_VERSION}"
    return schema
