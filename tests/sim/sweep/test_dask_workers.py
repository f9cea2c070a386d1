"""A sweep on a Dask cluster of worker processes gives the local pool's rows bit for bit when
its workers are started with ``rectform worker``; a plain ``dask worker`` (which imports
numpy before rectform can hold its CPU target) is flagged in the rows, the table, sweep.json
and a warning.

The scheduler and the workers are separate processes on the loopback address, started from
an environment without the CPU-target variables, as a user's shell is.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from controllers.determinism import VARIABLES
from sim.sweep import sweep

distributed = pytest.importorskip("distributed")

RUNS = 3
#: The variables controllers/determinism.py sets; a user's shell has none of them.
_TARGET_VARS = VARIABLES


def _env(root: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in _TARGET_VARS}
    env["PYTHONPATH"] = os.pathsep.join([str(root), env.get("PYTHONPATH", "")])
    return env


def _start(cmd: list[str], root: Path, log: Path) -> subprocess.Popen[bytes]:
    with log.open("wb") as f:  # its own session: stopped with every process it starts
        return subprocess.Popen(cmd, cwd=root, env=_env(root), stdout=f,
                                stderr=subprocess.STDOUT, start_new_session=True)


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def _workers(address: str) -> int:
    with distributed.Client(address, timeout="20s") as client:
        return len(client.scheduler_info()["workers"])


@pytest.fixture(scope="module")
def scheduler(root: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A ``dask scheduler`` on 127.0.0.1 (a free port); its address."""
    tmp = tmp_path_factory.mktemp("scheduler")
    info = tmp / "scheduler.json"
    proc = _start([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host",
                   "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file",
                   str(info)], root, tmp / "scheduler.log")
    try:
        deadline = time.monotonic() + 60
        # The scheduler creates its file before it has written it: wait for the address.
        while not (address := _address(info)):
            assert proc.poll() is None and time.monotonic() < deadline, (
                (tmp / "scheduler.log").read_text())
            time.sleep(0.2)
        yield address
    finally:
        _stop(proc)


def _address(info: Path) -> str:
    """The address in the scheduler's file, or "" while it is missing or half written."""
    try:
        return str(json.loads(info.read_text())["address"])
    except (FileNotFoundError, ValueError, KeyError):
        return ""


@pytest.fixture
def worker(root: Path, scheduler: str,
           tmp_path: Path) -> Iterator[Callable[[list[str]], None]]:
    """``worker(cmd)``: start a worker command with 2 processes of 1 thread and wait until
    both joined the scheduler; stopped (and gone from the scheduler) at the end."""
    procs: list[subprocess.Popen[bytes]] = []

    def start(cmd: list[str]) -> None:
        procs.append(_start([*cmd, scheduler, "--nworkers", "2", "--nthreads", "1"], root,
                            tmp_path / "worker.log"))
        with distributed.Client(scheduler, timeout="20s") as client:
            client.wait_for_workers(2, timeout=120)

    yield start
    for proc in procs:
        _stop(proc)
    deadline = time.monotonic() + 60
    while _workers(scheduler) and time.monotonic() < deadline:
        time.sleep(0.2)


def _no_wall(rows: Any) -> list[dict[str, Any]]:
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


@pytest.fixture(scope="module")
def pool_rows(small: Path, tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    """The runs on the local pool."""
    return _no_wall(sweep(small, RUNS, workers=2, out=tmp_path_factory.mktemp("pool")).rows)


def test_rectform_workers_give_the_pools_rows_bit_for_bit(
        small: Path, scheduler: str, worker: Callable[[list[str]], None], tmp_path: Path,
        pool_rows: list[dict[str, Any]]) -> None:
    worker([sys.executable, "-c", "import sys; from sim.cli import entry; "
            "sys.argv = ['rectform', 'worker', *sys.argv[1:]]; entry()"])
    logs: list[str] = []
    report = sweep(small, RUNS, scheduler=scheduler, out=tmp_path / "dask", log=logs.append)
    assert _no_wall(report.rows) == pool_rows
    assert all(r["determinism"]["limited"] is True for r in report.rows)
    assert report.data["unlimited"] == [] and not any("baseline CPU" in m for m in logs)


def test_a_plain_dask_worker_is_flagged(small: Path, scheduler: str,
                                        worker: Callable[[list[str]], None],
                                        tmp_path: Path) -> None:
    # the negative control: dask worker imports numpy before rectform sets its target
    worker([sys.executable, "-m", "distributed.cli.dask_worker"])
    logs: list[str] = []
    report = sweep(small, RUNS, scheduler=scheduler, out=tmp_path / "dask", log=logs.append)
    if all(r["determinism"]["numpy_dispatch"] == [] for r in report.rows):
        pytest.skip("this CPU has no numpy dispatch target above the baseline")
    assert [r["determinism"]["limited"] for r in report.rows] == [False] * RUNS
    assert report.data["unlimited"] == list(range(RUNS))
    saved = json.loads((tmp_path / "dask" / "sweep.json").read_text())
    assert saved["unlimited"] == list(range(RUNS))
    assert any(f"{RUNS} of {RUNS} runs ran in a process not held to the baseline CPU target"
               in m for m in logs)
    assert "rectform worker SCHEDULER" in report.table()
