"""The top level of a scenario file: :class:`ScenarioSpec`, every block and where it came from.

:class:`~sim.scenario.model.Scenario` adds what a scenario does (``build``,
``with_video``); this class is only the schema and the source lines, so that the modules
that build a scenario can name its type without importing the class that calls them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from annotated_types import Ge, Lt
from pydantic import Field, PrivateAttr, Strict

from sim.scenario.agents import Agents, ObstacleSpec
from sim.scenario.controller import ControllerSpec
from sim.scenario.disturbances import Disturbances
from sim.scenario.errors import FieldPath, Where
from sim.scenario.fields import Model, Name, Text
from sim.scenario.gains import GainsSpec, InitialSpec
from sim.scenario.graphs import CommunicationSpec, FormationSpec, SensingSpec
from sim.scenario.leaders import LeaderSpec
from sim.scenario.randomize_spec import RandomizeSpec
from sim.scenario.settings import Audit, Expect, Timing, Video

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
    controller: ControllerSpec = Field(
        default_factory=ControllerSpec,
        description="What computes the accelerations: {kind: paper|cbf|nominal|python, "
        "target, options} (default: the paper's law)."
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
