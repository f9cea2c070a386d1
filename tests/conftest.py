"""Fixtures shared by the whole suite."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# Scenario files under tests/data are inputs of tests, not tests (the rectform pytest plugin
# would otherwise collect every YAML file with an expect: block).
collect_ignore_glob = ["data/*"]


@pytest.fixture(scope="session")
def root() -> Path:
    """The repository's top folder."""
    return ROOT


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """tests/data: the scenario files and schemas the tests read."""
    return ROOT / "tests" / "data"
