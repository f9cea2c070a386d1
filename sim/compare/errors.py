"""What a comparison refuses: its invalid-input error."""

from __future__ import annotations

from sim.core.errors import RectformError

__all__ = ["CompareError"]


class CompareError(RectformError, ValueError):
    """Invalid comparison input (controllers, options, scenario); nothing was run."""
