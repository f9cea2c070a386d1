"""docs/env.md's examples run and print what the page says they print."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest

pytest.importorskip("pettingzoo")

ROOT = Path(__file__).resolve().parents[3]
BLOCKS = (ROOT / "docs" / "env.md").read_text().split("```python")[1:]

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")  # short runs settle late


@pytest.mark.parametrize("block", [b.split("```", 1)[0] for b in BLOCKS],
                         ids=["random_policy", "paper_per_agent"])
def test_the_example_runs(block, monkeypatch):
    monkeypatch.chdir(ROOT)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(block, "docs/env.md", "exec"), {})  # the page's own code
    assert out.getvalue() == "completed\n"
