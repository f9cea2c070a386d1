"""Tests of sim.diagnose.prediction: the predicted outcome of a scenario before it runs, the
warning that explains an unreachable one, and the prediction against what runs reach."""

from __future__ import annotations

import dataclasses
import json
import warnings
from functools import cache

import numpy as np
import pytest

from controllers.formation import FormationLaw
from controllers.laplacian import fit_formation
from controllers.prediction import predict as predict_poses
from sim.diagnose.prediction import (
    Grade,
    UnreachableFormationWarning,
    grade,
    messages,
    notes,
    observed,
    predict,
    summary,
    warn,
)
from sim.diagnose.stall import HORIZON, held_pairs, stall_detector
from sim.pipeline.runner import run
from sim.pipeline.simulation import Simulation
from sim.record.results import write_summary
from sim.scenario import ScenarioWarning, Setup, load, loads

CONTRACT = {"mode", "w1", "abs_w1", "w2", "vbar", "reachable", "least_distance", "least_pair",
            "max_link_distance", "max_link_pair", "warnings", "observed"}


@cache
def setup_of(root, name: str) -> Setup:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScenarioWarning)  # e.g. mu3 below its bound
        return load(root / "scenarios" / f"{name}.yaml").build()


def no_warnings(pred, names) -> list[warnings.WarningMessage]:
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        warn(pred, names)
    return seen


# ------------------------------------------------------------- before the run -------------


def test_a_mirror_image_start_is_flagged_unreachable(root):
    s = setup_of(root, "mirror_octagon_stall")
    pred = predict(s)
    assert pred.leaderless and not pred.reachable and not pred.separated and pred.links_held
    assert abs(pred.w1) == pytest.approx(0.15, abs=0.005)  # the octagon has radius 2
    assert pred.scale_needed > 10 * abs(pred.w1)
    with pytest.warns(UnreachableFormationWarning) as seen:
        warn(pred, s.names)
    assert len(seen) == 1 and isinstance(seen[0].message, ScenarioWarning)
    text = str(seen[0].message)
    i, j = pred.least_pair
    assert f"agents a{i} and a{j} ({i}, {j})" in text
    assert f"|w1| = {abs(pred.w1):.3g}" in text and f"|w1| >= {pred.scale_needed:.3g}" in text
    assert f"{pred.R_a - pred.least_distance:.3g} m inside R_a = 0.6" in text
    assert "two leaders" in text and "initial spread" in text


def test_the_theorem_scenario_is_reachable_and_not_warned(root):
    s = setup_of(root, "theorem1_swap")
    pred = predict(s)
    assert pred.reachable and pred.least_distance > s.gains.R_a
    assert abs(pred.w1) > pred.scale_needed
    assert messages(pred, s.names) == [] and no_warnings(pred, s.names) == []


def test_an_agent_that_leaves_the_law_makes_the_prediction_no_claim(root):
    """swap_agent_halts (agent 3 halts at 8 s) is the swap, which is graded reached: with the
    fault the grade is `unpredicted`, its note names the agent, and nothing is warned; a
    `silent` fault (the agent keeps following the law) leaves the grade (negative control)."""
    text = (root / "scenarios" / "robustness" / "swap_agent_halts.yaml").read_text()
    halted = predict(loads(text).build())
    assert grade(halted).kind == "unpredicted" and halted.leave_law == (3,)
    assert notes(halted) == ["not predicted: a3 leaves the law during the run "
                             "(disturbances.faults); the formation the others can reach "
                             "depends on where it ends up"]
    assert messages(halted) == []
    silent = predict(loads(text.replace("kind: halt", "kind: silent")).build())
    assert silent.leave_law == () and grade(silent).kind == "reached" and notes(silent) == []


def test_leader_follower_uses_the_leaders_final_references(root):
    s = setup_of(root, "leader_follower")
    pred = predict(s)
    assert not pred.leaderless and pred.reachable
    p_end = np.array([traj.reference(s.duration)[0] for _, traj in s.leaders])
    np.testing.assert_allclose(pred.p[[0, 1]], p_end)
    assert pred.w1 == pytest.approx(1.5, abs=1e-5)  # the references are 1.5 beta apart
    assert pred.vbar == pytest.approx(0.0)  # they hold still at the end


def test_leaders_too_close_are_told_to_move_apart(root):
    text = (root / "scenarios" / "leader_follower.yaml").read_text()
    # Both references shrunk to a tenth of the formation's scale around leader_a's path.
    text = text.replace("[0.0, 0.75, 1.299038], [12.0, 5.75, 4.299038], [24.0, 10.75, "
                        "1.299038], [36.0, 15.75, 4.299038]",
                        "[0.0, 1.425, 0.1299038], [12.0, 6.425, 3.1299038], [24.0, 11.425, "
                        "0.1299038], [36.0, 16.425, 3.1299038]")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScenarioWarning)
        s = loads(text).build()
    pred = predict(s)
    assert not pred.separated and abs(pred.w1) == pytest.approx(0.15, abs=1e-4)
    (text,) = messages(pred, s.names)
    assert "leaders' final reference positions set the scale: move them" in text
    assert f"{pred.scale_needed / abs(pred.w1):.3g} times farther apart" in text


def test_without_maintenance_no_link_limits_the_scale(root):
    # the control of theorem2_connectivity: the same start, the maintenance term off, so the
    # run ends at the predicted w1 with its long links lost (not pulled in)
    off, on = (predict(setup_of(root, name)) for name in (
        "theorem2_connectivity_no_maintenance", "theorem2_connectivity"))
    assert off.w1 == on.w1 and not on.links_held
    assert off.links_held and off.max_link_distance is None and off.scale_limit == np.inf
    assert grade(off) == Grade("reached") and grade(on).kind == "reshaped"


def test_a_link_beyond_R_m_names_the_link_and_the_fix(root):
    s = setup_of(root, "theorem2_connectivity")
    pred = predict(s)
    assert pred.separated and not pred.links_held
    assert messages(pred, s.names) == []  # reshaped (the maintenance shrinks it): a note
    assert grade(pred) == Grade("reshaped", "maintenance",
                                (pred.scale_needed, pred.scale_limit))
    (note,) = notes(pred)
    assert note.endswith(f"expect |w1| in [{pred.scale_needed:.3g}, {pred.scale_limit:.3g})")
    # the leaders fix the scale: the same links cannot be shrunk, it cannot form
    fixed = dataclasses.replace(pred, leaderless=False)
    assert grade(fixed).kind == "cannot_form"
    (text,) = messages(fixed, s.names)
    i, j = pred.max_link_pair
    assert f"link a{i}-a{j} ({i}, {j})" in text
    assert f"|w1| < {pred.scale_limit:.3g}" in text and "a larger R_m" in text


def hexagon_with(data_dir, centre: complex) -> Setup:
    """tests/data/hexagon.yaml (it drifts at v~ = (0.2, 0.1) m/s for 60 s) with its wall,
    a 0.4 m square, moved to ``centre``."""
    text = (data_dir / "hexagon.yaml").read_text().replace(
        "{centre: [20.0, 0.0], size: [1.0, 4.0], name: wall}",
        f"{{centre: [{centre.real}, {centre.imag}], size: [0.4, 0.4], name: wall}}")
    return loads(text).build()


def test_an_obstacle_on_the_predicted_formation_cannot_form_and_is_named(data_dir):
    plain = hexagon_with(data_dir, 100 + 100j)
    base = predict(plain)
    assert grade(base).kind == "reached" and base.obstacle_pair is None
    end = base.p + base.vbar * plain.duration  # where the drift has taken it at the end
    assert abs(base.vbar - (0.2 + 0.1j)) < 1e-9
    centre = end.mean()
    # on agent 2's final place, and 0.3 m beyond it from the formation's centre: within R_a
    for shift in (0.0, 0.3):
        at = end[2] + shift * (end[2] - centre) / abs(end[2] - centre)
        s = hexagon_with(data_dir, at)
        pred = predict(s)
        assert pred.obstacle_pair == (2, 0) and pred.obstacle_distance < s.gains.R_a
        assert pred.separated and pred.links_held and not pred.reachable
        assert grade(pred) == Grade("cannot_form", "obstacle avoidance")
        (text,) = messages(pred, s.names, s.obstacle_names)
        assert "agent a2 (2)" in text and "obstacle wall (0)" in text
        assert summary(pred, s.names)["obstacle_pair"] == [2, 0]
    # negative controls: moved 2 m farther out; on agent 2's final place of a run half as
    # long, which ends before the drift takes the formation there
    far = hexagon_with(data_dir, end[2] + 2.0 * (end[2] - centre) / abs(end[2] - centre))
    short = dataclasses.replace(hexagon_with(data_dir, end[2]), duration=30.0)
    for s in (far, short):
        pred = predict(s)
        assert grade(pred).kind == "reached" and pred.obstacle_distance == np.inf


def test_no_scale_at_all_is_said_so():
    # Agents 0 and 1 are 1 apart in beta, the link 0-2 is 10 long: the pair needs a scale
    # the link cannot stretch to (0.2 m boxes: s >= 0.8 for R_a, s < 0.62 for R_m).
    beta = np.array([0, 1, 10], complex)
    law = FormationLaw.build(beta, [[2, 0], [2, 1]])
    z = np.zeros(3, complex)
    pred = predict_poses(law, 0.7 * beta, z, z, z, np.zeros(3), np.full(3, 0.2),
                         np.full(3, 0.2), [[0, 2]], 0.6, 6.0)
    assert pred.scale_needed == pytest.approx(0.8) and pred.scale_limit == pytest.approx(0.62)
    close, link, none = messages(pred)
    assert close.startswith("predicted formation unreachable: at the predicted scale |w1| = 0.7")
    assert "link a0-a2 (0, 2)" in link
    assert none.startswith("no scale of this formation is reachable: the boxes need |w1| >= 0.8")


def test_summary_block_has_the_contract_keys_and_is_json(root, tmp_path):
    s = setup_of(root, "mirror_octagon_stall")
    pred = predict(s)
    block = summary(pred, s.names, observed(pred, pred.p, s.law.beta))
    assert CONTRACT <= set(block)
    assert block["mode"] == "leaderless" and block["reachable"] is False
    assert block["warnings"] == messages(pred, s.names)
    assert block["observed"]["w1_gap"] == pytest.approx(0.0, abs=1e-12)
    assert block["observed"]["final_error"] == pytest.approx(0.0, abs=1e-9)
    write_summary(tmp_path / "s.json", {"prediction": block})
    back = json.loads((tmp_path / "s.json").read_text())["prediction"]
    assert back["least_pair"] == list(pred.least_pair)
    assert back["w1"] == pytest.approx([pred.w1.real, pred.w1.imag])
    assert summary(pred)["observed"] is None


# --------------------------------------------------------------- against runs -------------


def run_with_stalls(setup: Setup):
    """Step a run, feeding the stall detector as the run loop will, and the per-step error."""
    sim = Simulation(setup)
    detector = stall_detector(setup, sim.prediction.decay_rate)
    t, err, seen = [], [], []
    while not sim.done:
        info = sim.step()
        e = float(fit_formation(info.p, setup.law.beta)[2])
        detector.update(info.t, e, np.abs(info.v),
                        held_pairs(info.observation.near, setup.links, setup.gains.R_a,
                                   setup.gains.r_m))
        t.append(info.t)
        err.append(e)
        seen.append(detector.stalled)
    return sim.result(), detector, np.array(t), np.array(err), np.array(seen)


def test_the_mirror_start_stalls_where_its_error_stops_coming_down(root):
    s = dataclasses.replace(setup_of(root, "mirror_octagon_stall"), duration=12.0)
    res, detector, t, err, seen = run_with_stalls(s)
    assert res.summary["collision_free"]
    (stall,) = detector.stalls()
    # Seen at the first step whose two windows are full (from t = 0, the error far above
    # the tolerance all along), and reported from their start
    first = t[np.argmax(seen)]
    assert first == pytest.approx(2 * detector.window, abs=s.dt) and stall["start"] == 0.0
    assert seen[t >= first].all()
    # from the first window's low to the second's, the tolerance is more than HORIZON
    # windows away
    w, tol = detector.window, s.expect.settle_tolerance
    low0, low1 = err[(t > 0) & (t <= w)].min(), err[(t > w) & (t <= 2 * w)].min()
    assert low1 >= low0 or np.log(low1 / tol) / np.log(low0 / low1) > HORIZON
    assert stall["ongoing"] and stall["end"] == pytest.approx(12.0)
    assert stall["kind"] == "agent-agent" and stall["error"] > 5
    # Still nowhere near the formation: the predicted one is smaller than the boxes.
    assert res.summary["formation"]["final_error"] > 5


def test_a_converging_run_never_stalls(root):
    s = dataclasses.replace(setup_of(root, "theorem1_swap"), duration=12.0)
    res, detector, _, err, _ = run_with_stalls(s)
    assert err[-1] < 0.2 * err[0]
    assert res.summary["min_clearance"]["agents"]["controllers"] < s.gains.R_a  # pairs met
    assert detector.stalls() == []


RANDOM = """
name: random_start
agents: {agents}
formation:
  polygon: {{radius: 1.5}}
sensing:
  circulant: [1, 2]
gains:
  {{alpha: auto, mu1: auto, mu2: auto, mu3: 5.0, mu4: 1.0, r_a: 0.1, R_a: 0.3, r_m: 8.0,
   R_m: 10.0, eps: 0.2}}
initial:
  v_tilde: {vt}
  p_tilde: {pt}
timing:
  duration: 15.0
  dt: 0.01
"""


def random_start(seed: int) -> Setup:
    """Six small boxes near a randomly scaled and turned hexagon, random v, v~ and p~."""
    rng = np.random.default_rng(seed)
    beta = 1.5 * np.exp(1j * np.pi * np.arange(6) / 3)
    w1 = rng.uniform(0.8, 1.6) * np.exp(1j * rng.uniform(-np.pi, np.pi))
    p = w1 * beta + rng.normal(0, 0.3, 6) + 1j * rng.normal(0, 0.3, 6)
    v, vt, pt = (rng.normal(0, 0.15, (6, 2)).round(3).tolist() for _ in range(3))
    agents = [{"pose": [round(z.real, 3), round(z.imag, 3), round(rng.uniform(-3, 3), 3)],
               "size": [0.3, 0.15], "velocity": v[k]} for k, z in enumerate(p)]
    return loads(RANDOM.format(agents=json.dumps(agents), vt=vt, pt=pt)).build()


@pytest.mark.parametrize("seed", range(2))
def test_random_starts_end_at_the_predicted_w1(seed):
    s = random_start(seed)
    pred = predict(s)
    res = run(s)
    sm = res.summary
    # Nothing but the linear law acted: no pair within R_a, no link in the maintenance band,
    # no contact. Then p + v moves only with v~ along span{1, beta} (docs/paper.md §3), up to
    # the zero-order hold of the control over each dt (the -v term is held, a gap of order
    # dt |v(0)|). A barrier or a contact moves w1 by far more: theorem1_swap's by 13 %.
    assert sm["formation"]["final_error"] < 0.05
    clear = sm["min_clearance"]["agents"]["controllers"]
    assert clear is None or clear > s.gains.R_a
    assert sm["links"]["max_distance"] < s.gains.r_m and sm["contact_count"] == 0
    seen = observed(pred, res.trajectory["p"][-1], s.law.beta)
    assert seen["w1_gap"] < 1e-3 * abs(pred.w1)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["leader_follower", "theorem2_connectivity_no_maintenance"])
def test_shipped_scenarios_without_barrier_action_end_at_the_predicted_w1(root, name):
    s = setup_of(root, name)
    pred = predict(s)
    res = run(s)
    seen = observed(pred, res.trajectory["p"][-1], s.law.beta)
    assert res.summary["formation"]["final_error"] < 0.02
    assert seen["w1_gap"] < 0.01 * abs(pred.w1)
