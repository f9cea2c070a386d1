"""The paper's law as a policy of the environment: centralized it reproduces ``rectform
run`` bit for bit; per agent, from each agent's observation alone, to 1e-9."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

import sim
from sim.env import ControllerPolicy, LocalPaperPolicy, parallel_env
from sim.scenario import load

ROOT = Path(__file__).resolve().parents[3]
SWAP = ROOT / "scenarios" / "theorem1_swap.yaml"
LOSS = ROOT / "scenarios" / "robustness" / "swap_message_loss.yaml"
CONNECTIVITY = ROOT / "scenarios" / "theorem2_connectivity.yaml"

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")  # short runs settle late

#: The arrays of trajectory.npz that depend on wall time: none; all are compared.
_STATE = ("p", "phi", "v", "u", "p_tilde", "v_tilde")


def _short(path: Path, duration: float):
    return dataclasses.replace(load(path).build(), duration=duration)


def _drive(env, policy_of, local: bool) -> dict[str, np.ndarray]:
    obs, _ = env.reset()
    policy = policy_of(env)
    while env.agents:
        actions = policy(obs) if local else policy(env.observation, env.agents)
        obs, *_ = env.step(actions)
    return env.simulation.trajectory()


@pytest.mark.parametrize("path", [SWAP, LOSS], ids=lambda p: p.stem)
def test_the_centralized_law_reproduces_rectform_run_bit_for_bit(path):
    setup = _short(path, 0.4)
    ref = sim.run(setup)
    env = parallel_env(setup)
    got = _drive(env, ControllerPolicy, local=False)
    assert set(got) == set(ref.trajectory)
    for key, x in ref.trajectory.items():
        assert np.array_equal(got[key], x, equal_nan=x.dtype.kind in "fc"), key
    summary = env.simulation.result().summary
    assert summary["controller"]["counts"] == ref.summary["controller"]["counts"]

    # negative control: commands one ulp off are another trajectory
    def ulp_off(env):
        policy = ControllerPolicy(env)
        return lambda obs, agents: {a: np.nextafter(x, np.inf)
                                    for a, x in policy(obs, agents).items()}

    other = _drive(parallel_env(setup), ulp_off, local=False)
    assert not np.array_equal(other["u"], ref.trajectory["u"])


def _acted(setup) -> set[str]:
    """The safety terms of the paper's law that acted in a run of ``setup``."""
    run, out = sim.Simulation(setup), set()
    while not run.done:
        d = run.step().report.detail
        out |= {name for name in ("avoid_active", "maint_active") if getattr(d, name).any()}
    return out


@pytest.mark.parametrize(("path", "duration", "term"), [
    (SWAP, 1.5, "avoid_active"), (CONNECTIVITY, 0.3, "maint_active"),
    ("post", 0.3, "avoid_active")], ids=["swap", "links", "obstacle"])
def test_the_per_agent_law_matches_rectform_run(path, duration, term, post_beside_a0):
    setup = _short(post_beside_a0 if path == "post" else path, duration)
    assert term in _acted(setup)  # the avoidance (eq. 5) or maintenance (eq. 7) term acts
    ref = sim.run(setup).trajectory
    env = parallel_env(setup, max_neighbors=setup.n - 1)
    got = _drive(env, LocalPaperPolicy, local=True)
    for key in _STATE:
        assert np.max(np.abs(got[key] - ref[key])) <= 1e-9, key

    # negative control: agents whose carried v~ starts 0.1 m/s off drift away
    def forgetful(env):
        policy = LocalPaperPolicy(env)
        policy.v_tilde += 0.1
        return policy

    off = _drive(parallel_env(setup, max_neighbors=setup.n - 1), forgetful, local=True)
    assert np.max(np.abs(off["p"] - ref["p"])) > 1e-4


def test_the_per_agent_law_refuses_what_it_cannot_compute():
    setup = _short(ROOT / "scenarios" / "leader_follower.yaml", 0.05)
    env = parallel_env(setup)
    env.reset()
    with pytest.raises(ValueError, match="has leaders; allowed: a leaderless formation"):
        LocalPaperPolicy(env)
