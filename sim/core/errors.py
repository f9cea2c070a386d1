"""What a rectform command can end with: its exit codes and the base of the errors it
reports to the user.

Every command of ``rectform`` returns an :class:`ExitCode`; an error a user can act on
derives from :class:`RectformError` and names the exit code it ends the command with, so
one handler (:func:`sim.batch.cli.run_command`) turns any of them into a message and a code.
"""

from __future__ import annotations

import enum
from typing import ClassVar

__all__ = ["ExitCode", "RectformError", "shown"]


class ExitCode(enum.IntEnum):
    """The exit codes of every ``rectform`` command."""

    #: Everything passed.
    OK = 0
    #: An expectation or a run failed (or a cluster lost runs).
    FAILED = 1
    #: Invalid input: nothing was run.
    INVALID = 2
    #: Ctrl-C (the finished work is kept where the command says).
    INTERRUPTED = 130


class RectformError(Exception):
    """An error a user can act on: its message says what and where, ``exit_code`` how the
    command ends (invalid input unless a subclass says otherwise)."""

    exit_code: ClassVar[ExitCode] = ExitCode.INVALID


def shown(value: object, most: int = 60) -> str:
    """``repr(value)`` cut to ``most`` characters, as an error message quotes what it got
    (a value may be huge: a message stays a line)."""
    text = repr(value)
    return text if len(text) <= most else text[: most - 3] + "..."
