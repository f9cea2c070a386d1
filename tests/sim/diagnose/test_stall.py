"""Tests of sim.diagnose.stall on synthetic series: what a stall is, when it starts and ends,
and what is never one (docs/paper.md §4, §5)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.sensing import Near
from sim.diagnose.stall import DEFAULT_WINDOW, Held, StallDetector, held_pairs, stall_detector
from sim.scenario import loads

DT = 0.01
PAIR = Held(agents=np.array([[0, 1]]))
NONE = Held()
SPEEDS = np.array([0.1, 0.3])


def feed(detector: StallDetector, error, held=lambda t: PAIR, duration=30.0):
    times = np.arange(round(duration / DT) + 1) * DT
    for t in times:
        detector.update(float(t), float(error(t)), SPEEDS, held(t))
    return detector.stalls()


def plateau(t: float) -> float:
    """Decays from 1 until it flattens at 0.3 (t = 2 ln(1 / 0.3))."""
    return max(np.exp(-t / 2.0), 0.3)


#: The first time the error is within 1 % of the plateau: e = 0.3 / 0.99.
WITHIN_1_PERCENT = 2.0 * np.log(0.99 / 0.3)


# ------------------------------------------------------------------ never a stall ----------


@pytest.mark.parametrize("error", [
    lambda t: np.exp(-t / 3.0),
    lambda t: np.exp(-t / 100.0),  # slow: 5 % per 5 s
    lambda t: np.exp(-t / 5.0) * (1.5 + np.sin(2.0 * t)),  # oscillates on its way down
], ids=["fast", "slow", "oscillating"])
def test_a_converging_error_is_never_a_stall(error):
    assert feed(StallDetector(), error) == []


def test_a_plateau_with_no_pair_held_is_not_a_stall():
    assert feed(StallDetector(), plateau, held=lambda t: NONE) == []


def test_a_settled_formation_is_not_a_stall():
    assert feed(StallDetector(tolerance=0.5), plateau) == []


# ------------------------------------------------------------------------ stalls ----------


def test_a_plateau_with_a_held_pair_is_a_stall_from_where_it_flattened():
    (stall,) = feed(StallDetector(), plateau)
    assert abs(stall["start"] - WITHIN_1_PERCENT) <= DT
    assert stall["end"] == pytest.approx(30.0) and stall["ongoing"]
    assert stall["kind"] == "agent-agent"
    assert stall["pairs"] == {"agent-agent": [[0, 1]]}
    assert stall["pair_counts"] == {"agent-agent": 1}
    assert stall["error"] == pytest.approx(plateau(stall["start"]))
    assert stall["speed"] == {"mean": pytest.approx(0.2), "max": pytest.approx(0.3)}


def test_the_window_sets_when_a_stall_is_seen_not_where_it_starts():
    seen = []
    detector = StallDetector(window=2.0)
    for k in range(1001):
        t = k * DT
        detector.update(t, plateau(t), SPEEDS, PAIR)
        seen.append(detector.stalled)
    first = seen.index(True) * DT
    assert abs(first - (WITHIN_1_PERCENT + 2.0)) <= DT
    assert abs(detector.stalls()[0]["start"] - WITHIN_1_PERCENT) <= DT
    # The default window sees the same stall 3 s later.
    assert DEFAULT_WINDOW == 5.0
    assert feed(StallDetector(), plateau, duration=WITHIN_1_PERCENT + 4.9) == []


def test_a_stall_ends_where_the_pair_was_released():
    detector = StallDetector()
    (stall,) = feed(detector, plateau, held=lambda t: PAIR if t < 12.0 else NONE)
    assert stall["end"] == pytest.approx(12.0) and not stall["ongoing"]


def test_a_pair_held_only_before_the_window_is_not_a_stall():
    assert feed(StallDetector(), plateau, held=lambda t: PAIR if t < 2.0 else NONE) == []


def test_a_stall_ends_when_the_error_comes_down_again():
    def error(t):
        return plateau(t) if t < 15.0 else 0.3 * np.exp(-(t - 15.0))

    (stall,) = feed(StallDetector(), error)
    assert 15.0 < stall["end"] < 15.1 and not stall["ongoing"]


def test_a_pair_chattering_across_R_a_does_not_split_a_stall():
    def held(t):  # held for 0.3 s out of every second
        return PAIR if round(t / DT) % 100 < 30 else NONE

    (stall,) = feed(StallDetector(), plateau, held=held)
    assert abs(stall["start"] - WITHIN_1_PERCENT) <= DT
    assert stall["end"] == pytest.approx(30.0) and stall["ongoing"]
    assert stall["pairs"] == {"agent-agent": [[0, 1]]}


def test_a_stall_that_starts_again_where_it_ended_continues():
    # A 2 % step down at t = 15 ends the stall there; the window of the next one starts at
    # that very step, so it is the same stall.
    (stall,) = feed(StallDetector(), lambda t: plateau(t) if t < 15.0 else 0.294)
    assert abs(stall["start"] - WITHIN_1_PERCENT) <= DT and stall["ongoing"]


def test_every_kind_of_held_pair_is_reported():
    other = Held(obstacles=np.array([[2, 0]]), links=np.array([[1, 3]]))
    (stall,) = feed(StallDetector(), plateau, held=lambda t: PAIR if t < 20.0 else other)
    assert stall["kind"] == "agent-agent+agent-obstacle+link"
    assert stall["pairs"] == {"agent-agent": [[0, 1]], "agent-obstacle": [[2, 0]],
                              "link": [[1, 3]]}


def test_an_infinite_error_never_improves():
    (stall,) = feed(StallDetector(), lambda t: np.inf, duration=10.0)
    assert stall["start"] == 0.0


def test_times_must_increase_and_the_window_be_positive():
    detector = StallDetector()
    detector.update(1.0, 1.0, SPEEDS, PAIR)
    with pytest.raises(ValueError, match="times must increase"):
        detector.update(1.0, 1.0, SPEEDS, PAIR)
    with pytest.raises(ValueError, match="window must be > 0"):
        StallDetector(window=0.0)


# ------------------------------------------------------------- from the run loop ----------


def diagnostics(pair_d, obs_d, link_d) -> Near:
    pair_d, obs_d, link_d = (np.asarray(x, float) for x in (pair_d, obs_d, link_d))
    return Near(i=np.array([0, 0, 1]), j=np.array([1, 2, 2]), sd=pair_d,
                n=np.zeros(3, complex), oi=np.array([2]), ok=np.array([0]), osd=obs_d,
                on=np.zeros(1, complex), link_d=link_d, link_n=np.zeros(len(link_d), complex))


def test_held_pairs_are_those_the_barriers_act_on():
    links = np.array([[0, 1], [1, 2]])
    held = held_pairs(diagnostics([0.59, 0.6, 0.2], [0.5], [4.6, 4.5]), links, 0.6, 4.5)
    assert held.agents.tolist() == [[0, 1], [1, 2]]  # d < R_a (0.6 itself is not)
    assert held.obstacles.tolist() == [[2, 0]]
    assert held.links.tolist() == [[0, 1]]  # d > r_m
    assert not held_pairs(diagnostics([0.6, 1, 2], [0.7], [4.0, 4.5]), links, 0.6, 4.5)
    # each kind alone makes a step held (the test reads the nearest pair, the longest link)
    for sd, osd, link_d in (([0.6, 0.3, 2], [0.7], [4.0, 4.5]), ([0.6, 1, 2], [0.1], [4.0, 4.5]),
                            ([0.6, 1, 2], [0.7], [4.0, 4.51])):
        one = held_pairs(diagnostics(sd, osd, link_d), links, 0.6, 4.5)
        assert one and sum(len(x) for x in one.by_kind()) == 1


def test_stall_detector_of_a_setup(data_dir):
    setup = loads((data_dir / "hexagon.yaml").read_text()).build()
    detector = stall_detector(setup)
    assert detector.window == DEFAULT_WINDOW
    assert detector.tolerance == setup.expect.settle_tolerance


# ------------------------------------------------- only above tolerance, not driven ----------


def test_a_stall_never_covers_a_time_within_tolerance():
    # Settled at 0.01 (tolerance 0.05), pushed to a flat 0.2 at t = 10 s and held there: the
    # stall starts at 10 s, not at the start of its window, and records the error then.
    def bump(t: float) -> float:
        return 0.01 if t < 10.0 else 0.2

    (stall,) = feed(StallDetector(tolerance=0.05), bump)
    assert abs(stall["start"] - 10.0) <= DT and stall["error"] == 0.2
    # negative control: without the tolerance the window's start is the stall's start
    (plain,) = feed(StallDetector(), bump)
    assert plain["start"] < 6.0


def test_tracking_moving_leaders_is_not_a_stall():
    # The same plateau while the leaders move until t = 20 s: no stall before a whole
    # window has passed with them at rest.
    det = StallDetector()
    for t in np.arange(round(30.0 / DT) + 1) * DT:
        det.update(float(t), plateau(float(t)), SPEEDS, PAIR, driven=bool(t < 20.0))
    (stall,) = det.stalls()
    assert stall["start"] >= 20.0 - DT and stall["end"] == pytest.approx(30.0)
    # negative control: never driven, the plateau stalls from where it flattened
    (plain,) = feed(StallDetector(), plateau)
    assert plain["start"] < 3.0
