"""Fixtures of the CI tests."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import junitparser
import pytest


def _counts_add_up(path: Path) -> list[str]:
    """Where the JUnit file at ``path`` says other counts than a reader finds: junitparser
    recounts the results of each testcase, as a CI page does; a testcase with more than
    one result is counted twice there."""
    xml = junitparser.JUnitXml.fromfile(str(path))
    said = [(s.name, s.tests, s.failures, s.errors, s.skipped) for s in xml]
    total = (xml.tests, xml.failures, xml.errors)
    out = [f"testcase {c.name} has {len(c.result)} results" for s in xml for c in s
           if len(c.result) > 1]
    xml.update_statistics()
    out += [f"testsuite {a[0]} says {a[1:]}, holds {b[1:]}"
            for a, b in zip(said, [(s.name, s.tests, s.failures, s.errors, s.skipped)
                                   for s in xml], strict=True) if a != b]
    if total != (xml.tests, xml.failures, xml.errors):
        out.append(f"testsuites says {total}, holds {(xml.tests, xml.failures, xml.errors)}")
    return out


@pytest.fixture(scope="session")
def counts_add_up() -> Callable[[Path], list[str]]:
    """Where a JUnit file says other counts than a reader finds (empty: none)."""
    return _counts_add_up
