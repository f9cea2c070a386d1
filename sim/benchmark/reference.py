"""The reference run of an episode, from which the score's T_ref comes (docs/benchmark.md).

The reference is the formation law alone (eq. 4, the ``nominal`` controller, both
barriers off) from the episode's start, with no disturbance, no obstacle, and contacts
disabled (the boxes pass through each other: :class:`~sim.pipeline.simulation.Simulation`
with ``contacts=False``), on the episode's robot. It depends on the family, the robot and
the seed, never on the contender or the tier, so every contender is measured against the
same clock. Its settle time at the family's tolerance is the episode's ``t_ref``.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import yaml

from sim.pipeline.simulation import Simulation
from sim.scenario import loads

if TYPE_CHECKING:
    from sim.benchmark.episode import Episode

__all__ = ["Reference", "reference_document", "run_reference", "scenario_text"]


@dataclass(frozen=True)
class Reference:
    """What the reference run showed: when the formation error settled below the
    tolerance (None: it never did within the time limit) and its final value."""

    settle_time: float | None
    final_error: float


def scenario_text(document: Mapping[str, Any]) -> str:
    """``document`` as the YAML text ``rectform run`` reads (keys in the document's order)."""
    return yaml.safe_dump(dict(document), sort_keys=False, default_flow_style=None, width=100)


def reference_document(episode: Episode | Mapping[str, Any]) -> dict[str, Any]:
    """The document of ``episode``'s reference run: its start, formation, graphs, robot
    and timing, with the ``nominal`` controller, no barrier, no obstacle, no disturbance,
    and the formation error as its only expectation. Run it with ``contacts=False``
    (:func:`run_reference`)."""
    source = episode if isinstance(episode, Mapping) else episode.document
    doc = copy.deepcopy(dict(source))
    for key in ("disturbances", "obstacles", "controller", "expect"):
        doc.pop(key, None)
    doc["name"] = f"{doc.get('name', 'episode')}-reference"
    doc["gains"] = {**doc["gains"], "avoidance": False, "maintenance": False}
    doc["controller"] = {"kind": "nominal"}
    tolerance = source["expect"]["settle_tolerance"]
    doc["expect"] = {"formation_error_below": tolerance, "settle_tolerance": tolerance}
    return doc


def run_reference(episode: Episode | Mapping[str, Any]) -> Reference:
    """Run ``episode``'s reference (:func:`reference_document`) with contacts disabled."""
    doc = reference_document(episode)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the prediction's warnings concern the contender
        sim = Simulation(loads(scenario_text(doc), f"<{doc['name']}>"), contacts=False)
        while not sim.done:
            sim.step()
        summary = sim.result().summary
    formation = summary["formation"]
    return Reference(formation["settle_time"], formation["final_error"])
