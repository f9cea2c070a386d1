"""Tests of sim.diagnose.stall on synthetic series: what a stall is, when it starts and ends,
and what is never one (docs/paper.md §4, §5)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.sensing import Near
from sim.diagnose.stall import (
    DEFAULT_WINDOW,
    HORIZON,
    Held,
    StallDetector,
    held_pairs,
    stall_detector,
)
from sim.scenario import loads

DT = 0.01
PAIR = Held(agents=np.array([[0, 1]]))
NONE = Held()
SPEEDS = np.array([0.1, 0.3])
#: The horizon of these tests (the code's is tuned: docs/diagnostics.md).
H = 4.0


def feed(detector: StallDetector, error, held=lambda t: PAIR, duration=30.0):
    times = np.arange(round(duration / DT) + 1) * DT
    for t in times:
        detector.update(float(t), float(error(t)), SPEEDS, held(t))
    return detector.stalls()


def plateau(t: float) -> float:
    """Decays from 1 until it flattens at 0.3 (t = 8 ln(1 / 0.3) = 9.6 s)."""
    return max(np.exp(-t / 8.0), 0.3)


def first_stuck(horizon: float = H, tolerance: float = 0.05,
                window: float = DEFAULT_WINDOW) -> float:
    """Where the two windows of the plateau's first stall start: the low of the first (at
    its end), m0, is the first from which the second's, 0.3, is too slow a pace:
    ln(0.3 / tol) / ln(m0 / 0.3) > horizon."""
    m0 = 0.3 * (0.3 / tolerance) ** (1.0 / horizon)
    return 8.0 * np.log(1.0 / m0) - window


# ------------------------------------------------------------------ never a stall ----------


@pytest.mark.parametrize("error", [
    lambda t: np.exp(-t / 3.0),
    lambda t: np.exp(-t / 4.0),  # slow: tolerance 2.4 windows away at t = 5 s
    lambda t: np.exp(-t / 5.0) * (1.5 + np.sin(2.0 * t)),  # oscillates on its way down
], ids=["fast", "slow", "oscillating"])
def test_a_converging_error_is_never_a_stall(error):
    assert feed(StallDetector(horizon=H), error) == []


def test_a_convergence_as_fast_as_the_linear_loop_is_never_a_stall():
    # 5 % per window (0.01 /s): 60 windows from the tolerance, but the linear loop's
    # slowest mode decays at 0.009 /s, slower than this error
    def slow(t: float) -> float:
        return float(np.exp(-t / 100.0))

    assert feed(StallDetector(horizon=H, decay_rate=0.009), slow) == []
    # negative controls: a loop predicted twice as fast, or no loop rate given
    assert len(feed(StallDetector(horizon=H, decay_rate=0.02), slow)) == 1
    assert len(feed(StallDetector(horizon=H), slow)) == 1


def test_the_horizon_is_the_windows_the_pace_may_need():
    # e^-0.25 per window: at t = 10 s, the first judged, the last window's low, e^-0.5, is
    # ln(e^-0.5 / 0.05) / 0.25 = 9.98 windows from the tolerance, and nearer later
    def steady(t: float) -> float:
        return float(np.exp(-t / 20.0))

    detector = StallDetector(horizon=11.0)
    assert feed(detector, steady) == []
    assert detector.most_windows == pytest.approx((np.log(20.0) - 0.5) / 0.25, rel=1e-6)
    # at the end, from the low e^-1.5, 5.98
    assert detector.last_windows == pytest.approx((np.log(20.0) - 1.5) / 0.25, rel=1e-6)
    assert len(feed(StallDetector(horizon=9.0), steady)) == 1


def test_a_plateau_with_no_pair_held_is_not_a_stall():
    assert feed(StallDetector(horizon=H), plateau, held=lambda t: NONE) == []


def test_a_settled_formation_is_not_a_stall():
    assert feed(StallDetector(horizon=H, tolerance=0.5), plateau) == []


# ------------------------------------------------------------------------ stalls ----------


def test_a_plateau_with_a_held_pair_is_a_stall_from_the_window_of_its_pace():
    detector = StallDetector(horizon=H)
    (stall,) = feed(detector, plateau)
    assert abs(stall["start"] - first_stuck()) <= DT
    assert stall["end"] == pytest.approx(30.0) and stall["ongoing"]
    assert stall["kind"] == "agent-agent"
    assert stall["pairs"] == {"agent-agent": [[0, 1]]}
    assert stall["pair_counts"] == {"agent-agent": 1}
    assert stall["error"] == pytest.approx(plateau(stall["start"]))
    assert stall["speed"] == {"mean": pytest.approx(0.2), "max": pytest.approx(0.3)}
    assert detector.most_windows == detector.last_windows == np.inf


def test_the_window_sets_when_a_stall_is_seen_not_where_it_starts():
    def seen_and_start(window: float, error) -> tuple[float, float]:
        detector, seen = StallDetector(window=window, horizon=H), []
        for t in np.arange(round(30.0 / DT) + 1) * DT:
            detector.update(float(t), error(float(t)), SPEEDS, PAIR)
            seen.append(detector.stalled)
        return seen.index(True) * DT, detector.stalls()[0]["start"]

    assert DEFAULT_WINDOW == 5.0
    first, start = seen_and_start(DEFAULT_WINDOW, plateau)
    assert abs(start - first_stuck()) <= DT and abs(first - (start + 10.0)) <= DT
    # flat from the start: seen once two windows are full, from 0
    for window in (2.0, 5.0):
        first, start = seen_and_start(window, lambda t: 0.3)
        assert start == 0.0 and abs(first - 2 * window) <= DT


def test_a_stall_ends_where_the_pair_was_released():
    detector = StallDetector(horizon=H)
    (stall,) = feed(detector, plateau, held=lambda t: PAIR if t < 12.0 else NONE)
    assert stall["end"] == pytest.approx(12.0) and not stall["ongoing"]


def test_a_pair_held_only_before_the_last_window_is_not_a_stall():
    # first seen at 11.05 s: its last window starts at 6.05 s
    assert feed(StallDetector(horizon=H), plateau, held=lambda t: PAIR if t < 6.0 else NONE) == []
    # negative control: held until 7 s, inside that window; it ends where it was released
    (stall,) = feed(StallDetector(horizon=H), plateau, held=lambda t: PAIR if t < 7.0 else NONE)
    assert stall["pairs"] == {"agent-agent": [[0, 1]]} and not stall["ongoing"]
    assert stall["end"] == pytest.approx(7.0)


@pytest.mark.parametrize("tau", [1.0, 5.0])
def test_a_stall_ends_when_the_error_converges_again(tau):
    # From 0.3 at t = 15 s the error falls as e^-(t - 15) / tau: at 15 + x s the last
    # window's low, 0.3 e^-x/tau, is within H windows of the tolerance 0.05 at the pace
    # from the window before (0.3) once ln(6) - x / tau <= H x / tau, before it
    # settles at 15 + tau ln 6
    def error(t):
        return plateau(t) if t < 15.0 else 0.3 * np.exp(-(t - 15.0) / tau)

    (stall,) = feed(StallDetector(horizon=H), error)
    assert stall["end"] == pytest.approx(15.0 + tau * np.log(6.0) / (1.0 + H),
                                         abs=DT)
    assert not stall["ongoing"]


def test_a_stall_ends_where_the_error_settles():
    (stall,) = feed(StallDetector(horizon=H), lambda t: plateau(t) if t < 15.0 else 0.01)
    assert stall["end"] == pytest.approx(15.0) and not stall["ongoing"]


def test_a_small_step_down_does_not_end_a_stall():
    # 2 % lower at t = 15 s: at that pace the tolerance is 88 windows away (the old rule,
    # a 1 % new low, ended the stall here)
    (stall,) = feed(StallDetector(horizon=H), lambda t: plateau(t) if t < 15.0 else 0.294)
    assert abs(stall["start"] - first_stuck()) <= DT and stall["ongoing"]


def test_a_pair_chattering_across_R_a_does_not_split_a_stall():
    def held(t):  # held for 0.3 s out of every second
        return PAIR if round(t / DT) % 100 < 30 else NONE

    (stall,) = feed(StallDetector(horizon=H), plateau, held=held)
    assert abs(stall["start"] - first_stuck()) <= DT
    assert stall["end"] == pytest.approx(30.0) and stall["ongoing"]
    assert stall["pairs"] == {"agent-agent": [[0, 1]]}


def test_a_stall_that_starts_again_where_it_ended_continues():
    # Halved at t = 15 s, the pace ends the stall there; the plateau at 0.15 stalls again
    # once both windows' lows are 0.15 (t = 20 s), from two windows starting at 10 s,
    # before that end, so it is the same stall.
    detector = StallDetector(horizon=H)
    gaps = []
    for t in np.arange(round(30.0 / DT) + 1) * DT:
        detector.update(float(t), plateau(t) if t < 15.0 else 0.15, SPEEDS, PAIR)
        gaps.append(not detector.stalled)
    assert gaps[round(17.0 / DT)] and not gaps[round(21.0 / DT)]  # not stalled in between
    (stall,) = detector.stalls()
    assert abs(stall["start"] - first_stuck()) <= DT and stall["ongoing"]


def test_every_kind_of_held_pair_is_reported():
    other = Held(obstacles=np.array([[2, 0]]), links=np.array([[1, 3]]))
    (stall,) = feed(StallDetector(horizon=H), plateau, held=lambda t: PAIR if t < 20.0 else other)
    assert stall["kind"] == "agent-agent+agent-obstacle+link"
    assert stall["pairs"] == {"agent-agent": [[0, 1]], "agent-obstacle": [[2, 0]],
                              "link": [[1, 3]]}


def test_an_infinite_error_never_improves():
    (stall,) = feed(StallDetector(horizon=H), lambda t: np.inf, duration=10.0)
    assert stall["start"] == 0.0


def test_times_must_increase_and_the_window_be_positive():
    detector = StallDetector(horizon=H)
    detector.update(1.0, 1.0, SPEEDS, PAIR)
    with pytest.raises(ValueError, match="times must increase"):
        detector.update(1.0, 1.0, SPEEDS, PAIR)
    with pytest.raises(ValueError, match="window must be > 0"):
        StallDetector(window=0.0)
    with pytest.raises(ValueError, match="tolerance must be > 0"):
        StallDetector(horizon=H, tolerance=0.0)
    with pytest.raises(ValueError, match="horizon must be > 0"):
        StallDetector(horizon=-1.0)
    with pytest.raises(ValueError, match="decay_rate must be >= 0"):
        StallDetector(horizon=H, decay_rate=float("nan"))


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
    assert detector.horizon == HORIZON and detector.decay_rate == np.inf
    assert stall_detector(setup, 0.25).decay_rate == 0.25


# ------------------------------------------------- only above tolerance, not driven ----------


def test_a_stall_never_covers_a_time_within_tolerance():
    # Settled at 0.01 (tolerance 0.05), pushed to a flat 0.2 at t = 10 s and held there: the
    # stall starts at 10 s, not at the start of its window, and records the error then.
    def bump(t: float) -> float:
        return 0.01 if t < 10.0 else 0.2

    (stall,) = feed(StallDetector(horizon=H, tolerance=0.05), bump)
    assert abs(stall["start"] - 10.0) <= DT and stall["error"] == 0.2
    # negative control: with the tolerance below 0.01 the window's start is the stall's
    (plain,) = feed(StallDetector(horizon=H, tolerance=0.005), bump)
    assert plain["start"] < 6.0


def test_tracking_moving_leaders_is_not_a_stall():
    # The same plateau while the leaders move until t = 20 s: no stall before two whole
    # windows have passed with them at rest.
    det = StallDetector(horizon=H)
    for t in np.arange(round(35.0 / DT) + 1) * DT:
        det.update(float(t), plateau(float(t)), SPEEDS, PAIR, driven=bool(t < 20.0))
        assert not (det.stalled and t < 30.0 - DT)
    (stall,) = det.stalls()
    assert stall["start"] >= 20.0 - DT and stall["end"] == pytest.approx(35.0)
    # negative control: never driven, the plateau stalls from where it flattened
    (plain,) = feed(StallDetector(horizon=H), plateau)
    assert plain["start"] < 3.0


def test_a_slowly_falling_error_held_at_a_barrier_is_a_stall_and_its_alert_says_so():
    # A cart grid held at a rack from the start, whose error fell from 1.58 to 0.55 over
    # 18 s (0.059 /s) while the linear loop's slowest mode decays at 0.127 /s: the rule
    # flags it (the error falls, at less than half the law's pace), so the alert must not
    # say the error is not improving.
    from sim.video.frames import stall_alert

    rate = np.log(1.58 / 0.55) / 18.0

    def falling(t: float) -> float:
        return float(1.58 * np.exp(-rate * t))

    (stall,) = feed(StallDetector(decay_rate=0.127), falling, duration=20.0)
    assert stall["start"] == 0.0 and stall["ongoing"]
    alert = stall_alert(stall["start"])
    assert alert == ("STALL since 0.0 s: held at a barrier, error falls slower than "
                     "predicted")
    assert "not improving" not in alert
    # negative control: the law predicted no faster than this error falls, no stall
    assert feed(StallDetector(decay_rate=0.05), falling, duration=20.0) == []
