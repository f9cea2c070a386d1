"""The agents' count is bounded by memory: a run that would not fit is refused before the
agents are allocated, with the estimate in the message."""

from __future__ import annotations

import pytest

import sim.scenario.bodies as bodies
import sim.scenario.memory as memory
from sim.scenario import ScenarioError, loads

SWARM = """
name: swarm
agents: {{generator: grid, count: {n}, cols: 300, spacing: [1.0, 1.0], size: [0.4, 0.2]}}
formation: {{grid: {{cols: 300, spacing: [1.0, 1.0]}}}}
sensing: {{circulant: [1, 2]}}
gains: {{mu3: 5.0, mu4: 1.0, r_a: 0.1, R_a: 0.3, r_m: 4.5, R_m: 6.0}}
timing: {{duration: {duration}, sample_hz: 30.0}}
"""


def test_cap_follows_memory_and_message_has_the_estimate(monkeypatch):
    def never(*args, **kwargs):  # the agents must not be allocated
        raise AssertionError("allocated the agents of a scenario that does not fit")

    monkeypatch.setattr(bodies, "agents", never)
    sc = loads(SWARM.format(n=100_000, duration=100_000.0))  # the schema takes 100,000
    with pytest.raises(ScenarioError) as err:
        sc.build()
    samples = memory.samples(sc.timing)
    need = memory.estimate(100_000, sc.timing)
    assert need == 100_000 * (88 * samples + memory.PER_AGENT_BYTES)
    text = str(err.value)
    assert "agents: got 100000 agents: a run needs about" in text
    assert f"{need / 2**30:.3g} GiB" in text and f"{samples} samples" in text
    assert "allowed: fewer agents, a shorter timing.duration or a lower timing.sample_hz" \
        in text


def test_a_run_that_fits_passes_the_memory_check(monkeypatch):
    sc = loads(SWARM.format(n=100_000, duration=10.0))
    assert memory.estimate(100_000, sc.timing) < memory.memory_budget()
    at = sc.where()
    memory.check(100_000, sc.timing, at)  # no error
    monkeypatch.setattr(memory, "memory_budget", lambda: 2**30)  # a 1 GiB machine
    with pytest.raises(ScenarioError, match="more than this machine's 1 GiB"):
        memory.check(100_000, sc.timing, at)
