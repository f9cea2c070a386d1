"""sim/batch/worker.py: ``rectform worker`` refuses bad input before it becomes ``dask
worker``, and its preload warns in a worker process that is not at the baseline CPU target
(the end-to-end runs are in tests/sim/sweep/test_dask_workers.py)."""

from __future__ import annotations

import logging
import sys

import pytest

from sim.batch import worker
from sim.cli import main
from sim.core.errors import ExitCode

distributed = pytest.importorskip("distributed")


def test_rectform_worker_refuses_bad_input_with_exit_2(capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    assert main(["worker", "foo://host:8786"]) == ExitCode.INVALID
    assert "scheduler: got 'foo://host:8786'" in capsys.readouterr().err
    assert main(["worker", "tcp://127.0.0.1:8786", "--nworkers", "0"]) == ExitCode.INVALID
    assert "--nworkers: got 0" in capsys.readouterr().err
    for address in ("garbage", "tcp://host"):  # dask would take these and fail on its own
        assert main(["worker", address]) == ExitCode.INVALID
        assert (f"scheduler: got {address!r}; allowed: an address such as tcp://host:8786 "
                "(missing port number") in capsys.readouterr().err


def test_the_command_is_dask_worker_with_the_preload() -> None:
    cmd = worker.command("tcp://127.0.0.1:8786", 2, 1)
    assert cmd == [sys.executable, "-m", "distributed.cli.dask_worker", "tcp://127.0.0.1:8786",
                   "--nworkers", "2", "--nthreads", "1", "--preload", "sim.batch.worker"]


def test_the_preload_warns_in_an_unlimited_worker_process_only(
        monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.WARNING, logger="distributed.worker")
    worker.dask_setup(object())  # this process is limited: nothing to say
    assert not caplog.records
    free = {"numba_cpu": "host", "numpy_dispatch": ["X86_V3"], "blas_threads": "default",
            "blas_core": "host", "limited": False}
    monkeypatch.setattr(worker, "state", lambda: free)
    nanny = distributed.Nanny.__new__(distributed.Nanny)  # a nanny runs no task
    worker.dask_setup(nanny)
    assert not caplog.records
    worker.dask_setup(object())
    assert "not held to the baseline CPU target" in caplog.text
