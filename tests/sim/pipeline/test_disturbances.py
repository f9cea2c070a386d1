"""The ``disturbances:`` block as stages of the pipeline: each adds its own stage and no
other, draws from its own stream, and the controllers (paper, cbf, a plug-in) see the
noisy, late inputs without knowing of them."""

from __future__ import annotations

import dataclasses
import json
import re
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

from sim.core.info import StepInfo
from sim.pipeline.simulation import Simulation
from sim.scenario import loads

DATA = Path(__file__).resolve().parents[2] / "data"
CORE = ["Physics", "Judge", "Sense", "Communicate", "Control", "Actuate"]
BASE = (DATA / "tiny.yaml").read_text()  # three agents in formation
SWAP = (DATA / "compare_swap.yaml").read_text()  # six agents on the move

RECORDER = '''
import numpy as np
from controllers.paper import NominalController
from controllers.protocol import Controller, Report


class Recorder(Controller):
    """The formation law, keeping every observation it is given."""

    seen = []

    def __init__(self):
        self.law = NominalController()

    def reset(self, task):
        self.law.reset(task)
        Recorder.seen = []

    def broadcast(self):
        return self.law.broadcast()

    def step(self, obs):
        Recorder.seen.append(obs)
        return self.law.step(obs)
'''


def sim(block: str, *, controller: str = "", seconds: float = 1.0, seed: int = 3,
        base: str = BASE) -> Simulation:
    text = re.sub(r"duration: [0-9.]+", f"duration: {seconds}", base)
    text = re.sub(r"\nseed: [0-9]+", f"\nseed: {seed}", text)
    text += controller + "disturbances:\n" + textwrap.indent(textwrap.dedent(block), "  ")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Simulation(loads(text, "disturbed.yaml"))


def run(s: Simulation) -> list[StepInfo]:
    out = []
    while not s.done:
        out.append(s.step())
    return out


@pytest.fixture
def recorder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    (tmp_path / "recording_plugin.py").write_text(RECORDER)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "controller: {kind: python, target: 'recording_plugin:Recorder'}\n"
    sys.modules.pop("recording_plugin", None)


@pytest.mark.parametrize("block, added", [
    ("actuation: {gain_noise: 0.1}", ["GainError"]),
    ("actuation: {noise: 0.1}", ["ActuatorNoise"]),
    ("actuation: {rate_limit: 5.0}", ["RateLimit"]),
    ("actuation: {max_accel: 1.0}", ["Saturation"]),
    ("actuation: {latency: 0.03}", ["ActuationDelay"]),
    ("sensing: {latency: 0.03}", ["SensingDelay"]),
    ("sensing: {noise: 0.01}", ["PoseNoise"]),
    ("sensing: {heading_bias: 0.1}", ["HeadingBias"]),
    ("sensing: {dropout: 0.1}", ["Dropout"]),
    ("comms: {latency: 0.05}", ["MessageNetwork"]),
    ("comms: {loss: 0.1}", ["MessageNetwork"]),
    ("faults: [{agent: 1, at: 0.5, kind: silent}]", ["MessageNetwork", "Faults"]),
    ("faults: [{agent: 1, at: 0.5, kind: coast}]", ["Faults"]),
    ("environment: {wind: [1.0, 0.0]}", ["Wind"]),
    # zero is off: no stage
    ("actuation: {noise: 0.0, max_accel: 0.0, latency: 0.004}\ncomms: {latency: 0.0}", []),
    ("environment: {gust: {std: 0.0, tau: 1.0}}", []),
])
def test_a_disturbance_adds_its_own_stage_and_no_other(block: str, added: list[str]) -> None:
    names = sim(block).pipeline.names()
    assert [x for x in names if x not in CORE] == added
    assert [x for x in names if x in CORE] == CORE


def test_the_stages_run_in_the_stated_order() -> None:
    s = sim("""
        actuation: {max_accel: 2.0, rate_limit: 20.0, noise: 0.05, gain_noise: 0.1, latency: 0.02}
        sensing: {noise: 0.01, heading_noise: 0.01, dropout: 0.05, latency: 0.05, heading_bias: 0.1}
        comms: {latency: 0.1, loss: 0.2}
        faults: [{agent: 2, at: 0.5, kind: halt}]
        environment: {wind: [1.0, 0.0], gust: {std: 0.5, tau: 2.0}}
        """)
    assert s.pipeline.names() == [
        "Physics", "Judge", "SensingDelay", "PoseNoise", "Sense", "HeadingBias", "Dropout",
        "Communicate", "MessageNetwork", "Control", "Actuate", "GainError", "ActuatorNoise",
        "RateLimit", "Saturation", "ActuationDelay", "Faults", "Wind"]
    infos = run(s)
    d = s.result().summary["disturbances"]
    assert d["steps"] == len(infos) == 101
    assert d["comms"]["messages_lost"] > 0 and d["sensing"]["dropouts"] > 0
    assert d["faults"] == [{"agent": 2, "name": "a2", "kind": "halt", "at": 0.5,
                            "struck": 0.5}]
    assert d["surviving"]["agents"] == [0, 1]
    json.dumps(d)  # summary.json can hold it


def test_adding_one_disturbance_leaves_the_others_draws_unchanged() -> None:
    def noise(block: str, seed: int = 3) -> tuple[np.ndarray, list[float]]:
        infos = run(sim(block, seconds=0.3, seed=seed, base=SWAP))
        added = np.array([i.applied - i.u for i in infos])
        return added, [i.events.get("messages_lost", -1) for i in infos]

    alone, _ = noise("actuation: {noise: 0.05}")
    _, lost_alone = noise("comms: {loss: 0.3}")
    both, lost_both = noise("actuation: {noise: 0.05}\ncomms: {loss: 0.3}\n"
                            "sensing: {dropout: 0.2, noise: 0.01}")
    np.testing.assert_allclose(both, alone, rtol=0, atol=1e-12)
    assert lost_both == lost_alone and sum(lost_alone) > 0
    other_seed, _ = noise("actuation: {noise: 0.05}", seed=4)  # negative control
    assert not np.allclose(other_seed, alone)


def test_actuation_saturation_keeps_the_direction() -> None:
    infos = run(sim("actuation: {max_accel: 0.3}", seconds=0.5, base=SWAP))
    u = np.array([i.u for i in infos])
    applied = np.array([i.applied for i in infos])
    assert np.abs(applied).max() <= 0.3 * (1 + 1e-12)
    over = np.abs(u) > 0.3
    assert over.any()
    np.testing.assert_allclose(applied[over] / np.abs(applied[over]),
                               u[over] / np.abs(u[over]), atol=1e-12)
    assert sum(i.events["saturated"] for i in infos) == over.sum()


def test_rate_limit_then_latency() -> None:
    infos = run(sim("actuation: {rate_limit: 4.0, latency: 0.03}", seconds=0.5, base=SWAP))
    applied = np.array([i.applied for i in infos])
    assert np.all(applied[:3] == 0)  # nothing has arrived for 3 steps
    limited = applied[3:]  # the rate-limited actuation, 3 steps late, from rest
    steps = np.abs(np.diff(np.vstack([np.zeros(6), limited]), axis=0))
    assert steps.max() <= 4.0 * 0.01 * (1 + 1e-9)
    assert sum(i.events["rate_limited"] for i in infos) > 0


def test_gain_error_is_one_factor_per_agent() -> None:
    s = sim("actuation: {gain_noise: 0.2}", seconds=0.2, base=SWAP)
    infos = run(s)
    ratio = np.array([i.applied / i.u for i in infos])
    np.testing.assert_allclose(ratio, np.broadcast_to(ratio[0], ratio.shape), rtol=1e-12)
    assert not np.allclose(ratio[0], 1.0)
    assert s.result().summary["disturbances"]["actuation"]["gain"] == pytest.approx(
        ratio[0].real.tolist())


@pytest.mark.parametrize("kind", ["paper", "cbf", "plugin"])
def test_controllers_hear_late_messages(kind: str, recorder: str) -> None:
    controller = recorder if kind == "plugin" else f"controller: {{kind: {kind}}}\n"
    s = sim("comms: {latency: 0.034}", controller=controller, seconds=0.3, base=SWAP)
    infos = run(s)
    senders = s.sensor.channels[:, 1]
    seen = [i.observation for i in infos]
    if kind == "plugin":
        seen = sys.modules["recording_plugin"].Recorder.seen
        assert [o.t for o in seen] == [i.t for i in infos]
    for k, obs in enumerate(seen):
        sent = infos[max(k - 3, 0)].v_tilde[senders]  # step 0's message until one arrives
        np.testing.assert_array_equal(obs.inbox["v_tilde"], sent)
    late = infos[10].observation.inbox["p_tilde"]
    assert not np.array_equal(late, infos[10].p_tilde[senders])  # negative control
    assert max(i.events["message_age"] for i in infos) == pytest.approx(0.03)


@pytest.mark.parametrize("kind", ["cbf", "plugin"])
def test_controllers_see_noisy_and_late_sensing(kind: str, recorder: str) -> None:
    controller = recorder if kind == "plugin" else f"controller: {{kind: {kind}}}\n"
    s = sim("sensing: {latency: 0.02}", controller=controller, seconds=0.3, base=SWAP)
    infos = run(s)
    sens = s.setup.law.sensing
    for k, i in enumerate(infos):
        past = infos[max(k - 2, 0)].p
        np.testing.assert_array_equal(i.observation.sensed, past[sens[:, 1]] - past[sens[:, 0]])
        np.testing.assert_array_equal(i.observation.p, i.p)  # own state exact
    noisy = run(sim("sensing: {noise: 0.01}", controller=controller, seconds=0.1, base=SWAP))
    for i in noisy:
        err = i.observation.sensed - (i.p[sens[:, 1]] - i.p[sens[:, 0]])
        assert 0 < np.abs(err).max() < 0.1
        assert not np.array_equal(i.observation.near.link_d, i.near.link_d)  # records: true


def test_comms_loss_keeps_the_newest_message() -> None:
    s = sim("comms: {latency: [0.0, 0.05], loss: 0.5}", seconds=0.5, base=SWAP)
    infos = run(s)
    senders = s.sensor.channels[:, 1]
    sent = np.array([i.v_tilde[senders] for i in infos])  # (steps, C)
    for k, i in enumerate(infos[1:], start=1):
        got = i.observation.inbox["v_tilde"]
        # what each channel holds was sent at some step <= k, and at most 5 + lost steps ago
        match = sent[: k + 1] == got
        assert match.any(axis=0).all()
    d = s.result().summary["disturbances"]["comms"]
    total = sum(i.events["messages_lost"] for i in infos)
    assert d["messages_lost"] == total > 0.3 * len(senders) * 50
    assert d["max_message_age"] >= 0.05


@pytest.mark.parametrize("kind", ["halt", "coast", "freeze", "silent"])
def test_faults(kind: str) -> None:
    s = sim(f"faults: [{{agent: 0, at: 0.2, kind: {kind}, halt_time: 0.3}}]", seconds=1.0,
            base=SWAP)
    infos = run(s)
    before = [i for i in infos if i.t < 0.2 - 1e-9]
    after = [i for i in infos if i.t >= 0.2 - 1e-9]
    assert not any(i.failed[0] for i in before) and all(i.failed[0] for i in after)
    applied = np.array([i.applied[0] for i in after])
    if kind == "coast":
        assert np.all(applied == 0)
    elif kind == "freeze":
        assert np.all(applied == before[-1].applied[0])
    elif kind == "halt":
        rest = [abs(i.v[0]) for i in after if i.t >= 0.5 + 0.011]
        assert max(rest) < 1e-9 and abs(after[0].v[0]) > 0.01
    else:  # silent: moves on under its law, its messages stop
        np.testing.assert_array_equal(applied, [i.u[0] for i in after])
        from_0 = s.sensor.channels[:, 1] == 0
        held = np.array([i.observation.inbox["p_tilde"][from_0] for i in after])
        assert np.all(held == held[0])
        assert after[-1].events["message_age"] == pytest.approx(0.8, abs=0.011)
    summary = s.result().summary["disturbances"]
    assert summary["faults"][0]["struck"] == pytest.approx(0.2)
    assert summary["surviving"]["agents"] == [1, 2, 3, 4, 5]
    assert summary["surviving"]["final_formation_error"] is not None


def test_wind_pushes_by_heading_and_size() -> None:
    s = sim("environment: {wind: [2.0, 0.0]}", seconds=0.1, base=SWAP)
    s.step()
    push = s._step.push
    assert push is not None and np.all(push.real > 0)
    length, width, phi = s.setup.lengths, s.setup.widths, s.setup.phi0
    rel = 2.0 - s.setup.v0
    a = np.angle(rel) - phi
    side = length * np.abs(np.sin(a)) + width * np.abs(np.cos(a))
    np.testing.assert_allclose(push, 0.6 * side * np.abs(rel) * rel / s.setup.masses)
    assert len(set(np.round(np.abs(push), 9))) > 1  # headings differ: forces differ


def test_the_hud_and_the_video_mark_saturation_lost_messages_and_failures() -> None:
    from sim.video.frames import Frames, scene
    from sim.video.renderer import Renderer

    s = sim("actuation: {max_accel: 0.3}\ncomms: {loss: 0.3}\n"
            "faults: [{agent: 1, at: 0.5, kind: halt}]", seconds=1.0, base=SWAP)
    frames = Frames(s.setup)
    infos = []
    while not s.done:
        infos.append(s.step())
        frames.advance(infos[-1], s.recorder)
    drawn = frames.frames
    last = drawn[-1]
    assert last.hud["failed"] == "a1" and last.failed.tolist() == [False, True] + [False] * 4
    assert not drawn[0].failed.any() and "failed" not in drawn[0].hud
    upto = next(k for k, i in enumerate(infos) if i.t >= last.t - 1e-9)  # drawn in that step
    lost = sum(i.events["messages_lost"] for i in infos[: upto + 1])
    assert last.hud["messages lost"] == str(int(lost))
    assert int(last.hud["saturated"].split()[0]) > 0
    crossed = Renderer(scene(s.setup), (320, 240)).draw(last)
    plain = Renderer(scene(s.setup), (320, 240)).draw(
        dataclasses.replace(last, failed=np.zeros(6, bool)))
    assert (crossed != plain).any()  # the cross is drawn


def test_the_plot_marks_the_events(tmp_path: Path) -> None:
    from sim.video.frames import scene
    from sim.video.plots import plot_run

    s = sim("actuation: {max_accel: 0.3}\ncomms: {loss: 0.3}", seconds=0.5, base=SWAP)
    run(s)
    traj = s.result().trajectory
    assert traj["event_saturated"].sum() > 0 and traj["event_messages_lost"].sum() > 0
    plot_run(tmp_path / "p.png", scene(s.setup), traj)
    assert (tmp_path / "p.png").stat().st_size > 0


@pytest.mark.parametrize("block, measures", [
    ("sensing: {heading_bias: 0.2, dropout: 0.3}", 1),  # after Sense: one measurement
    ("sensing: {noise: 0.01}", 2),  # before it: the true and the sensed state
    ("sensing: {latency: 0.03}", 1),  # a true state of 3 steps ago: its measurement again
    ("sensing: {latency: 0.03, noise: 0.01}", 2),  # a noisy one of then: measured again
])
def test_the_records_keep_the_true_geometry(block: str, measures: int) -> None:
    s = sim(block, seconds=0.2, base=SWAP)
    calls = []
    measure = s.sensor.measure

    def counted(*args: object) -> object:
        calls.append(1)
        return measure(*args)  # type: ignore[arg-type]

    s.sensor.measure = counted  # type: ignore[method-assign]
    infos = run(s)
    assert len(calls) == measures * len(infos)
    for info in infos[::5]:
        true = measure(info.p, info.phi, info.v).near
        np.testing.assert_array_equal(info.near.sd, true.sd)
        np.testing.assert_array_equal(info.near.link_d, true.link_d)
    # negative control: what the controller sensed is not the truth
    sensed = [i.observation.sensed for i in infos[1:]]
    truth = [measure(i.p, i.phi, i.v).sensed for i in infos[1:]]
    assert any(not np.array_equal(a, b) for a, b in zip(sensed, truth, strict=True))


def test_a_sensing_delay_senses_the_true_measurement_it_delays(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # Late sensing without noise sees the true state of 3 steps ago (the first one until
    # then): Sense hands the controller the measurement it made then, and the run is the
    # one that measures that state again, bit for bit.
    def infos() -> list[StepInfo]:
        return run(sim("sensing: {latency: 0.03}", seconds=0.3, base=SWAP))

    recalled = infos()
    for k, info in enumerate(recalled):
        assert info.observation.near is recalled[max(k - 3, 0)].near
    import sim.pipeline.assemble as assemble

    real = assemble.Sense
    monkeypatch.setattr(assemble, "Sense", lambda sensor, exact, recall: real(sensor, exact))
    measured = infos()
    assert all(a.observation.near is not b.near
               for a, b in zip(measured[3:], measured[:-3], strict=True))
    for a, b in zip(recalled, measured, strict=True):
        for x, y in ((a.p, b.p), (a.v, b.v), (a.u, b.u), (a.observation.near.sd,
                                                          b.observation.near.sd)):
            assert x.tobytes() == y.tobytes()


def test_silent_senders_stop_at_their_own_times() -> None:
    # Two silent faults, the later listed first: each sender's channels go unsent from its
    # own time on, whatever the order of the list.
    from sim.pipeline.network import MessageNetwork
    from sim.pipeline.step import Step

    senders = np.array([0, 1, 2, 0, 1, 2], np.int64)
    net = MessageNetwork(senders, 0.1, 0.0, 0.0, [(2, 0.25), (1, 0.05)],
                         np.random.default_rng(0))
    unsent = []
    for k in range(5):
        s = Step(k=k, t=0.1 * k, inbox={"p_tilde": np.arange(6) + 1j * k})
        net(s)
        unsent.append(net.unsent)
    assert np.diff([0, *unsent]).tolist() == [0, 2, 2, 4, 4]
    assert net.summary()["messages_not_sent"] == 12
