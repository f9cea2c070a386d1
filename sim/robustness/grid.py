"""What ``rectform robustness`` varies: the ``--vary KEY=START:STOP:COUNT`` items, and the
scenario text at each level.

A key is a dotted path into the scenario file; one that starts with a block of
``disturbances:`` (``actuation``, ``sensing``, ``comms``, ``faults``, ``environment``) is
read inside it, so ``comms.latency`` means ``disturbances.comms.latency``. Each ``--vary``
is its own one-factor sweep: the other keys keep the file's values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import yaml

from sim.core.errors import RectformError
from sim.scenario import Scenario, ScenarioError, loads

__all__ = ["DISTURBANCE_BLOCKS", "MOST_LEVELS", "RobustnessError", "Vary", "parse_vary", "text_at"]

#: The blocks of ``disturbances:`` a key may start with.
DISTURBANCE_BLOCKS = ("actuation", "sensing", "comms", "faults", "environment")


class RobustnessError(RectformError, ValueError):
    """Invalid ``rectform robustness`` input (nothing was run)."""


@dataclass(frozen=True)
class Vary:
    """One ``--vary`` item: the key as given, its path in the file and its levels."""

    key: str
    path: tuple[str, ...]
    levels: tuple[float, ...]


#: The most levels of one ``--vary``: more than a curve's plot can show apart (each level is
#: a scenario validated before any run).
MOST_LEVELS = 1000


def parse_vary(text: str) -> Vary:
    """``KEY=START:STOP:COUNT`` -> :class:`Vary` (COUNT levels from START to STOP).

    Raises
    ------
    RobustnessError
        Naming the item, the value and what is allowed.
    """
    key, sep, spec = text.partition("=")
    parts = spec.split(":")
    allowed = "KEY=START:STOP:COUNT, e.g. comms.latency=0:0.8:17"
    if not sep or not key or len(parts) != 3 or any(not p for p in key.split(".")):
        raise RobustnessError(f"--vary {text!r}: allowed: {allowed}")
    try:
        start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise RobustnessError(f"--vary {text!r}: START and STOP must be numbers and COUNT "
                              f"an integer; allowed: {allowed}") from None
    if not (math.isfinite(start) and math.isfinite(stop)) or not 1 <= count <= MOST_LEVELS:
        raise RobustnessError(f"--vary {text!r}: START and STOP must be finite, COUNT from 1 "
                              f"to {MOST_LEVELS}")
    path = tuple(key.split("."))
    if path[0] in DISTURBANCE_BLOCKS:
        path = ("disturbances", *path)
    levels = tuple(round(float(x), 12) for x in np.linspace(start, stop, count))
    return Vary(key, path, levels)


def text_at(text: str, source: str, vary: Vary, level: float) -> tuple[str, Scenario]:
    """The scenario text with ``vary``'s key at ``level``, and that scenario, validated.

    Raises
    ------
    RobustnessError
        The key leads through something other than a block, or the scenario refuses the
        level (the scenario's own message, with the key and the level).
    """
    doc: dict[str, Any] = yaml.safe_load(text) or {}
    node = doc
    for name in vary.path[:-1]:
        node = node.setdefault(name, {})
        if not isinstance(node, dict):
            raise RobustnessError(f"--vary {vary.key}: {name} is not a block in {source}")
    node[vary.path[-1]] = level
    out = yaml.safe_dump(doc, sort_keys=False)
    try:
        return out, loads(out, source)
    except ScenarioError as exc:
        raise RobustnessError(f"--vary {vary.key} = {level:g}: {exc}") from None
