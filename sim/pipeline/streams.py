"""The random streams of the disturbances: one numpy Generator per stage, from the scenario
seed, keyed by the stage's name, so that adding one disturbance leaves the draws of every
other unchanged."""

from __future__ import annotations

import zlib

import numpy as np

__all__ = ["stream"]

#: First word of every disturbance stream's spawn key: apart from the builder's streams
#: (``SeedSequence(seed).spawn(3)``: keys (0,), (1,), (2,)).
_ROOT = zlib.crc32(b"disturbances")


def stream(seed: int, name: str) -> np.random.Generator:
    """The generator of the disturbance ``name`` (e.g. ``"actuation.noise"``)."""
    key = (_ROOT, zlib.crc32(name.encode()))
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))
