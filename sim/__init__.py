"""rectform's simulator: the pymunk world, scenarios, the run loop, metrics and rendering.

``sim.run(scenario)`` runs one scenario (a path, a loaded Scenario or a Setup) and returns a
``sim.Result``; imported lazily, so ``import sim`` stays cheap.
"""

from __future__ import annotations

from typing import Any

__all__ = ["Result", "run"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from sim import runner
        return getattr(runner, name)
    raise AttributeError(f"module 'sim' has no attribute {name!r}")
