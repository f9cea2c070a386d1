"""The shipped scenarios as tests (the rectform pytest plugin collects each file): every one
is a full run, so every one is marked ``slow``; ``make check-media`` runs them against the
records of the committed media (``--rectform-records videos``)."""

from __future__ import annotations

from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if item.path.is_relative_to(HERE):
            item.add_marker(pytest.mark.slow)
