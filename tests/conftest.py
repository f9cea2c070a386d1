"""Fixtures shared by the whole suite."""

from __future__ import annotations

import functools
import signal
import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]

# Scenario files under tests/data are inputs of tests, not tests (the rectform pytest plugin
# would otherwise collect every YAML file with an expect: block).
collect_ignore_glob = ["data/*"]


@pytest.fixture
def interruptible() -> Callable[..., subprocess.Popen[str]]:
    """``subprocess.Popen`` for a child that Ctrl-C must reach.

    A test run started in the background (`make test &`) ignores SIGINT and would pass that
    on: Python then installs no KeyboardInterrupt handler and the child runs to its end. A
    handled signal is reset to the default across exec, so the child is started with
    Python's own handler in place.
    """
    def start(*args: Any, **kwargs: Any) -> subprocess.Popen[str]:
        previous = signal.signal(signal.SIGINT, signal.default_int_handler)
        try:
            return subprocess.Popen(*args, **kwargs)
        finally:
            signal.signal(signal.SIGINT, previous)
    return start


@pytest.fixture(scope="session")
def root() -> Path:
    """The repository's top folder."""
    return ROOT


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """tests/data: the scenario files and schemas the tests read."""
    return ROOT / "tests" / "data"


@pytest.fixture(scope="session")
def shipped_scenarios() -> Path:
    """scenarios/: the files whose full runs belong to ``-m slow`` alone."""
    return ROOT / "scenarios"


@functools.cache
def _file_duration(path: Path) -> float:
    from sim.scenario import load
    return load(path).timing.duration


@pytest.fixture(autouse=True)
def _no_full_shipped_run(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch,
                         shipped_scenarios: Path) -> None:
    """Outside ``-m slow`` no test simulates a shipped scenario to its end in this process
    (``pytest -m "not slow"`` stays a unit run of a few minutes): ``Simulation.result`` of
    such a run fails the test. Runs in worker processes are not seen here."""
    if request.node.get_closest_marker("slow") is not None:
        return
    from sim.pipeline.simulation import Simulation
    result = Simulation.result

    def guarded(self: Simulation) -> Any:
        s = self.setup
        if (self.done and s.source is not None
                and Path(s.source).resolve().is_relative_to(shipped_scenarios)
                and s.duration >= _file_duration(Path(s.source).resolve())):
            pytest.fail(f"{s.source} ran in full ({s.duration:g} s) in a test not marked "
                        "slow: shorten it (dataclasses.replace(setup, duration=...)) or mark "
                        "the test @pytest.mark.slow")
        return result(self)

    monkeypatch.setattr(Simulation, "result", guarded)
