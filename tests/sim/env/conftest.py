"""Scenarios the environment's tests share."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.scenario import load

SWAP = Path(__file__).resolve().parents[3] / "scenarios" / "theorem1_swap.yaml"


@pytest.fixture
def post_beside_a0(tmp_path: Path) -> Path:
    """theorem1_swap with a post 0.25 m ahead of agent a0 (within its sensing radius)."""
    p0 = load(SWAP).build().p0[0]
    path = tmp_path / "post.yaml"
    path.write_text(SWAP.read_text() + "obstacles:\n"
                    f"  - {{centre: [{p0.real + 0.75}, {p0.imag}], size: [0.4, 0.4], "
                    "name: post}\n")
    return path
