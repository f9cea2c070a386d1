"""The braking barrier of the cbf filter (controllers/braking.py, ``barrier: braking``):
from inside its safe set full braking always satisfies its row, the stopping distance bounds
what braking under the hold closes, and a scenario without the bound it plans with is
refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.braking import brake_bound, entry_speed, least_closing, stopping_distance
from controllers.cbf import CbfController, CbfOptions, full_brake
from controllers.dynamics import HoldMap
from controllers.filtering import Rows, speed_polygon, speed_rows


@pytest.mark.parametrize("substeps", [1, 4, 10])
def test_braking_under_the_hold_closes_at_most_the_stopping_distance(substeps):
    rng = np.random.default_rng(substeps)
    dt = 0.01
    for _ in range(200):
        v, a = rng.uniform(0.0, 3.0), rng.uniform(0.2, 5.0)
        # the pair's separation along the normal, braking at a every substep until it opens
        sub = HoldMap(dt / substeps, 1)
        d, rate, closed = 0.0, -v, 0.0
        while rate < 0:
            d, rate = sub(d, rate, a)
            closed = max(closed, -d)
        assert closed <= float(stopping_distance(v, a, dt, substeps)) + 1e-12


@pytest.mark.parametrize("substeps", [1, 4, 10])
def test_from_inside_the_safe_set_full_braking_meets_every_row(substeps):
    rng = np.random.default_rng(7 + substeps)
    dt, clear, k = 0.01, 0.1, 5000
    a = rng.uniform(0.5, 6.0, k)
    v = rng.uniform(0.0, 3.0, k)
    rate = np.where(rng.random(k) < 0.8, -v, v)  # mostly closing, some opening
    edge = rng.random(k) < 0.5  # half of them on the boundary h = 0
    d = clear + stopping_distance(np.maximum(-rate, 0), a, dt, substeps) + rng.exponential(
        0.05, k) * ~edge
    w = least_closing(d, rate, clear, a, dt, substeps)
    assert np.all(w <= a + 1e-9 * a)
    # negative control: a pair just outside the safe set needs more than full braking,
    # and the row asks for at most that (its most)
    closing = edge & (rate < -0.5)
    inside_out = d[closing] - 0.02
    w_out = least_closing(inside_out, rate[closing], clear, a[closing], dt, substeps)
    assert np.allclose(w_out, a[closing])


def test_outside_the_planned_safe_set_the_row_asks_for_the_whole_bound():
    # the barrier plans with a share of the pair's bound (brake_share); a pair past its edge
    # is asked for up to the whole bound, never more
    dt, m, clear, plan, whole = 0.01, 10, 0.1, 1.0, 2.0
    rate = np.array([-1.0, -1.0, -1.0])
    edge = clear + float(stopping_distance(1.0, plan, dt, m))
    d = np.array([edge + 0.05, edge - 0.01, clear - 0.05])
    w = least_closing(d, rate, clear, plan, dt, m, whole)
    assert w[0] <= plan  # inside: the planned share is enough
    assert plan < w[1] <= whole  # past the edge: more than the share
    assert w[2] == whole  # inside r_safe already: the whole bound
    assert np.all(least_closing(d, rate, clear, plan, dt, m) <= plan)  # without: the share


def test_the_row_is_the_least_input_keeping_the_next_sample_and_substeps_clear():
    dt, m, clear, a = 0.01, 10, 0.1, 2.0
    d, rate = np.array([0.5]), np.array([-1.2])
    w = float(least_closing(d, rate, clear, a, dt, m)[0])
    for trial, ok in ((w, True), (w - 1e-3, False)):
        dp, rp = HoldMap(dt, m)(d[0], rate[0], trial)
        h = dp - clear - float(stopping_distance(-rp, a, dt, m))
        assert (h >= -1e-12) == ok


def test_the_brake_bound_is_the_polygons_inradius_and_the_actuators_limit():
    assert brake_bound(2.0, 16, None) == pytest.approx(2.0 * math.cos(math.pi / 16))
    assert brake_bound(2.0, 16, 1.5) == 1.5
    room = 0.4
    v = entry_speed(room, 3.0, 0.01, 10)
    assert float(stopping_distance(v, 3.0, 0.01, 10)) == pytest.approx(room)


def test_full_brake_stops_or_decelerates_at_the_bound():
    v = np.array([1.0 + 0j, 0.001j, 0j])
    u = full_brake(v, 2.0, 0.01)
    assert u[0] == pytest.approx(-2.0)
    assert u[1] == pytest.approx(-0.1j)  # just enough to stop within the step
    assert u[2] == 0


def test_speed_rows_hold_zero_and_forbid_speeding_up_past_the_limit():
    v = np.array([0.5 + 0j, 2.0 + 0j])
    rows = speed_rows(v, 0.01, 1.0, 16, np.arange(2))
    ok = rows.b <= 0  # u = 0 satisfies every row, a . 0 >= b
    assert np.all(ok) and not np.any(rows.soft)
    # agent 1 (2 m/s against a limit of 1) may not push further along +x
    mine = rows.owner == 1
    push = (rows.a[mine] * np.conj(1.0 + 0j)).real >= rows.b[mine]
    assert not np.all(push)


def test_speed_rows_with_u_max_admit_exactly_what_both_polygons_admit():
    rng = np.random.default_rng(3)
    v = rng.normal(0.0, 1.0, 5) + 1j * rng.normal(0.0, 1.0, 5)
    agents = np.arange(5)
    both = Rows.concat(speed_rows(v, 0.01, 1.0, 16, agents), speed_polygon(5, 2.0, 16))
    merged = speed_rows(v, 0.01, 1.0, 16, agents, u_max=2.0)
    assert len(merged.b) == len(both.b) // 2  # one row per side, not two
    u = rng.normal(0.0, 2.0, (2000, 5)) + 1j * rng.normal(0.0, 2.0, (2000, 5))

    def admitted(rows: Rows) -> np.ndarray:
        ok = (rows.a.real * u[:, rows.owner].real + rows.a.imag * u[:, rows.owner].imag
              >= rows.b)
        return np.array([ok[:, rows.owner == k].all(axis=1) for k in agents]).T

    assert np.array_equal(admitted(merged), admitted(both))
    assert 0 < admitted(merged).mean() < 1  # the sample lies on both sides


@pytest.mark.parametrize(("options", "words"), [
    ({"barrier": "braking"}, "u_max"),
    ({"barrier": "brake", "u_max": 2.0}, "barrier"),
    ({"sensing_radius": "auto"}, "'auto' needs barrier: braking and v_max"),
    ({"barrier": "braking", "u_max": 2.0, "v_max": -1.0}, "v_max"),
    ({"barrier": "braking", "u_max": 2.0, "brake_share": 0}, r"brake_share = 0: must be a "
     r"number in \(0, 1\]"),
    ({"barrier": "braking", "u_max": 2.0, "brake_share": 1.5}, "brake_share = 1.5"),
    ({"barrier": "braking", "u_max": 2.0, "brake_share": True}, "brake_share = True"),
    ({"barrier": "braking", "u_max": 2.0, "brake_share": "half"}, "brake_share = 'half'"),
])
def test_bad_braking_options_are_named(options, words):
    with pytest.raises(ValueError, match=words):
        CbfOptions(**options)


def test_the_default_barrier_is_the_hocbf():
    assert CbfOptions().barrier == "hocbf" and CbfController().options.v_max is None
    assert CbfOptions().brake_share == 0.5
