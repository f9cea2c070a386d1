"""Scenario files: the YAML schema, loading with line numbers, checks, and building a run.

A scenario file is YAML validated by :class:`Scenario` (every block ``extra="forbid"``).
:func:`load` / :func:`loads` parse it, keeping the YAML line of every key and list item so
that errors name it, and refusing hostile documents (size, depth, alias expansion) before
validation. :func:`build` (or :meth:`Scenario.build`) resolves it into a :class:`Setup`:
numpy arrays, the :class:`~controllers.formation.FormationLaw`, the
:class:`~controllers.composite.SafetyGains` and the obstacles, after the semantic checks
(docs/paper.md §3, §4). Every problem is a :class:`ScenarioError` whose lines read
``file:line: field.path: got VALUE; allowed: WHAT``.

Modules, in the order they depend on each other: ``errors`` (Issue, ScenarioError, the
line lookup), ``fields`` (field types and limits), the schema by topic (``agents``,
``graphs``, ``leaders``, ``gains``, ``controller``, ``settings``, ``randomize_spec``, and
``document`` for the top level), ``validation`` (pydantic errors as Issues), ``parsing``
(bounded YAML parsing), ``randomize`` (draws of the ``randomize:`` block), ``bodies`` and ``law``
(resolution into arrays and the law), ``checks`` (semantic checks and warnings), ``setup``
(the Setup), ``builder`` (:func:`build`, the randomize retry loop), ``model``
(:class:`Scenario`, :func:`json_schema`) and ``loading`` (:func:`load`, :func:`loads`).
"""

from __future__ import annotations

from sim.scenario.agents import (
    AgentSpec,
    FormationGenerator,
    GridGenerator,
    ObstacleSpec,
    RandomGenerator,
    RingGenerator,
)
from sim.scenario.builder import build
from sim.scenario.controller import ControllerSpec
from sim.scenario.document import ScenarioSpec
from sim.scenario.errors import INAPPLICABLE, Issue, ScenarioError, ScenarioWarning
from sim.scenario.fields import LIMIT, MAX_AGENTS
from sim.scenario.gains import GainsSpec, InitialSpec
from sim.scenario.graphs import CommunicationSpec, FormationSpec, SensingSpec
from sim.scenario.leaders import LeaderSpec, LinearSpec, WaypointsSpec
from sim.scenario.loading import load, loads
from sim.scenario.model import Scenario, json_schema
from sim.scenario.parsing import MAX_BYTES, MAX_DEPTH, MAX_NODES, read_text
from sim.scenario.randomize_spec import NormalDist, RandomizeSpec, UniformDist
from sim.scenario.settings import Audit, Expect, Timing, Video
from sim.scenario.setup import Setup

__all__ = [
    "INAPPLICABLE",
    "LIMIT",
    "MAX_AGENTS",
    "MAX_BYTES",
    "MAX_DEPTH",
    "MAX_NODES",
    "AgentSpec",
    "Audit",
    "CommunicationSpec",
    "ControllerSpec",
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
    "ScenarioSpec",
    "ScenarioWarning",
    "SensingSpec",
    "Setup",
    "Timing",
    "UniformDist",
    "Video",
    "WaypointsSpec",
    "build",
    "json_schema",
    "load",
    "loads",
    "read_text",
]
