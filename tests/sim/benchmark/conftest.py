"""One small benchmark the tests of this folder share: paper and nominal on the cell
swap / ideal / double_integrator at seed 0 (two episodes)."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.cli import main

CELL = ["--families", "swap", "--tiers", "ideal", "--robots", "double_integrator",
        "--seeds", "0", "--no-progress", "--workers", "1"]


@pytest.fixture(scope="session")
def cell() -> list[str]:
    """The options selecting that cell (and one local worker, no progress bar)."""
    return list(CELL)


@pytest.fixture(scope="session")
def board(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder of that benchmark (leaderboard, rows, JUnit); tests copy it to edit it."""
    out = tmp_path_factory.mktemp("bench")
    code = main(["benchmark", "--controllers", "paper,nominal", *CELL, "--out", str(out),
                 "--junit", str(out / "junit.xml")])
    assert code in (0, 1)
    return out
