"""What a sweep can end with: its exit codes and exceptions."""

from __future__ import annotations

from pathlib import Path

__all__ = ["EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_INVALID", "EXIT_OK", "SweepAborted",
           "SweepError", "SweepInterrupted"]

#: Exit codes of ``rectform sweep``: every run passed, some run failed, invalid input
#: (nothing was run), interrupted (finished rows are kept; rerun to resume).
EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130


class SweepError(ValueError):
    """Invalid sweep input (options, scenario, output folder); nothing was run."""


class SweepAborted(RuntimeError):
    """The execution backend failed (e.g. the Dask scheduler went away); rows are kept."""


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep; the finished rows are kept in ``rows_path``.

    Attributes
    ----------
    rows_path : pathlib.Path
        The ``runs.jsonl`` holding the finished rows.
    done, runs : int
        Rows finished (this sweep and earlier ones) and rows asked for.
    """

    def __init__(self, rows_path: Path, done: int, runs: int) -> None:
        super().__init__(f"interrupted: {done} of {runs} runs kept in {rows_path}")
        self.rows_path, self.done, self.runs = rows_path, done, runs
