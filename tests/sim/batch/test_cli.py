"""sim/batch/cli.py: every batch command ends through run_command, one message and one exit
code per outcome; sim/core imports nothing of the rest of sim."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from sim.batch.cli import run_command
from sim.batch.errors import BatchAborted, BatchError, BatchInterrupted
from sim.compare.errors import CompareError
from sim.core.errors import ExitCode, RectformError
from sim.robustness.grid import RobustnessError


def _raises(exc: BaseException) -> Callable[[], int]:
    def body() -> int:
        raise exc
    return body


@pytest.mark.parametrize(("exc", "code", "message"), [
    (BatchError("--runs: got 0"), ExitCode.INVALID, "error: --runs: got 0"),
    (CompareError("--camera: got 'x'"), ExitCode.INVALID, "error: --camera: got 'x'"),
    (RobustnessError("--vary: bad"), ExitCode.INVALID, "error: --vary: bad"),
    (BatchAborted("the Dask cluster lost run 3"), ExitCode.FAILED,
     "error: the Dask cluster lost run 3; the finished runs are kept, rerun the same "
     "command to resume"),
    (BatchInterrupted(Path("out/runs.jsonl"), 2, 5), ExitCode.INTERRUPTED,
     "interrupted: 2 of 5 runs kept in out/runs.jsonl; rerun the same command to resume"),
    (KeyboardInterrupt(), ExitCode.INTERRUPTED, "interrupted before any run"),
])
def test_each_outcome_has_its_message_and_code(exc: BaseException, code: ExitCode,
                                               message: str) -> None:
    said: list[str] = []
    assert run_command(_raises(exc), interrupted="interrupted before any run",
                       log=said.append) == code
    assert said == [message]


def test_a_body_that_returns_gives_its_code_and_a_bug_is_not_swallowed() -> None:
    said: list[str] = []
    assert run_command(lambda: ExitCode.FAILED, interrupted="", log=said.append) == 1
    assert said == []
    with pytest.raises(ZeroDivisionError):  # not an error a user can act on: a traceback
        run_command(_raises(ZeroDivisionError("bug")), interrupted="", log=said.append)
    aborted: list[str] = []
    run_command(_raises(BatchAborted("gone")), interrupted="", resumable=False,
                log=aborted.append)
    assert aborted == ["error: gone"]


def test_the_exit_codes_are_the_documented_ones() -> None:
    assert [int(c) for c in ExitCode] == [0, 1, 2, 130]
    assert issubclass(BatchError, ValueError) and issubclass(BatchError, RectformError)
    assert BatchAborted.exit_code == ExitCode.FAILED
