"""The top level of a scenario file: :class:`ScenarioSpec`, every block and where it came from.

:class:`~sim.scenario.model.Scenario` adds what a scenario does (``build``,
``with_video``); this class is only the schema and the source lines, so that the modules
that build a scenario can name its type without importing the class that calls them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from annotated_types import Ge, Lt
from pydantic import Field, PrivateAttr, Strict, model_validator

from sim.scenario.agents import Agents, ObstacleSpec
from sim.scenario.controller import ControllerSpec
from sim.scenario.disturbances import Disturbances
from sim.scenario.dynamics import DynamicsBlock
from sim.scenario.errors import FieldPath, Where, fail, fmt
from sim.scenario.fields import Model, Name, Text
from sim.scenario.gains import GainsSpec, InitialSpec
from sim.scenario.graphs import CommunicationSpec, FormationSpec, SensingSpec
from sim.scenario.leaders import LeaderSpec
from sim.scenario.randomize_spec import RandomizeSpec
from sim.scenario.settings import CHECKS, Audit, Expect, Timing, Video

__all__ = ["ScenarioSpec"]


class ScenarioSpec(Model):
    """The fields of a scenario file, and the file and YAML lines it was read from."""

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
        description="Sensing graph: {in_neighbours} | {edges} | {circulant} | {bisection}; "
        "must be 2-rooted."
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
    controller: ControllerSpec = Field(
        default_factory=ControllerSpec,
        description="What computes the accelerations: {kind: paper|cbf|nominal|python, "
        "target, options} (default: the paper's law)."
    )
    # An absent block is left out of the dump, so the content digest of a scenario that
    # names no model (sim.batch.rows.digest) is the one it has without the block.
    dynamics: DynamicsBlock | None = Field(
        None, exclude_if=lambda d: d is None,
        description="How the boxes move under the command: {model, preset, max_speed, ...} "
        "for the fleet, or a list of them, one per agent (default: the double integrator of "
        "eq. 2)."
    )
    timing: Timing = Field(description="duration, dt, substeps, sample_hz.")
    audit: Audit = Field(default_factory=Audit, description="Clearance audit settings.")
    expect: Expect = Field(default_factory=Expect, description="What the run must show.")
    video: Video = Field(default_factory=Video, description="Rendering settings.")
    disturbances: Disturbances | None = Field(
        None, description="What real robots have: actuation limits, noise and delay, sensing "
        "noise and delay, message latency and loss, faults, wind (docs/scenarios.md)."
    )
    randomize: RandomizeSpec | None = Field(
        None, description="Random perturbations per run (sweeps, rectform run --seed)."
    )

    @model_validator(mode="after")
    def _expect_can_fail(self) -> ScenarioSpec:
        """Refuse expectations that no run can fail: a gate that passes by construction
        proves nothing (``contacts_at_least: 0`` is refused by its own bound)."""
        e = self.expect
        if "expect" in self.model_fields_set and not e.checks:
            raise fail(("expect",), e.model_dump(exclude_unset=True),
                       f"at least one check ({', '.join(CHECKS)})")
        if e.settle_time_below is not None and e.settle_time_below >= self.timing.duration:
            raise fail(("expect", "settle_time_below"), e.settle_time_below,
                       f"a time below timing.duration ({fmt(self.timing.duration)}); at or above "
                       "it the bound only asks that the error settles at all")
        if e.no_stall is True and not (self.gains.avoidance or self.gains.maintenance):
            raise fail(("expect", "no_stall"), True, "false, or a barrier on (gains.avoidance "
                       "or gains.maintenance): a stall needs a pair held at a barrier, so "
                       "with both off no run stalls")
        if e.no_stall is True and self.timing.duration < 2 * e.stall_window:
            raise fail(("expect", "no_stall"), True,
                       f"false, or a timing.duration ({fmt(self.timing.duration)}) of at least "
                       f"two expect.stall_window ({fmt(e.stall_window)}): the stall detector "
                       "judges the error's pace from one window to the next, so a shorter "
                       "run never stalls")
        return self

    _source: str = PrivateAttr("<scenario>")
    _path: Path | None = PrivateAttr(None)
    _lines: dict[FieldPath, int] = PrivateAttr(default_factory=dict)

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
        return self.where().line(path)

    def where(self) -> Where:
        """The source and line map, to turn a field path into an Issue."""
        return Where(self._source, self._lines)

    def located(self, source: str, path: Path | None,
                lines: dict[FieldPath, int]) -> None:
        """Remember where this scenario was read from (set once, by the loader)."""
        self._source, self._path, self._lines = source, path, lines
