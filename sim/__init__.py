"""rectform's simulator: the pymunk world, scenarios, the run loop, metrics and rendering.

``sim.run(scenario)`` runs one scenario (a path, a loaded Scenario or a Setup) and returns a
``sim.Result``; ``sim.Simulation(scenario)`` steps it (``reset``, ``step``, ``done``,
``result``, ``close``). Imported lazily, so ``import sim`` stays cheap.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

import controllers  # noqa: F401  # first: it fixes numpy's and numba's CPU target (determinism.py)

_HOMES = {"run": "sim.pipeline.runner", "Result": "sim.record.results",
          "Simulation": "sim.pipeline.simulation", "StepInfo": "sim.pipeline.simulation",
          "SimulationError": "sim.pipeline.simulation"}
__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    if name in _HOMES:
        return getattr(import_module(_HOMES[name]), name)
    raise AttributeError(f"module 'sim' has no attribute {name!r}")
