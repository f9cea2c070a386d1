"""The one way a batch command ends: its errors and Ctrl-C turned into a message on stderr
and an :class:`~sim.core.errors.ExitCode`."""

from __future__ import annotations

import sys
from collections.abc import Callable

from sim.batch.errors import BatchAborted, BatchInterrupted
from sim.core.errors import ExitCode, RectformError

__all__ = ["run_command", "stderr"]


def stderr(msg: str) -> None:
    """Print one line on stderr at once (the progress bar and the table are on stdout)."""
    print(msg, file=sys.stderr, flush=True)


def run_command(body: Callable[[], int], *, interrupted: str, resumable: bool = True,
                log: Callable[[str], None] = stderr) -> int:
    """``body()``, or the exit code of what stopped it.

    Parameters
    ----------
    body : callable
        The command: plans, runs, prints its table and returns its exit code.
    interrupted : str
        What to say on a Ctrl-C that came before any row was kept.
    resumable : bool
        Whether the command's rows are kept for a rerun (said when the backend fails).
    log : callable
        Receives the message (default: stderr).

    Returns
    -------
    int
        ``body()``'s code; :attr:`ExitCode.INTERRUPTED` on Ctrl-C; a
        :class:`~sim.core.errors.RectformError`'s own ``exit_code`` (invalid input: 2, a
        lost backend: 1).
    """
    try:
        return int(body())
    except BatchInterrupted as exc:
        log(f"{exc}; rerun the same command to resume")
        return ExitCode.INTERRUPTED
    except KeyboardInterrupt:
        log(interrupted)
        return ExitCode.INTERRUPTED
    except BatchAborted as exc:
        kept = "; the finished runs are kept, rerun the same command to resume"
        log(f"error: {exc}{kept if resumable else ''}")
        return exc.exit_code
    except RectformError as exc:
        log(f"error: {exc}")
        return exc.exit_code
