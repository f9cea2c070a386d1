"""Tests for controllers/switching.py and controllers/avoidance.py (eq. 5, docs/paper.md §4
and §6)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.avoidance import (
    Repulsion,
    avoidance_control,
    check_mu1,
    dtheta_dd,
    mu1_auto,
    mu3_bound,
    repulsion,
    theta,
)
from controllers.switching import sgn_eps, switched_term

# Any warning (RuntimeWarning from tan, 0/0, overflow, ...) fails the test.
pytestmark = pytest.mark.filterwarnings("error")

R_A_IN, R_A_OUT = 0.1, 0.6
MU1 = 4.039191  # docs/paper.md §6
DELTA = 1e-3
# docs/paper.md §6 prints 6 decimals: compare to half a unit of the last printed digit.
PRINTED = 5e-7


def test_spec_values_theta():
    assert theta(0.35, R_A_IN, R_A_OUT, MU1) == pytest.approx(0.220659, abs=PRINTED)
    assert dtheta_dd(0.35, R_A_IN, R_A_OUT, MU1) == pytest.approx(-2.017863, rel=1e-6)
    assert mu1_auto(R_A_IN, R_A_OUT) == pytest.approx(MU1, abs=PRINTED)
    # the unrounded mu1_auto gives the same values
    mu = mu1_auto(R_A_IN, R_A_OUT)
    assert theta(0.35, R_A_IN, R_A_OUT, mu) == pytest.approx(0.220659, abs=PRINTED)
    assert dtheta_dd(0.35, R_A_IN, R_A_OUT, mu) == pytest.approx(-2.017863, rel=1e-6)


def test_spec_values_sgn():
    assert complex(sgn_eps(3 + 4j)) == pytest.approx(0.6 + 0.8j, abs=1e-15)
    assert complex(sgn_eps(0)) == 0
    assert complex(sgn_eps(0j, 0.2)) == 0
    assert complex(sgn_eps(0.1j, 0.2)) == pytest.approx(0.5j, abs=1e-15)
    # outside the layer the boundary-layer sgn is the paper's sgn
    assert complex(sgn_eps(3 + 4j, 0.2)) == pytest.approx(0.6 + 0.8j, abs=1e-15)


def test_sgn_vectorized_and_bounded():
    rng = np.random.default_rng(0)
    z = rng.normal(size=50) + 1j * rng.normal(size=50)
    z[::7] = 0
    for eps in (0.0, 0.5, 3.0):
        s = sgn_eps(z, eps)
        assert s.shape == z.shape
        assert np.all(np.abs(s) <= 1 + 1e-15)
        assert np.all(s[z == 0] == 0)
        nz = z != 0
        np.testing.assert_allclose(np.angle(s[nz]), np.angle(z[nz]), atol=1e-12)
    np.testing.assert_allclose(np.abs(sgn_eps(z, 0.0)[z != 0]), 1.0)


def test_sgn_rejects_bad_eps():
    with pytest.raises(ValueError, match="eps"):
        sgn_eps(1j, -0.1)
    with pytest.raises(ValueError, match="eps"):
        sgn_eps(1j, np.nan)


def test_switched_term():
    u_f = np.array([3 + 4j, 0, 1j, 2])
    z = np.array([1j, -2, 0, 0.05])
    out = switched_term(u_f, 1.0, z, 0.0)
    np.testing.assert_allclose(out, [6j, -1, 0, 3])
    out = switched_term(u_f, 1.0, z, 0.1)
    np.testing.assert_allclose(out, [6j, -1, 0, 1.5])
    with pytest.raises(ValueError, match="mu"):
        switched_term(u_f, -1.0, z)


def test_check_mu1():
    upper = np.pi / (2 * (R_A_OUT**2 - R_A_IN**2))
    check_mu1(R_A_IN, R_A_OUT, MU1)
    check_mu1(R_A_IN, R_A_OUT, 0.999999 * upper)
    for mu in (0.0, -1.0, upper, 1.01 * upper, np.nan, np.inf):
        with pytest.raises(ValueError, match=r"4\.48799"):
            check_mu1(R_A_IN, R_A_OUT, mu)
    for r, R in ((0.0, 0.6), (-0.1, 0.6), (0.6, 0.6), (0.7, 0.6)):
        with pytest.raises(ValueError, match="r_a < R_a"):
            check_mu1(r, R, 1.0)
    with pytest.raises(ValueError):
        theta(0.3, R_A_IN, R_A_OUT, 5.0)
    with pytest.raises(ValueError, match="delta"):
        dtheta_dd(0.3, R_A_IN, R_A_OUT, MU1, delta=0.0)
    with pytest.raises(ValueError, match="delta"):
        dtheta_dd(0.3, R_A_IN, R_A_OUT, MU1, delta=0.5)
    with pytest.raises(ValueError, match="r_a < R_a"):
        mu1_auto(0.6, 0.1)


def test_mu1_auto_valid_for_other_regions():
    for r, R in ((0.05, 0.3), (1.0, 2.0), (0.2, 10.0)):
        mu = mu1_auto(r, R)
        check_mu1(r, R, mu)
        assert mu == pytest.approx(0.9 * np.pi / (2 * (R**2 - r**2)))


def test_derivative_matches_finite_differences():
    d = np.linspace(R_A_IN + 0.01, R_A_OUT - 0.005, 200)
    h = 1e-6
    fd = (theta(d + h, R_A_IN, R_A_OUT, MU1) - theta(d - h, R_A_IN, R_A_OUT, MU1)) / (2 * h)
    np.testing.assert_allclose(dtheta_dd(d, R_A_IN, R_A_OUT, MU1, DELTA), fd, rtol=1e-5)


def test_theta_shape():
    d = np.linspace(R_A_IN, R_A_OUT, 2001)[1:-1]
    th = theta(d, R_A_IN, R_A_OUT, MU1)
    dth = dtheta_dd(d, R_A_IN, R_A_OUT, MU1, 1e-6)
    assert np.all(np.isfinite(th)) and np.all(th > 0)
    assert np.all(np.diff(th) < 0)  # decreasing
    assert np.all(dth < 0)
    # pole at r_a and below (including penetration d < 0, where s = d^2 > r_a^2)
    assert theta(R_A_IN, R_A_IN, R_A_OUT, MU1) == np.inf
    assert np.all(theta([-0.5, -0.35, 0.0, 0.05], R_A_IN, R_A_OUT, MU1) == np.inf)
    assert theta(np.nextafter(R_A_IN, 1), R_A_IN, R_A_OUT, MU1) > 1e8
    assert theta(R_A_IN + 1e-9, R_A_IN, R_A_OUT, MU1) > theta(R_A_IN + 1e-6, R_A_IN, R_A_OUT, MU1)
    # Theta = Theta' = 0 at R_a, continuous from inside
    assert theta(R_A_OUT, R_A_IN, R_A_OUT, MU1) == 0
    assert np.all(theta([R_A_OUT, 0.7, 5.0], R_A_IN, R_A_OUT, MU1) == 0)
    assert np.all(dtheta_dd([R_A_OUT, 0.7, 5.0], R_A_IN, R_A_OUT, MU1) == 0)
    for h in (1e-4, 1e-8):
        assert 0 < theta(R_A_OUT - h, R_A_IN, R_A_OUT, MU1) < 10 * h
        assert -10 * h**0.4 < dtheta_dd(R_A_OUT - h, R_A_IN, R_A_OUT, MU1) < 0


def test_derivative_clamped_below_r_a():
    at_clamp = dtheta_dd(R_A_IN + DELTA, R_A_IN, R_A_OUT, MU1, DELTA)
    assert np.isfinite(at_clamp) and at_clamp < 0
    d = np.array([-1.0, -0.35, 0.0, 0.05, R_A_IN, R_A_IN + DELTA / 2])
    np.testing.assert_array_equal(dtheta_dd(d, R_A_IN, R_A_OUT, MU1, DELTA), at_clamp)


def test_scalar_and_array_outputs():
    assert isinstance(theta(0.3, R_A_IN, R_A_OUT, MU1), float)
    assert isinstance(dtheta_dd(0.3, R_A_IN, R_A_OUT, MU1), float)
    out = theta(np.full((2, 3), 0.3), R_A_IN, R_A_OUT, MU1)
    assert out.shape == (2, 3)
    assert np.isnan(theta(np.nan, R_A_IN, R_A_OUT, MU1))
    assert np.isnan(dtheta_dd(np.nan, R_A_IN, R_A_OUT, MU1))


def _rep(n, i, j, d, nij, **kw):
    return repulsion(n, i, j, d, nij, R_A_IN, R_A_OUT, MU1, DELTA, **kw)


@pytest.mark.parametrize("d", [0.2, 0.35, 0.59])
def test_two_agents_pushed_apart(d):
    n01 = np.exp(0.7j)  # d sd_01 / d p_0
    r = _rep(2, [0], [1], [d], [n01])
    assert isinstance(r, Repulsion)
    coef = r.G[0] / n01
    assert coef.real > 0 and abs(coef.imag) < 1e-12 * abs(coef)
    assert coef.real == pytest.approx(-dtheta_dd(d, R_A_IN, R_A_OUT, MU1, DELTA))
    np.testing.assert_allclose(r.G[1], -r.G[0])
    assert r.active.tolist() == [True, True]
    assert r.pair_active.tolist() == [True]
    assert r.violations == 0 and r.obstacle_violations == 0


def test_pairs_beyond_R_a_contribute_nothing():
    r = _rep(3, [0, 1], [1, 2], [R_A_OUT, 2.0], [1.0, 1j])
    np.testing.assert_array_equal(r.G, 0)
    assert not r.active.any() and not r.pair_active.any()
    # a third, far agent is untouched by an active pair
    r = _rep(3, [0, 1], [1, 2], [0.3, 2.0], [1.0, 1j])
    assert r.active.tolist() == [True, True, False]
    assert r.G[2] == 0


@pytest.mark.parametrize("d", [R_A_IN, 0.05, 0.0, -0.2])
def test_violation_counted_and_still_pushes(d):
    n01 = -1j
    r = _rep(2, [0], [1], [d], [n01])
    assert r.violations == 1
    coef = r.G[0] / n01
    assert np.isfinite(coef) and coef.real > 0 and abs(coef.imag) < 1e-12 * abs(coef)
    np.testing.assert_allclose(r.G[1], -r.G[0])
    u = avoidance_control(np.zeros(2), r.G, 5.0)
    np.testing.assert_allclose(u, [5 * n01, -5 * n01])


def test_obstacles():
    r = _rep(
        3,
        [],
        [],
        [],
        [],
        obs_i=[0, 0, 2, 1],
        obs_d=[0.3, 0.05, 0.9, 0.6],
        obs_n=[1.0, 1j, -1.0, 1j],
    )
    assert r.violations == 0 and r.obstacle_violations == 1
    assert r.obstacle_active.tolist() == [True, True, False, False]
    assert r.active.tolist() == [True, False, False]
    g = -dtheta_dd(np.array([0.3, 0.05]), R_A_IN, R_A_OUT, MU1, DELTA)
    np.testing.assert_allclose(r.G, [g[0] + 1j * g[1], 0, 0])
    with pytest.raises(ValueError, match="together"):
        _rep(1, [], [], [], [], obs_i=[0])


def _naive_G(n, i, j, d, nij, oi, od, on):
    G = np.zeros(n, complex)
    for k in range(len(d)):
        if d[k] < R_A_OUT:
            g = dtheta_dd(d[k], R_A_IN, R_A_OUT, MU1, DELTA)
            G[i[k]] -= g * nij[k]
            G[j[k]] += g * nij[k]  # d sd / d p_j = -n_ij
    for k in range(len(od)):
        if od[k] < R_A_OUT:
            G[oi[k]] -= dtheta_dd(od[k], R_A_IN, R_A_OUT, MU1, DELTA) * on[k]
    return G


@pytest.mark.parametrize("seed", range(5))
def test_bincount_equals_naive_loop(seed):
    rng = np.random.default_rng(seed)
    n = 12
    i, j = np.triu_indices(n, 1)
    keep = rng.random(len(i)) < 0.6
    i, j = i[keep], j[keep]
    d = rng.uniform(-0.3, 1.0, len(i))
    nij = np.exp(2j * np.pi * rng.random(len(i)))
    k = 15
    oi = rng.integers(0, n, k)
    od = rng.uniform(-0.3, 1.0, k)
    on = np.exp(2j * np.pi * rng.random(k))
    r = _rep(n, i, j, d, nij, obs_i=oi, obs_d=od, obs_n=on)
    np.testing.assert_allclose(r.G, _naive_G(n, i, j, d, nij, oi, od, on), rtol=1e-12)
    assert r.violations == int(np.sum(d <= R_A_IN))
    assert r.obstacle_violations == int(np.sum(od <= R_A_IN))
    act = np.zeros(n, bool)
    act[i[d < R_A_OUT]] = True
    act[j[d < R_A_OUT]] = True
    act[oi[od < R_A_OUT]] = True
    np.testing.assert_array_equal(r.active, act)


def test_empty_and_bad_inputs():
    r = _rep(4, [], [], [], [])
    np.testing.assert_array_equal(r.G, np.zeros(4))
    assert r.G.shape == (4,) and r.active.shape == (4,)
    with pytest.raises(ValueError, match="length"):
        _rep(2, [0], [1], [0.3, 0.4], [1.0])
    with pytest.raises(ValueError, match="range"):
        _rep(2, [0], [2], [0.3], [1.0])
    with pytest.raises(ValueError, match="finite"):
        _rep(2, [0], [1], [np.nan], [1.0])


def test_avoidance_control():
    u_f = np.array([3 + 4j, 1.0, 2j])
    G = np.array([1j, 0, 0.1])
    np.testing.assert_allclose(avoidance_control(u_f, G, 2.0), [7j, 0, 4])
    np.testing.assert_allclose(avoidance_control(u_f, G, 2.0, eps=0.2), [7j, 0, 2])


def test_mu3_bound():
    assert mu3_bound(1.99, R_A_IN, R_A_OUT) == pytest.approx(1.99**2 / 2.0)
    np.testing.assert_allclose(mu3_bound([0.0, 1.0], 0.1, 0.6), [0.0, 0.5])
    with pytest.raises(ValueError):
        mu3_bound(1.0, 0.6, 0.1)


def _head_on_min_gap(v_n, mu3, eps=0.0, dt=1e-4):
    """Two agents closing at v_n along x with u_f = 0 (1D, semi-implicit Euler)."""
    x = np.array([0.0, R_A_OUT + 0.01])
    v = np.array([v_n / 2, -v_n / 2])
    gap = x[1] - x[0]
    for _ in range(100_000):
        r = _rep(2, [0], [1], [x[1] - x[0]], [-1.0])  # n_01 = -1: sd grows as p_0 moves left
        v = v + dt * avoidance_control(np.zeros(2), r.G, mu3, eps).real
        x = x + dt * v
        gap = min(gap, x[1] - x[0])
        if v[1] - v[0] > 0:
            break
    return gap


def test_head_on_gap_closed_form():
    """docs/paper.md §4: with eps = 0 a head-on pair keeps a gap R_a - v_n^2 / (4 mu3) (tight)."""
    v_n = 1.99
    for mu3 in (5.0, 10.0):
        bound = R_A_OUT - v_n**2 / (4 * mu3)
        gap = _head_on_min_gap(v_n, mu3)
        assert gap >= bound - 2e-4
        assert gap == pytest.approx(bound, abs=2e-4)
    m = mu3_bound(v_n, R_A_IN, R_A_OUT)
    assert _head_on_min_gap(v_n, 1.05 * m) > R_A_IN
    assert _head_on_min_gap(v_n, 0.95 * m) < R_A_IN


def test_cancellation_is_zero_for_a_symmetric_squeeze_and_one_for_a_single_neighbour():
    from controllers.avoidance import cancellation, repulsion
    r_a, R_a, mu1 = 0.1, 0.6, 4.0
    # agent 1 between agents 0 and 2 at equal distances; agent 3 alone
    i, j = np.array([0, 1]), np.array([1, 2])
    d, n = np.array([0.3, 0.3]), np.array([-1 + 0j, -1 + 0j])
    G = repulsion(4, i, j, d, n, r_a, R_a, mu1).G
    ratio = cancellation(G, i, j, d, r_a, R_a, mu1)
    assert ratio[1] == 0.0
    assert ratio[0] == pytest.approx(1.0) and ratio[2] == pytest.approx(1.0)
    assert np.isnan(ratio[3])
    # the negative control: agent 2 moved out of R_a, agent 1's sum is its one term
    d2 = np.array([0.3, 0.9])
    G2 = repulsion(4, i, j, d2, n, r_a, R_a, mu1).G
    assert cancellation(G2, i, j, d2, r_a, R_a, mu1)[1] == pytest.approx(1.0)
