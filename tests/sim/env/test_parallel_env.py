"""sim.env's ParallelEnv: PettingZoo's own checks on three scenarios, the spaces, the
actuator limit, the disturbances, terminations and the errors a user meets."""

from __future__ import annotations

import dataclasses
import functools
import importlib
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from gymnasium.utils.env_checker import data_equivalence
from pettingzoo.test import parallel_api_test, parallel_seed_test

from sim.env import parallel_env
from sim.scenario import load
from sim.scenario import loads as load_text

ROOT = Path(__file__).resolve().parents[3]
SWAP = ROOT / "scenarios" / "theorem1_swap.yaml"
OBSTACLES = ROOT / "scenarios" / "theorem1_obstacles.yaml"
LOSS = ROOT / "scenarios" / "robustness" / "swap_message_loss.yaml"
SATURATED = ROOT / "scenarios" / "robustness" / "swap_saturated.yaml"
THREE = [SWAP, OBSTACLES, LOSS]

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")  # short runs settle late


@pytest.mark.parametrize("path", THREE, ids=lambda p: p.stem)
def test_pettingzoo_api(path):
    env = parallel_env(path, duration=0.2)
    parallel_api_test(env, num_cycles=30)
    assert env.agents == []  # truncated at the duration, after 20 steps of each reset


@pytest.mark.parametrize("path", THREE, ids=lambda p: p.stem)
def test_pettingzoo_seed(path):
    parallel_seed_test(functools.partial(parallel_env, path, duration=0.1), num_cycles=20)


def _episode(seed: int) -> list:
    """Everything swap_message_loss's environment returns under seeded random actions."""
    env = parallel_env(LOSS, duration=0.3)
    out = [env.reset(seed=seed)]
    for i, a in enumerate(env.agents):
        env.action_space(a).seed(i)
    while env.agents:
        out.append(env.step({a: env.action_space(a).sample() for a in env.agents}))
    return out


def test_the_same_seed_gives_the_same_bits():
    # parallel_seed_test compares with np.allclose (1e-5): this is the exact check
    assert data_equivalence(_episode(3), _episode(3), exact=True)
    assert not data_equivalence(_episode(3), _episode(4), exact=True)  # another draw


def test_observations_lie_in_their_spaces_and_spaces_are_cached():
    env = parallel_env(OBSTACLES, duration=0.05)
    obs, _ = env.reset()
    for agent, x in obs.items():
        space = env.observation_space(agent)
        assert space is env.observation_space(agent)
        assert space.contains(x), agent
        assert all(v.dtype == np.float64 for v in x.values())
    spaces = {id(env.observation_space(a)) for a in env.possible_agents}
    assert len(spaces) == len(env.possible_agents)  # one per agent: seeding one leaves the rest
    assert env.state().shape == (len(env.possible_agents), 5)


def test_an_agent_sees_only_its_rows():
    env = parallel_env(SWAP, duration=0.05, max_neighbors=5)
    obs, _ = env.reset()
    o = env.observation
    s = env.setup
    for i, name in enumerate(s.names):
        x = obs[name]
        assert np.array_equal(x["velocity"], [o.v[i].real, o.v[i].imag])
        own = s.law.sensing[:, 0] == i
        rel = x["sensed"][x["sensed_mask"] > 0]
        assert np.array_equal(rel[:, 0] + 1j * rel[:, 1], o.sensed[own])
        # every other agent within the sensing radius, nearest first
        inside = (o.near.sd < o.radius) & ((o.near.i == i) | (o.near.j == i))
        sd = x["near"][x["near_mask"] > 0, 0]
        assert np.array_equal(sd, np.sort(o.near.sd[inside]))


def test_an_agent_sees_the_obstacles_within_its_radius(post_beside_a0):
    env = parallel_env(post_beside_a0, duration=0.05)
    obs, _ = env.reset()
    o = env.observation
    rows = obs["a0"]["obstacles"][obs["a0"]["obstacles_mask"] > 0]
    mine = (o.near.oi == 0) & (o.near.osd < o.radius)
    assert len(rows) == 1 and rows[0, 0] == pytest.approx(0.25, abs=1e-9)
    assert np.array_equal(rows[:, 1] + 1j * rows[:, 2], o.near.on[mine])
    for i, a in enumerate(env.agents):  # each agent its own rows, none of the others'
        seen = np.count_nonzero((o.near.oi == i) & (o.near.osd < o.radius))
        assert obs[a]["obstacles_mask"].sum() == seen


def test_the_actuators_limit_bounds_the_actions_and_counts_saturation():
    env = parallel_env(SATURATED, duration=0.05)
    env.reset()
    space = env.action_space("a0")
    assert np.array_equal(space.high, [0.3, 0.3]) and np.array_equal(space.low, [-0.3, -0.3])
    _, _, _, _, infos = env.step(dict.fromkeys(env.agents, np.array([0.3, 0.3])))
    assert infos["a0"]["events"]["saturated"] == 6.0  # |u| = 0.42 > 0.3 for every agent
    _, _, _, _, infos = env.step(dict.fromkeys(env.agents, np.array([0.1, 0.0])))
    assert infos["a0"]["events"]["saturated"] == 0.0
    # u_max given to a scenario without a limit: the same stage clips and counts
    env = parallel_env(SWAP, duration=0.05, u_max=0.3)
    env.reset()
    _, _, _, _, infos = env.step(dict.fromkeys(env.agents, np.array([0.3, 0.3])))
    assert infos["a0"]["events"]["saturated"] == 6.0
    assert env.simulation.result().summary["disturbances"]["actuation"]["saturated"][
        "agent_steps"] == 6
    unbounded = parallel_env(SWAP, duration=0.05).action_space("a0")
    assert np.all(np.isinf(unbounded.high))


def test_disturbances_reach_the_observation():
    lossy = parallel_env(LOSS, duration=0.3)
    obs, _ = lossy.reset()
    clean = parallel_env(SWAP, duration=0.3)
    clean.reset()
    lost = 0.0
    while lossy.agents:
        actions = dict.fromkeys(lossy.agents, np.zeros(2))
        obs, _, _, _, infos = lossy.step(actions)
        clean_obs, *_ = clean.step(actions)
        lost += infos["a0"]["events"].get("messages_lost", 0.0)
    assert lost > 0
    # the same start and commands: the messages 0.1 s late differ from the instant ones
    assert not np.array_equal(obs["a0"]["inbox"], clean_obs["a0"]["inbox"])


def _charge(env, speed):
    """a0 accelerates at ``speed`` towards a1; the others hold still."""
    p = env.state()[:, 0] + 1j * env.state()[:, 1]
    d = (p[1] - p[0]) / abs(p[1] - p[0])
    return {a: (np.array([d.real, d.imag]) * speed if a == "a0" else np.zeros(2))
            for a in env.agents}


def test_a_contact_terminates_every_agent():
    env = parallel_env(SWAP, duration=1.5)
    env.reset()
    while env.agents:
        _, rewards, terms, truncs, infos = env.step(_charge(env, 40.0))
    assert all(terms.values()) and not any(truncs.values())
    assert infos["a0"]["contacts"] == 1 and infos["a1"]["contacts"] == 1
    assert infos["a2"]["contacts"] == 0
    assert rewards["a0"] < rewards["a2"] - 9  # the default contact penalty, 10
    assert env.simulation.result().summary["status"] == "stopped"


def test_own_contact_terminates_its_agents_who_then_stay_at_rest():
    env = parallel_env(SWAP, duration=1.5, terminate_on="own_contact")
    env.reset()
    while "a0" in env.agents:
        _, _, terms, _, _ = env.step(_charge(env, 40.0))
    assert terms["a0"] and terms["a1"] and not terms["a2"]
    assert env.agents == ["a2", "a3", "a4", "a5"]
    for _ in range(5):
        _, _, _, _, infos = env.step(dict.fromkeys(env.agents, np.zeros(2)))
    speed = np.hypot(env.state()[:2, 3], env.state()[:2, 4])
    assert np.all(speed < 1e-9)  # braked in one step, held there
    assert "a0" not in infos  # a terminated agent is given nothing more


def test_a_reward_of_your_own():
    env = parallel_env(SWAP, duration=0.05, reward=lambda tr: -np.abs(tr.v))
    env.reset()
    _, rewards, *_ = env.step(dict.fromkeys(env.agents, np.ones(2)))
    vx, vy = env.state()[3, 3:]
    assert rewards["a3"] == pytest.approx(-np.hypot(vx, vy), rel=1e-15)
    bad = parallel_env(SWAP, duration=0.05, reward=lambda tr: 0.0)
    bad.reset()
    with pytest.raises(ValueError, match=r"reward returned shape \(\); allowed: \(6,\)"):
        bad.step(dict.fromkeys(bad.agents, np.zeros(2)))


def test_bad_input_names_what_is_allowed():
    with pytest.raises(ValueError, match="terminate_on = 'sometimes'; allowed: any_contact"):
        parallel_env(SWAP, terminate_on="sometimes")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="max_neighbors = 0; allowed: an integer >= 1"):
        parallel_env(SWAP, max_neighbors=0)
    with pytest.raises(ValueError, match=r"u_max = -1.0; allowed: an acceleration > 0"):
        parallel_env(SWAP, u_max=-1.0)
    with pytest.raises(ValueError, match=r"disturbances\.actuation\.max_accel is 0\.3"):
        parallel_env(SATURATED, u_max=1.0)
    env = parallel_env(SWAP, duration=0.05)
    env.reset()
    with pytest.raises(ValueError, match="no action for live agent 'a5'"):
        env.step({a: np.zeros(2) for a in env.agents[:-1]})
    with pytest.raises(ValueError, match="the action of 'a0' is"):
        env.step({**dict.fromkeys(env.agents, np.zeros(2)), "a0": np.array([np.nan, 0.0])})
    for action in ("x", [1.0, "y"], {"ax": 1.0}, "z" * 10_000):  # not numbers: named, short
        with pytest.raises(ValueError, match=r"the action of 'a0' is .{1,80}; allowed: 2 "
                                             r"finite floats \(ax, ay\) in m/s\^2$"):
            env.step({**dict.fromkeys(env.agents, np.zeros(2)), "a0": action})
    for duration in ("3", True, -1.0, float("inf")):
        with pytest.raises(ValueError, match=r"duration = .*; allowed: a time > 0 \(s\)"):
            parallel_env(SWAP, duration=duration)  # type: ignore[arg-type]
    with pytest.raises(KeyError, match="no agent 'b0'; allowed: a0, a1"):
        env.action_space("b0")


def test_truncation_at_the_duration_completes_the_run():
    setup = dataclasses.replace(load(SWAP).build(), duration=0.05)
    env = parallel_env(setup)
    env.reset()
    steps = 0
    while env.agents:
        _, _, terms, truncs, _ = env.step(dict.fromkeys(env.agents, np.zeros(2)))
        steps += 1
    assert steps == 5 and all(truncs.values()) and not any(terms.values())
    assert env.simulation.result().summary["status"] == "completed"
    with pytest.raises(RuntimeError, match="the episode is over; call reset"):
        env.step({})


def test_render_draws_an_rgb_frame():
    env = parallel_env(SWAP, duration=0.05, render_mode="rgb_array")
    env.reset()
    frame = env.render()
    w, h = env.setup.video.size
    assert frame is not None and frame.shape == (h, w, 3) and frame.dtype == np.uint8
    assert frame.std() > 0  # something is drawn
    env.close()


def test_without_pettingzoo_the_import_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pettingzoo", None)  # import pettingzoo now fails
    for name in [m for m in sys.modules if m == "sim.env" or m.startswith("sim.env.")]:
        monkeypatch.delitem(sys.modules, name)
    with pytest.raises(ImportError, match=r"optional extra 'env'.*rectform\[env\]"):
        importlib.import_module("sim.env")


def _unicycle_swap():
    import yaml
    doc = yaml.safe_load(SWAP.read_text())
    doc["dynamics"] = {"model": "unicycle", "projection": 0.15, "wheel_radius": 0.05,
                       "wheel_base": 0.3, "max_wheel_speed": 40.0}
    doc.pop("expect", None)
    return load_text(yaml.safe_dump(doc))


def test_the_action_is_the_command_the_dynamics_model_accepts(monkeypatch):
    from controllers.dynamics import Model
    from sim.env import actions

    env = parallel_env(_unicycle_swap(), duration=0.2)
    parallel_api_test(env, num_cycles=30)  # the projected point's acceleration, a Box (2,)
    env.reset(seed=0)
    assert env.action_space(env.possible_agents[0]).shape == (2,)
    # negative control: a model whose command has no space here is refused naming both
    with pytest.raises(ValueError, match=r"takes wheel_speeds.*one of acceleration"):
        actions.command_for(Model("tank", ("wheel_speeds",), False), None)


def test_a_unicycle_fleet_takes_velocity_targets_and_observes_its_angular_rates():
    env = parallel_env(_unicycle_swap(), duration=1.0, command="velocity")
    observations, _ = env.reset(seed=0)
    agent = env.possible_agents[0]
    assert env.action_space(agent).shape == (2,) and env.command.kind == "velocity"
    assert observations[agent]["angular_rate"].shape == (1,)
    while env.agents:  # straight ahead at 0.3 m/s, turning at 0.5 rad/s
        observations, *_ = env.step({a: np.array([0.3, 0.5]) for a in env.agents})
    state = env.state()  # rows (x, y, phi, vx, vy) at the end: ten time constants of the lag
    forward = ((state[:, 3] + 1j * state[:, 4]) * np.exp(-1j * state[:, 2])).real
    np.testing.assert_allclose(forward, 0.3, rtol=1e-3)
    for o in observations.values():
        assert abs(o["angular_rate"][0] - 0.5) < 1e-3
    # negative controls: the double integrator takes no velocity targets, and an
    # acceleration limit does not bound them
    with pytest.raises(ValueError, match=r"command = 'velocity'; allowed for dynamics model "
                       r"double_integrator: acceleration"):
        parallel_env(SWAP, duration=0.2, command="velocity")
    with pytest.raises(ValueError, match=r"u_max = 1.0 with velocity commands"):
        parallel_env(_unicycle_swap(), duration=0.2, command="velocity", u_max=1.0)
