"""What a comparison can end with: its exit codes and its invalid-input error."""

from __future__ import annotations

__all__ = ["EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_INVALID", "EXIT_OK", "CompareError"]

#: Exit codes of ``rectform compare`` (the same as ``rectform run``'s): the comparison holds
#: (docs/comparison.md says when), it does not, invalid input (nothing was run), interrupted.
EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130


class CompareError(ValueError):
    """Invalid comparison input (controllers, options, scenario); nothing was run."""
