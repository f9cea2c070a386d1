"""Tests for controllers/connectivity.py (eq. 7, docs/paper.md §4 and §6)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.connectivity import (
    MU2_FRACTION,
    Attraction,
    attraction,
    check_mu2,
    dlambda_dd,
    lam,
    maintenance_control,
    mu2_auto,
    mu4_bound,
)

# Any warning (RuntimeWarning from tan, 0/0, overflow, ...) fails the test.
pytestmark = pytest.mark.filterwarnings("error")

R_M_IN, R_M_OUT = 4.5, 6.0
MU2 = 0.0996334  # docs/paper.md §6
DELTA = 1e-3
PRINTED = 5e-7  # half a unit of docs/paper.md §6's last printed digit


def test_spec_values_lambda():
    assert lam(5.25, R_M_IN, R_M_OUT, MU2) == pytest.approx(47.867054, rel=1e-6)
    assert dlambda_dd(5.25, R_M_IN, R_M_OUT, MU2) == pytest.approx(238.231426, rel=1e-6)
    mu = mu2_auto(R_M_IN, R_M_OUT)
    assert lam(5.25, R_M_IN, R_M_OUT, mu) == pytest.approx(47.867054, rel=1e-6)
    assert dlambda_dd(5.25, R_M_IN, R_M_OUT, mu) == pytest.approx(238.231426, rel=1e-6)


def test_mu2_auto_factor_reproduces_spec():
    upper = np.pi / (2 * (R_M_OUT**2 - R_M_IN**2))
    assert MU2_FRACTION == 0.999
    assert mu2_auto(R_M_IN, R_M_OUT) == pytest.approx(MU2, abs=PRINTED)
    assert abs(0.9 * upper - MU2) > 1e-3  # mu1's factor would not reproduce it


def test_check_mu2():
    upper = np.pi / (2 * (R_M_OUT**2 - R_M_IN**2))
    check_mu2(R_M_IN, R_M_OUT, MU2)
    for mu in (0.0, -0.1, upper, 2 * upper, np.nan):
        with pytest.raises(ValueError, match=r"0\.0997331"):
            check_mu2(R_M_IN, R_M_OUT, mu)
    for r, R in ((0.0, 6.0), (6.0, 6.0), (7.0, 6.0)):
        with pytest.raises(ValueError, match="r_m < R_m"):
            check_mu2(r, R, 0.01)
    with pytest.raises(ValueError, match="delta"):
        dlambda_dd(5.0, R_M_IN, R_M_OUT, MU2, delta=0.0)
    with pytest.raises(ValueError, match="delta"):
        dlambda_dd(5.0, R_M_IN, R_M_OUT, MU2, delta=2.0)
    for r, R in ((1.0, 2.0), (0.5, 10.0)):
        check_mu2(r, R, mu2_auto(r, R))


def test_derivative_matches_finite_differences():
    d = np.linspace(R_M_IN + 0.01, R_M_OUT - 0.01, 200)
    h = 1e-6
    fd = (lam(d + h, R_M_IN, R_M_OUT, MU2) - lam(d - h, R_M_IN, R_M_OUT, MU2)) / (2 * h)
    np.testing.assert_allclose(dlambda_dd(d, R_M_IN, R_M_OUT, MU2, DELTA), fd, rtol=1e-5)


def test_lambda_shape():
    d = np.linspace(R_M_IN, R_M_OUT, 2001)[1:-1]
    la = lam(d, R_M_IN, R_M_OUT, MU2)
    dla = dlambda_dd(d, R_M_IN, R_M_OUT, MU2, 1e-6)
    assert np.all(np.isfinite(la)) and np.all(la > 0)
    assert np.all(np.diff(la) > 0)  # increasing
    assert np.all(dla > 0)
    # zero with zero slope at r_m (and below, including penetration)
    assert lam(R_M_IN, R_M_IN, R_M_OUT, MU2) == 0
    assert np.all(lam([-1.0, 0.0, 3.0, R_M_IN], R_M_IN, R_M_OUT, MU2) == 0)
    assert np.all(dlambda_dd([-1.0, 0.0, 3.0, R_M_IN], R_M_IN, R_M_OUT, MU2) == 0)
    for h in (1e-3, 1e-6):
        assert 0 < lam(R_M_IN + h, R_M_IN, R_M_OUT, MU2) < 1e3 * h**2
        assert 0 < dlambda_dd(R_M_IN + h, R_M_IN, R_M_OUT, MU2) < 1e3 * h
    # pole at R_m
    assert lam(R_M_OUT, R_M_IN, R_M_OUT, MU2) == np.inf
    assert np.all(lam([R_M_OUT, 7.0, 100.0], R_M_IN, R_M_OUT, MU2) == np.inf)
    assert lam(np.nextafter(R_M_OUT, 0), R_M_IN, R_M_OUT, MU2) > 1e12


def test_derivative_clamped_beyond_R_m():
    at_clamp = dlambda_dd(R_M_OUT - DELTA, R_M_IN, R_M_OUT, MU2, DELTA)
    assert np.isfinite(at_clamp) and at_clamp > 0
    d = np.array([R_M_OUT - DELTA / 2, R_M_OUT, 7.0, 1e3])
    np.testing.assert_array_equal(dlambda_dd(d, R_M_IN, R_M_OUT, MU2, DELTA), at_clamp)


def test_scalar_and_array_outputs():
    assert isinstance(lam(5.0, R_M_IN, R_M_OUT, MU2), float)
    assert isinstance(dlambda_dd(5.0, R_M_IN, R_M_OUT, MU2), float)
    assert lam(np.full((3, 2), 5.0), R_M_IN, R_M_OUT, MU2).shape == (3, 2)
    assert np.isnan(lam(np.nan, R_M_IN, R_M_OUT, MU2))
    assert np.isnan(dlambda_dd(np.nan, R_M_IN, R_M_OUT, MU2))


def _att(n, i, j, d, nij):
    return attraction(n, i, j, d, nij, R_M_IN, R_M_OUT, MU2, DELTA)


@pytest.mark.parametrize("d", [4.6, 5.25, 5.99])
def test_two_agents_pulled_together(d):
    n01 = np.exp(-2.1j)  # d sd_01 / d p_0: direction away from agent 1
    a = _att(2, [0], [1], [d], [n01])
    assert isinstance(a, Attraction)
    coef = a.zeta[0] / (-n01)  # toward the neighbour
    assert coef.real > 0 and abs(coef.imag) < 1e-12 * abs(coef)
    assert coef.real == pytest.approx(dlambda_dd(d, R_M_IN, R_M_OUT, MU2, DELTA))
    np.testing.assert_allclose(a.zeta[1], -a.zeta[0])
    assert a.active.tolist() == [True, True]
    assert a.violations == 0


def test_links_inside_r_m_contribute_nothing():
    a = _att(3, [0, 1], [1, 2], [R_M_IN, 1.0], [1.0, 1j])
    np.testing.assert_array_equal(a.zeta, 0)
    assert not a.active.any() and not a.pair_active.any()
    a = _att(3, [0, 1], [1, 2], [5.0, 1.0], [1.0, 1j])
    assert a.active.tolist() == [True, True, False]


@pytest.mark.parametrize("d", [R_M_OUT, 6.5, 50.0])
def test_lost_link_counted_and_still_pulls(d):
    n01 = 1j
    a = _att(2, [0], [1], [d], [n01])
    assert a.violations == 1
    coef = a.zeta[0] / (-n01)
    assert np.isfinite(coef) and coef.real > 0
    u = maintenance_control(np.zeros(2), a.zeta, 1.0)
    np.testing.assert_allclose(u, [-n01, n01])


@pytest.mark.parametrize("seed", range(5))
def test_bincount_equals_naive_loop(seed):
    rng = np.random.default_rng(seed)
    n = 10
    i, j = np.triu_indices(n, 1)
    keep = rng.random(len(i)) < 0.5
    i, j = i[keep], j[keep]
    d = rng.uniform(3.0, 7.0, len(i))
    nij = np.exp(2j * np.pi * rng.random(len(i)))
    zeta = np.zeros(n, complex)
    for k in range(len(d)):
        if d[k] > R_M_IN:
            g = dlambda_dd(d[k], R_M_IN, R_M_OUT, MU2, DELTA)
            zeta[i[k]] -= g * nij[k]
            zeta[j[k]] += g * nij[k]
    a = _att(n, i, j, d, nij)
    np.testing.assert_allclose(a.zeta, zeta, rtol=1e-12)
    assert a.violations == int(np.sum(d >= R_M_OUT))
    act = np.zeros(n, bool)
    act[i[d > R_M_IN]] = True
    act[j[d > R_M_IN]] = True
    np.testing.assert_array_equal(a.active, act)


def test_empty_and_bad_inputs():
    a = _att(3, [], [], [], [])
    assert a.zeta.shape == (3,) and not a.zeta.any() and a.violations == 0
    with pytest.raises(ValueError, match="length"):
        _att(2, [0, 1], [1], [5.0], [1.0])
    with pytest.raises(ValueError, match="range"):
        _att(2, [-1], [1], [5.0], [1.0])


def test_maintenance_control():
    u_f = np.array([3 + 4j, 1.0, 2j])
    zeta = np.array([-1j, 0, 0.1])
    np.testing.assert_allclose(maintenance_control(u_f, zeta, 1.0), [-6j, 0, 3])
    np.testing.assert_allclose(maintenance_control(u_f, zeta, 1.0, eps=0.2), [-6j, 0, 1.5])


def test_mu4_bound():
    assert mu4_bound(1.5, R_M_IN, R_M_OUT) == pytest.approx(1.5**2 / 6.0)
    with pytest.raises(ValueError):
        mu4_bound(1.0, 6.0, 4.5)
