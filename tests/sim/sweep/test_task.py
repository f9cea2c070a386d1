"""sim/batch/task.py: a worker process parses a sweep's scenario text once for all its runs."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from sim.batch import task as sweep_task
from sim.scenario import Scenario, load
from sim.sweep import run_seed, run_task

Rows = list[dict[str, Any]]


def test_runs_share_one_parse_of_their_text(small: Path, sequential: Rows,
                                            no_wall: Callable[..., Rows],
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    parsed: list[str] = []
    real = sweep_task.loads

    def counting(text: str, source: str) -> Scenario:
        parsed.append(source)
        return real(text, source)

    monkeypatch.setattr(sweep_task, "loads", counting)
    sweep_task._scenario.cache_clear()
    text, base = small.read_text(encoding="utf-8"), load(small).seed
    rows = [run_task(text, str(small), k, run_seed(base, k)) for k in range(2)]
    assert no_wall(rows) == no_wall(sequential[:2]) and parsed == [str(small)]
    # a text that does not validate is not remembered: every run reports it
    bad = [run_task("agents: 3\n", "<bad>", k, run_seed(base, k)) for k in range(2)]
    assert [r["status"] for r in bad] == ["invalid", "invalid"]
    assert parsed == [str(small), "<bad>", "<bad>"]
    sweep_task._scenario.cache_clear()
