"""What the benchmark refuses: an unknown suite, family, tier, robot or seed selection."""

from __future__ import annotations

from sim.core.errors import RectformError

__all__ = ["SuiteError"]


class SuiteError(RectformError):
    """A suite or a selection of its episodes that does not exist (exit code 2); the
    message names the value and what exists."""
