"""What a run of a scenario holds in memory, estimated before anything is allocated.

The agents' count is bounded by memory, not by a fixed cap: :func:`check` refuses a
scenario whose run would not fit in this machine's physical memory, with the estimate in
the message. The estimate is the recorded trajectory, exactly (``p, v, p~, v~, u`` complex
and ``phi`` per agent and sample: 88 bytes), plus a per-agent constant for everything else
a run holds (pymunk's two spaces, the controller's and the audit's arrays, the law and its
sparse factorizations), measured on the 10,000-agent scenario (docs/performance.md).
"""

from __future__ import annotations

import os

from sim.scenario.errors import Where
from sim.scenario.settings import Timing

__all__ = ["PER_AGENT_BYTES", "SAMPLE_BYTES", "check", "estimate", "memory_budget"]

#: Bytes of one recorded sample of one agent: ``phi`` (8) and five complex series (80).
SAMPLE_BYTES = 88
#: Bytes per agent of everything but the trajectory, rounded up from the peak resident
#: memory of the 10,000-agent scenario (docs/performance.md).
PER_AGENT_BYTES = 60_000


def samples(timing: Timing) -> int:
    """Rows of the recorded trajectory, as :class:`sim.pipeline.simulation.Simulation`
    allocates them."""
    steps = max(1, round(timing.duration / timing.dt))
    stride = max(1, round(1.0 / (timing.sample_hz * timing.dt)))
    return steps // stride + 2


def estimate(n: int, timing: Timing) -> int:
    """Bytes a run of ``n`` agents with ``timing`` holds at its peak (module docstring)."""
    return n * (SAMPLE_BYTES * samples(timing) + PER_AGENT_BYTES)


def memory_budget() -> int:
    """This machine's physical memory in bytes."""
    return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def check(n: int, timing: Timing, at: Where) -> None:
    """Refuse, before allocating, a scenario whose run would not fit in memory."""
    need, have = estimate(n, timing), memory_budget()
    if need > have:
        gib = 2.0**30
        raise at.error(("agents",), f"got {n} agents: a run needs about {need / gib:.3g} GiB "
                       f"({n} agents x ({SAMPLE_BYTES} B x {samples(timing)} samples + "
                       f"{PER_AGENT_BYTES // 1000} kB)), more than this machine's "
                       f"{have / gib:.3g} GiB; allowed: fewer agents, a shorter "
                       "timing.duration or a lower timing.sample_hz", "memory")
