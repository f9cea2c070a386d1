"""What preceded a contact (sim.record.causes): each cause on a purpose-built case that
produces it, and the same case fixed as its negative control."""

from __future__ import annotations

import warnings
from typing import Any

import pytest

import sim
from sim.scenario import loads

# Two boxes closing head-on along x, two bystanders far above and below; the paper's law
# with the pure sgn (eps = 0).
_HEAD_ON = """
name: {name}
seed: 21
agents:
  - {{pose: [{x0}, 0.0, 0.0], velocity: [{v}, 0.0], size: [0.5, 0.25]}}
  - {{pose: [{x1}, 0.0, 0.0], velocity: [{v1}, 0.0], size: [0.5, 0.25]}}
  - {{pose: [0.0, 1.8, 1.5708], size: [0.5, 0.25]}}
  - {{pose: [0.0, -1.8, 1.5708], size: [0.5, 0.25]}}
formation:
  polygon: {{radius: 1.5}}
sensing:
  circulant: [1, 2]
gains:
  alpha: auto
  mu3: {mu3}
  mu4: 1.0
  r_a: 0.1
  R_a: 0.6
  r_m: 6.5
  R_m: 8.0
  eps: 0.0
timing:
  duration: {duration}
  dt: 0.01
  substeps: 4
controller: {controller}
"""

# Agent 1 stands still between agents 0 and 2, which close on it from both sides at the same
# speed: its two barrier terms cancel exactly (G_1 = 0). The control moves agent 2 away, so
# agent 1's barrier points away from agent 0.
_SQUEEZE = """
name: squeeze
seed: 21
agents:
  - {{pose: [-1.5, 0.0, 0.0], velocity: [4.0, 0.0], size: [0.5, 0.25]}}
  - {{pose: [0.0, 0.0, 0.0], size: [0.5, 0.25]}}
  - {{pose: {third}, size: [0.5, 0.25]}}
  - {{pose: [0.0, -3.0, 1.5708], size: [0.5, 0.25]}}
formation:
  points: [[-1.5, 0.0], [0.0, 0.0], [1.5, 0.0], [0.0, -3.0]]
sensing:
  circulant: [1, 2]
gains:
  alpha: auto
  mu3: 6.0
  mu4: 1.0
  r_a: 0.02
  R_a: 0.6
  r_m: 6.5
  R_m: 8.0
  eps: 0.0
timing:
  duration: 1.0
  dt: 0.01
  substeps: 4
"""

# A small box moving at 3 m/s past the right end of a long one, no safety term, a control
# period of 0.1 s: at the sample before the contact its closest features were two vertices,
# at the contact its vertex and the long box's end edge. The control comes straight down
# onto the long box's top edge.
_SWITCH = """
name: switch
seed: 21
agents:
  - {{pose: [0.0, 0.0, 0.0], size: [2.0, 0.2]}}
  - {{pose: [{x}, 0.55, 0.0], velocity: [{vx}, -3.0], size: [0.3, 0.3]}}
  - {{pose: [-3.0, 3.0, 0.0], size: [0.3, 0.3]}}
  - {{pose: [3.0, 3.0, 0.0], size: [0.3, 0.3]}}
formation:
  points: [[0.0, 0.0], [{x}, 0.55], [-3.0, 3.0], [3.0, 3.0]]
sensing:
  circulant: [1, 2]
controller: {{kind: nominal}}
gains:
  alpha: auto
  mu3: 5.0
  mu4: 1.0
  r_a: 0.1
  R_a: 0.6
  r_m: 6.5
  R_m: 8.0
timing:
  duration: 0.5
  dt: 0.1
  substeps: 20
"""


def _failures(text: str) -> tuple[int, dict[str, Any]]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary = sim.run(loads(text, "case.yaml").build()).summary
    return int(summary["contact_count"]), summary["failures"]


def _head_on(mu3: float, controller: str = "{kind: paper}", *, v: float = 2.5,
             x: float = 1.5, duration: float = 1.0) -> str:
    return _HEAD_ON.format(name="head_on", x0=-x, x1=x, v=v, v1=-v, mu3=mu3,
                           duration=duration, controller=controller)


def test_a_fast_head_on_pair_is_reported_above_the_mu3_bound():
    contacts, f = _failures(_head_on(mu3=1.0))
    assert contacts >= 1 and f["events"] == contacts
    assert list(f["by_cause"]) == ["entry_speed_above_mu3"]
    ev = f["first"][0]["evidence"]["entry_speed_above_mu3"]
    assert ev["mu3"] == 1.0 and ev["mu3_needed"] > 1.0
    assert ev["entry_speed"] > ev["limit"] == pytest.approx(2 * (1.0 * 0.5) ** 0.5)


def test_negative_control_mu3_above_the_bound_is_not():
    # the entry speed above (3.3 m/s) needs mu3 = 5.45: 8 is above it
    contacts, f = _failures(_head_on(mu3=8.0))
    assert contacts == 0 and f == {"events": 0, "by_cause": {}, "first": []}


def test_an_agent_squeezed_between_symmetric_neighbours_has_its_barrier_cancelled():
    contacts, f = _failures(_SQUEEZE.format(third="[1.5, 0.0, 0.0], velocity: [-4.0, 0.0]"))
    assert contacts >= 1
    assert list(f["by_cause"]) == ["barrier_cancelled"]
    first = f["first"][0]
    assert first["pair"] in ([0, 1], [1, 2])
    assert first["evidence"]["barrier_cancelled"]["1"]["ratio"] < 0.2  # agent 1, squeezed


def test_negative_control_one_neighbour_only_is_not_cancelled():
    contacts, f = _failures(_SQUEEZE.format(third="[1.5, 2.0, 0.0]"))
    assert "barrier_cancelled" not in f["by_cause"]
    assert contacts == 0  # the squeezed agent's own barrier pushes it away in time


def test_features_switching_between_samples_are_a_vertex_switch():
    # nominal: no term keeps the boxes apart, which the contact also says
    contacts, f = _failures(_SWITCH.format(x=1.45, vx=-3.0))
    assert contacts == 1 and list(f["by_cause"]) == ["avoidance_off", "vertex_switch"]
    ev = f["first"][0]["evidence"]["vertex_switch"]
    assert ev["before"] != ev["after"] and ev["turn_degrees"] > 10


def test_negative_control_the_same_features_before_and_at_the_contact_are_not():
    contacts, f = _failures(_SWITCH.format(x=0.3, vx=0.0))
    assert contacts == 1 and f["by_cause"] == {"avoidance_off": 1}


def test_a_contact_without_an_avoidance_term_says_so():
    """nominal and the paper's law with gains.avoidance false have no term that keeps the
    pair apart; the paper's law with it on (mu3 below the entry bound, so it still
    collides) is not reported as off (negative control)."""
    for controller in ("{kind: nominal}", "{kind: paper}"):
        text = _head_on(mu3=8.0, controller=controller)
        if controller == "{kind: paper}":
            text = text.replace("  eps: 0.0", "  eps: 0.0\n  avoidance: false")
        contacts, f = _failures(text)
        assert contacts >= 1 and f["by_cause"]["avoidance_off"] == f["events"], controller
        assert f["first"][0]["evidence"]["avoidance_off"] == {"obstacle": False}
    contacts, f = _failures(_head_on(mu3=1.0))
    assert contacts >= 1 and "avoidance_off" not in f["by_cause"]


def test_an_acceleration_limit_that_cannot_stop_the_pair_makes_the_cbf_qp_infeasible():
    # closing at 0.9 m/s, below a1 (R_a - r_safe) = 1 m/s: the entry alone is safe
    slow = {"v": 0.45, "x": 0.9, "duration": 3.0}
    contacts, f = _failures(_head_on(5.0, "{kind: cbf, options: {u_max: 0.05}}", **slow))
    assert contacts >= 1 and list(f["by_cause"]) == ["qp_infeasible"]
    ev = f["first"][0]["evidence"]["qp_infeasible"]
    assert ev["agents"] == [0, 1] and ev["slack"] > 0
    # the pair's row, which the relaxed input fell short of (so it is not "met")
    assert ev["row"]["w"] < ev["row"]["b"]


def test_negative_control_a_limit_that_can_stop_it_is_not_infeasible():
    slow = {"v": 0.45, "x": 0.9, "duration": 3.0}
    contacts, f = _failures(_head_on(5.0, "{kind: cbf, options: {u_max: 5.0}}", **slow))
    assert contacts == 0 and "qp_infeasible" not in f["by_cause"]


def test_a_pair_entering_the_cbf_radius_too_fast_is_reported_against_its_limit():
    contacts, f = _failures(_head_on(5.0, "{kind: cbf}"))
    assert contacts >= 1 and set(f["by_cause"]) == {"entry_speed_above_cbf", "barrier_row_met"}
    ev = f["first"][0]["evidence"]["entry_speed_above_cbf"]
    assert ev["limit"] == pytest.approx(2.0 * (0.6 - 0.1)) and ev["entry_speed"] > ev["limit"]
    # the filter met the pair's row, binding, at the sample before: the row itself was
    # too weak (its pair outside the safe set), not the QP
    row = f["first"][0]["evidence"]["barrier_row_met"]
    assert row["active"] and row["w"] == pytest.approx(row["b"], rel=1e-9)


def test_a_pair_that_closes_from_beyond_the_cbf_radius_within_a_step_had_no_row():
    # a control period of 0.1 s closes 0.33 m; the filter senses from 0.03 m only
    text = _head_on(5.0, "{kind: cbf, options: {r_safe: 0.0, sensing_radius: 0.03}}")
    contacts, f = _failures(text.replace("dt: 0.01", "dt: 0.1"))
    ev = f["first"][0]["evidence"]
    assert contacts >= 1 and "no_barrier_row" in f["by_cause"]
    assert ev["no_barrier_row"]["sd"] > 0.03 and "barrier_row_met" not in ev
    # negative control: sensed from 0.6 m, the same contact had its row
    contacts, f = _failures(text.replace("sensing_radius: 0.03", "sensing_radius: 0.6"))
    assert contacts >= 1 and "no_barrier_row" not in f["by_cause"]
    assert "barrier_row_met" in f["first"][0]["evidence"]


def test_negative_control_a_faster_barrier_rate_admits_that_entry():
    # a1 = 8: the limit 4 m/s is above the entry speed 3.3 m/s
    contacts, f = _failures(_head_on(5.0, "{kind: cbf, options: {a1: 8.0}}"))
    assert f["events"] == contacts and "entry_speed_above_cbf" not in f["by_cause"]


def test_a_link_reaching_R_m_is_an_event_once():
    text = (_head_on(1.0, "{kind: nominal}", v=-3.0)
            .replace("r_m: 6.5", "r_m: 3.0").replace("R_m: 8.0", "R_m: 4.0"))
    contacts, f = _failures(text)
    lost = [ev for ev in f["first"] if ev["kind"] == "link_lost"]
    assert contacts == 0 and f["events"] == len(lost) >= 1
    assert [0, 1] in [ev["pair"] for ev in lost]
    assert len({tuple(ev["pair"]) for ev in lost}) == len(lost)  # each link once
    # nominal has no maintenance term, which each lost link says
    assert f["by_cause"] == {"maintenance_off": f["events"]}
    # negative control: the paper's law loses the link too (faster than mu4 can hold), but
    # its maintenance term is on
    _, paper = _failures(text.replace("{kind: nominal}", "{kind: paper}"))
    assert paper["events"] >= 1 and "maintenance_off" not in paper["by_cause"]


def test_the_cbf_entry_is_counted_at_its_own_sensing_radius():
    contacts, f = _failures(_head_on(5.0, "{kind: cbf, options: {sensing_radius: 0.5}}"))
    ev = f["first"][0]["evidence"]["entry_speed_above_cbf"]
    assert contacts >= 1 and ev["limit"] == pytest.approx(2.0 * (0.5 - 0.1))
    # the same approach, entering later: slower (the formation law brakes the pair on the way)
    _, at_R_a = _failures(_head_on(5.0, "{kind: cbf}"))
    assert 0 < ev["entry_speed"] < at_R_a["first"][0]["evidence"]["entry_speed_above_cbf"][
        "entry_speed"]


@pytest.mark.slow
def test_the_long_boxes_crossing_fixed_as_its_evidence_says(root):
    # docs/comparison.md: its cbf contacts follow entries above a1 (R - r_safe) = 1 m/s;
    # a1 = 6 (limit 3 m/s) under the same centralized filter crosses without a contact
    text = (root / "docs" / "examples" / "long_boxes_crossing.yaml").read_text()
    fixed = text.replace("options: {mode: centralized}", "options: {mode: centralized, a1: 6.0}")
    assert fixed != text
    contacts, f = _failures(fixed)
    assert contacts == 0 and f["events"] == 0


def test_an_orca_velocity_the_bound_cannot_reach_is_reported_untracked():
    pytest.importorskip("pyrvo")
    contacts, f = _failures(_head_on(5.0, "{kind: orca, options: {u_max: 0.5, "
                                          "max_speed: 3.0}}"))
    assert contacts >= 1 and "velocity_untracked" in f["by_cause"]
    assert f["first"][0]["evidence"]["velocity_untracked"]["agents"]


def test_negative_control_an_unbounded_orca_tracks_its_velocities():
    pytest.importorskip("pyrvo")
    _, f = _failures(_head_on(5.0, "{kind: orca, options: {max_speed: 3.0}}"))
    assert "velocity_untracked" not in f["by_cause"]
