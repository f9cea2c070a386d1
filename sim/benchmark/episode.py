"""One episode of a benchmark suite: a cell (family x tier x robot) at one seed."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

__all__ = ["Episode", "Split"]

#: Where an episode's seed comes from: the published dev seeds, the derived test seeds,
#: or any other.
Split = Literal["dev", "test", "custom"]


@dataclass(frozen=True)
class Episode:
    """One validated episode: a cell at one seed, and how it is judged.

    ``document`` is a full scenario document (what ``rectform run`` accepts, with its
    ``expect:`` and ``timing:``); ``tolerance`` the formation error that counts as formed;
    ``time_limit`` (s) the run's duration; ``judge_after`` (s) the time before which the
    formation is not judged (corridor: until the formation has passed the gap), None from
    the start; ``healthy`` the agents that count (harsh: all but the faulty one), None for
    all; ``redraws`` how many draws failed validation before this one; ``t_ref`` the
    reference run's settle time (s, :mod:`sim.benchmark.reference`); ``initial_error``
    the formation error at the start.
    """

    suite: str
    version: int
    family: str
    tier: str
    robot: str
    seed: int
    split: Split
    document: dict[str, Any]
    tolerance: float
    time_limit: float
    judge_after: float | None
    healthy: tuple[int, ...] | None
    redraws: int
    episode_id: str
    t_ref: float
    initial_error: float
