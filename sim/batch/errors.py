"""What a batch of runs can end with besides its rows: invalid input, a lost backend,
Ctrl-C."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from sim.core.errors import ExitCode, RectformError

__all__ = ["BatchAborted", "BatchError", "BatchInterrupted"]


class BatchError(RectformError, ValueError):
    """Invalid batch input (options, scenario, output folder, scheduler); nothing was run."""


class BatchAborted(RectformError, RuntimeError):
    """The execution backend failed (the Dask scheduler went away, local workers cannot
    start); the finished rows are kept."""

    exit_code: ClassVar[ExitCode] = ExitCode.FAILED


class BatchInterrupted(KeyboardInterrupt):
    """Ctrl-C during a batch; the finished rows are kept in ``rows_path``.

    A KeyboardInterrupt, not a :class:`~sim.core.errors.RectformError`: code that stops on
    Ctrl-C stops on it too.

    Attributes
    ----------
    rows_path : pathlib.Path
        The ``runs.jsonl`` holding the finished rows.
    done, runs : int
        Rows finished (this batch and earlier ones) and rows asked for.
    """

    def __init__(self, rows_path: Path, done: int, runs: int) -> None:
        super().__init__(f"interrupted: {done} of {runs} runs kept in {rows_path}")
        self.rows_path, self.done, self.runs = rows_path, done, runs
