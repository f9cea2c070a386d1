"""What the scenario tests share: the texts of three data files and small YAML editors."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from sim.scenario import ScenarioError, ScenarioWarning, Setup, loads

DATA = Path(__file__).resolve().parents[2] / "data"
#: The arrays of a Setup that must match bit for bit between two builds.
ARRAYS = ("p0", "phi0", "v0", "lengths", "widths", "masses", "colours", "links", "p_tilde0",
          "v_tilde0")


class Kit:
    """tests/data's hexagon, leaders and randomized scenarios, and helpers to edit them."""

    DATA = DATA
    HEX = (DATA / "hexagon.yaml").read_text()
    LEAD = (DATA / "leaders.yaml").read_text()
    RAND = (DATA / "randomized.yaml").read_text()

    @staticmethod
    def line_of(text: str, needle: str, after: str | None = None) -> int:
        """1-based line of the first line containing ``needle`` (after the line with
        ``after``)."""
        lines = text.splitlines()
        start = 0
        if after is not None:
            start = next(k for k, s in enumerate(lines) if after in s) + 1
        return next(k for k in range(start, len(lines)) if needle in lines[k]) + 1

    @staticmethod
    def edit(text: str, old: str, new: str) -> str:
        assert old in text, old
        return text.replace(old, new, 1)

    @staticmethod
    def mutate(text: str, f: Callable[[Any], Any]) -> str:
        doc = yaml.safe_load(text)
        f(doc)
        return yaml.safe_dump(doc, sort_keys=False)

    @staticmethod
    def build_quiet(text: str, source: str = "bad.yaml", seed: int | None = None) -> Setup:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ScenarioWarning)
            return loads(text, source=source).build(seed)

    @staticmethod
    def error_of(text: str, seed: int | None = None) -> str:
        with pytest.raises(ScenarioError) as info:
            Kit.build_quiet(text, seed=seed)
        return str(info.value)

    @staticmethod
    def fingerprint(setup: Setup) -> dict[str, bytes]:
        out = {name: getattr(setup, name).tobytes() for name in ARRAYS}
        out["s"] = setup.law.s.tobytes()
        out["alpha"] = np.float64(setup.law.alpha).tobytes()
        out["gains"] = repr(setup.gains).encode()
        return out


@pytest.fixture(scope="session")
def kit() -> type[Kit]:
    """The :class:`Kit`: data texts and editors."""
    return Kit
