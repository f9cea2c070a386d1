"""Fixtures of the sweep tests: the scenarios, one pooled sweep and the same runs done one
after the other (both computed once per session), and helpers to compare rows.

The sweeps use tests/data/sweep_small.yaml (10 agents, 2 s): well under a second per run.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import pytest

from sim.pipeline.runner import run
from sim.scenario import load
from sim.sweep import SweepReport, row_from_summary, run_seed, sweep

#: Runs of the pooled sweep.
RUNS = 16

Rows = list[dict[str, Any]]


@pytest.fixture(scope="session")
def small(data_dir: Path) -> Path:
    """tests/data/sweep_small.yaml: ten boxes on a ring, 2 s, positions, velocities and
    headings randomized."""
    return data_dir / "sweep_small.yaml"


@pytest.fixture(scope="session")
def overlap(data_dir: Path) -> Path:
    """tests/data/sweep_overlap.yaml: a randomize block whose every draw overlaps."""
    return data_dir / "sweep_overlap.yaml"


@pytest.fixture(scope="session")
def rectform() -> Path:
    """The installed ``rectform`` command."""
    return Path(sys.executable).parent / "rectform"


@pytest.fixture(scope="session")
def sweep_runs() -> int:
    """Runs of the ``pooled`` sweep."""
    return RUNS


@pytest.fixture(scope="session")
def pooled(tmp_path_factory: pytest.TempPathFactory, small: Path) -> SweepReport:
    """16 runs on a local pool of 2 processes."""
    return sweep(small, RUNS, workers=2, out=tmp_path_factory.mktemp("pool"))


@pytest.fixture(scope="session")
def sequential(small: Path) -> Rows:
    """The same 16 runs, one after the other with sim.pipeline.runner.run(path, seed=S)."""
    base = load(small).seed
    rows = []
    for k in range(RUNS):
        seed = run_seed(base, k)
        rows.append(row_from_summary(k, seed, run(small, seed=seed).summary))
    return rows


def _no_wall(rows: Iterable[dict[str, Any]]) -> Rows:
    return [{k: v for k, v in r.items() if k != "wall_time"} for r in rows]


def _file_rows(out: Path) -> Rows:
    lines = (out / "runs.jsonl").read_text().splitlines()
    return [json.loads(line) for line in lines]


@pytest.fixture(scope="session")
def no_wall() -> Callable[[Iterable[dict[str, Any]]], Rows]:
    """Rows without their wall time (the one field that differs between identical runs)."""
    return _no_wall


@pytest.fixture(scope="session")
def file_rows() -> Callable[[Path], Rows]:
    """The rows of ``out/runs.jsonl``, in file order."""
    return _file_rows


FAULTY_JOB = """
import os

from sim.batch.task import guarded_row, work

FAULTS = {faults!r}


def job(task):
    \"\"\"A sweep worker's job that injects FAULTS[task.index]: "exit" kills the worker,
    "raise" raises where the run would.\"\"\"
    fault = FAULTS.get(task.index)
    if fault == "exit":
        os._exit(70)
    if fault == "raise":
        def fail():
            raise RuntimeError(f"injected fault in run {{task.index}}")
        return guarded_row(task.index, task.seed, fail)
    return work(task)
"""


@pytest.fixture
def inject(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Callable[[dict[int, str]], None]:
    """``inject({index: "raise" | "exit"})``: the next local sweeps run their tasks through a
    job that fails those runs (a module in a temporary folder on sys.path, which the pool's
    worker processes inherit)."""
    from sim.batch import backends
    from sim.sweep import api

    def use(faults: dict[int, str]) -> None:
        name = f"faulty_job_{len(faults)}_{abs(hash(tuple(sorted(faults.items()))))}"
        (tmp_path / f"{name}.py").write_text(FAULTY_JOB.format(faults=faults))
        monkeypatch.syspath_prepend(str(tmp_path))
        module = __import__(name)
        monkeypatch.setattr(api, "make_backend", lambda scheduler, workers, runs:
                            backends.PoolBackend(min(workers or 2, runs), job=module.job))

    return use
