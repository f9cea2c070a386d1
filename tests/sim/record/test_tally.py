"""The compiled per-step tally equals the numpy definitions in sim.record.metrics."""

from __future__ import annotations

import numpy as np
import pytest

from sim.record.metrics import agreement, closing_speed
from sim.record.tally import split, tally


def _pairs(rng: np.random.Generator, n: int, m: int, second: int
           ) -> tuple[np.ndarray, np.ndarray]:
    """m distinct sorted pairs (i, j) with i < n, j < second (j > i when second == n)."""
    keys = set()
    while len(keys) < m:
        i, j = int(rng.integers(n)), int(rng.integers(second))
        if second != n or i < j:
            keys.add((i, j))
    rows = np.array(sorted(keys), np.int64).reshape(-1, 2)
    return rows[:, 0], rows[:, 1]


def _step(*args: object) -> tuple:
    """One step of the in-place tally into fresh storage (dt = 1), as a tuple: the six values
    of its series column, the compared pairs, the worst entry speeds, the pairs inside now,
    sum |a|^2 / n, max |a|, and the largest |v| and its agent."""
    series, acc = np.full((7, 1), np.nan), np.zeros(8)
    now, now_obs, *_ = split(tally(series, acc, 0, 0.0, 1.0, *args))
    assert series[0, 0] == 0.0
    return (*series[1:, 0], int(acc[0]), acc[1], acc[2], now, now_obs, acc[3], acc[4],
            acc[5], int(acc[6]))


def _reference(pi, pj, pd, pn, oi, ok, od, on, ld, ci, cj, cd, coi, cok, cod, v, a, prev,
               R_a, R_m, inside, inside_obs):
    """The per-step metrics as StepRecorder computed them with numpy."""
    n = len(v)
    gap, cnt = agreement(pi, pj, pd, ci, cj, cd)
    ogap, ocnt = agreement(oi, ok, od, coi, cok, cod)
    sel = pd < R_a
    keys = pi[sel] * n + pj[sel]
    new = ~np.isin(keys, inside)
    dv = (v[pi[sel]] - v[pj[sel]])[new]
    worst = float(closing_speed(pn[sel][new], dv).max(initial=0.0))
    sel_o = od < R_a
    okeys = ok[sel_o] * n + oi[sel_o]
    new_o = ~np.isin(okeys, inside_obs)
    worst_o = float(closing_speed(on[sel_o][new_o], v[oi[sel_o]][new_o]).max(initial=0.0))
    return (pd.min(initial=np.inf), od.min(initial=np.inf), cd.min(initial=np.inf),
            cod.min(initial=np.inf), ld.max(initial=-np.inf), max(gap, ogap), cnt + ocnt,
            worst, worst_o, keys, okeys, np.abs(a - prev), ld >= R_m,
            float(np.sum(np.abs(a) ** 2)), float(np.abs(a).max(initial=0.0)),
            float(np.abs(v).max()), int(np.argmax(np.abs(v))))


@pytest.mark.parametrize("seed", range(6))
def test_tally_matches_the_numpy_definitions(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, k = 12, 3
    pi, pj = _pairs(rng, n, 30, n)
    oi, ok = _pairs(rng, n, 20, k)
    # pymunk's pairs: a subset of the controllers' plus some of its own
    take = rng.random(len(pi)) < 0.6
    ci, cj = pi[take], pj[take]
    otake = rng.random(len(oi)) < 0.6
    coi, cok = oi[otake], ok[otake]
    pd = rng.uniform(-0.1, 1.0, len(pi))
    cd = pd[take] + 1e-12 * rng.standard_normal(len(ci))
    od = rng.uniform(-0.1, 1.0, len(oi))
    cod = od[otake] + 1e-12 * rng.standard_normal(len(coi))
    unit = np.exp(1j * rng.uniform(0, 2 * np.pi, len(pi)))
    ounit = np.exp(1j * rng.uniform(0, 2 * np.pi, len(oi)))
    ld = rng.uniform(3.0, 6.5, 20)
    v = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    a = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    prev = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    # pairs already inside before this step: half of the current ones
    inside = np.sort((pi * n + pj)[(pd < 0.6) & (rng.random(len(pi)) < 0.5)])
    inside_obs = np.sort((ok * n + oi)[(od < 0.6) & (rng.random(len(oi)) < 0.5)])
    tv, lost = np.zeros(n), np.zeros(len(ld), bool)
    got = _step(pi, pj, pd, unit, oi, ok, od, ounit, ld, ci, cj, cd, coi, cok, cod, v, a,
                prev, tv, lost, 0.6, 6.0, inside, inside_obs)
    want = _reference(pi, pj, pd, unit, oi, ok, od, ounit, ld, ci, cj, cd, coi, cok, cod, v,
                      a, prev, 0.6, 6.0, inside, inside_obs)
    for x, y in zip(got[:9], want[:9], strict=True):
        assert x == y
    assert got[6] > 0 and got[7] > 0 and got[8] > 0  # every path was taken
    np.testing.assert_array_equal(got[9], np.sort(want[9]))
    np.testing.assert_array_equal(got[10], np.sort(want[10]))
    np.testing.assert_array_equal(tv, want[11])
    np.testing.assert_array_equal(lost, want[12])
    assert got[11:] == (want[13] * 1.0 / n, *want[14:])


@pytest.mark.parametrize("n", [1, 7, 8, 9, 130, 300, 1001])
def test_effort_sums_like_numpy(n: int) -> None:
    # np.sum adds pairwise (8 partial sums, blocks of 128): the tally must add alike
    rng = np.random.default_rng(n)
    a = (rng.standard_normal(n) + 1j * rng.standard_normal(n)) * np.exp(rng.uniform(-3, 3, n))
    empty_i, empty_f, empty_c = np.zeros(0, np.int64), np.zeros(0), np.zeros(0, complex)
    got = _step(empty_i, empty_i, empty_f, empty_c, empty_i, empty_i, empty_f, empty_c,
                empty_f, empty_i, empty_i, empty_f, empty_i, empty_i, empty_f,
                np.zeros(n, complex), a, empty_c, np.zeros(n), np.zeros(0, bool), 0.6, 6.0,
                empty_i, empty_i)
    assert got[11] == float(np.sum(np.abs(a) ** 2)) * 1.0 / n
    assert got[12] == float(np.abs(a).max())


def test_first_step_has_no_total_variation_and_empty_sets_give_the_initials() -> None:
    empty_i, empty_f = np.zeros(0, np.int64), np.zeros(0)
    empty_c = np.zeros(0, complex)
    tv = np.zeros(2)
    got = _step(empty_i, empty_i, empty_f, empty_c, empty_i, empty_i, empty_f, empty_c,
                empty_f, empty_i, empty_i, empty_f, empty_i, empty_i, empty_f,
                np.ones(2, complex), np.ones(2, complex), empty_c, tv, np.zeros(0, bool),
                0.6, 6.0, empty_i, empty_i)
    assert got[:9] == (np.inf, np.inf, np.inf, np.inf, -np.inf, 0.0, 0, 0.0, 0.0)
    assert got[11:13] == (2.0 / 2, 1.0)
    assert got[13:] == (1.0, 0)  # two agents as fast: the first, as np.argmax picks
    assert not tv.any()



def test_steps_fill_their_columns_and_keep_the_running_totals() -> None:
    # StepRecorder's storage over steps: column k of the series, the totals as Python kept
    # them (added, largest), and nothing past the last step taken
    rng = np.random.default_rng(3)
    n = 5
    pi, pj = _pairs(rng, n, 6, n)
    empty_i, empty_f, empty_c = np.zeros(0, np.int64), np.zeros(0), np.zeros(0, complex)
    series, acc = np.full((7, 4), np.nan), np.zeros(8)
    prev, inside = empty_c, empty_i
    totals = [0.0] * 5
    peak = (0.0, 0, 0.0)  # the largest |v|, its agent and time, as StepRecorder kept them
    for k in range(3):
        pd, unit = rng.uniform(-0.1, 1.0, len(pi)), np.exp(1j * rng.uniform(0, 6.3, len(pi)))
        args = (pi, pj, pd, unit, empty_i, empty_i, empty_f, empty_c, rng.uniform(3, 6.5, 4),
                pi, pj, pd + 1e-9, empty_i, empty_i, empty_f,
                rng.standard_normal(n) + 1j * rng.standard_normal(n),
                rng.standard_normal(n) + 1j * rng.standard_normal(n), prev)
        want = _step(*args, np.zeros(n), np.zeros(4, bool), 0.6, 6.0, inside, empty_i)
        now, *_ = split(tally(series, acc, k, 0.1 * k, 0.01, *args, np.zeros(n),
                              np.zeros(4, bool), 0.6, 6.0, inside, empty_i))
        assert series[0, k] == 0.1 * k and tuple(series[1:, k]) == want[:6]
        np.testing.assert_array_equal(now, want[9])
        totals[0] += want[6]
        totals[1], totals[2] = max(totals[1], want[7]), max(totals[2], want[8])
        totals[3] += want[11] * n * 0.01 / n  # want[11] is sum |a|^2 / n at dt = 1
        totals[4] = max(totals[4], want[12])
        if want[13] > peak[0]:
            peak = (want[13], want[14], 0.1 * k)
        assert acc[[0, 1, 2, 4]].tolist() == [totals[q] for q in (0, 1, 2, 4)]
        assert tuple(acc[5:]) == peak
        assert acc[3] == pytest.approx(totals[3], rel=1e-15)
        prev, inside = args[16], now
    assert totals[0] > 0 and totals[1] > 0  # compared pairs and an entry were seen
    assert np.isnan(series[:, 3]).all()  # the step not yet taken
