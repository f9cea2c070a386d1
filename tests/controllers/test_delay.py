"""Tests of controllers.delay: the latency margins of eq. (4) against direct eigenvalues."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.delay import (
    consensus_delay_independent,
    delay_margin,
    latency_steps,
    reduced_basis,
    reduced_pair,
)
from controllers.formation import FormationLaw


def circulant(n: int, offsets=(1, 2)) -> np.ndarray:
    return np.array([[i, (i + o) % n] for i in range(n) for o in offsets], np.int64)


def ring_law(n: int = 7, seed: int = 3, factor: float = 1.5) -> FormationLaw:
    """An irregular ring: L_s is neither normal nor circulant."""
    rng = np.random.default_rng(seed)
    beta = np.exp(2j * np.pi * np.arange(n) / n) * (1 + 0.2 * rng.standard_normal(n))
    law = FormationLaw.build(beta, circulant(n))
    return FormationLaw.build(beta, circulant(n), alpha=factor * law.alpha_bound)


def sampled_map(law: FormationLaw, dt: float, substeps: int, k: int, *,
                reduced: bool = True) -> np.ndarray:
    """The ``[p, v, p~]`` map rectform runs with messages ``k`` steps old, written out:
    Euler for p~, pymunk's substeps for p and v (p += v h, then v += a h), and a shift register of
    the sent p~. ``reduced``: p in the coordinates R^H p (the free modes removed)."""
    n, L = law.n, np.asarray(law.L_s)
    d = np.diag(L)
    SH = (np.diag(d) - L).conj().T
    R = reduced_basis(law) if reduced else np.eye(n)
    m = R.shape[1]
    c = (substeps - 1) / (2 * substeps)
    size = m + n + n * (k + 1)
    T = np.zeros((size, size), complex)
    iy, iv = slice(0, m), slice(m, m + n)

    def ip(q: int) -> slice:
        return slice(m + n + q * n, m + 2 * n + q * n)

    U = np.zeros((n, size), complex)  # u = -conj(D) p~_k + S^H p~_{k-K} - v
    U[:, ip(0)] -= np.diag(d.conj())
    U[:, ip(k)] += SH
    U[:, iv] -= np.eye(n)
    Rh = R.conj().T
    T[iy, iy] = np.eye(m)
    T[iy, iv] += dt * Rh
    T[iy] += c * dt * dt * Rh @ U
    T[iv, iv] = np.eye(n)
    T[iv] += dt * U
    T[ip(0), ip(0)] = (1 - dt * law.alpha) * np.eye(n)
    T[ip(0), iy] = dt * L @ R
    for q in range(1, k + 1):
        T[ip(q), ip(q - 1)] = np.eye(n)
    return T


def radius(T: np.ndarray) -> float:
    return float(np.abs(np.linalg.eigvals(T)).max())


def test_latency_steps_rounds_to_the_nearest_step_halves_up():
    assert latency_steps(0.0, 0.01) == 0
    assert latency_steps(0.1, 0.01) == 10  # 0.1 / 0.01 = 10.000000000000002
    assert latency_steps(0.3, 0.1) == 3  # 2.9999999999999996
    assert latency_steps(0.105, 0.01) == 11
    assert latency_steps(0.104, 0.01) == 10
    assert latency_steps(0.004, 0.01) == 0
    assert latency_steps(0.005, 0.01) == 1
    for bad in (-0.1, math.nan, math.inf):
        with pytest.raises(ValueError, match="latency"):
            latency_steps(bad, 0.01)


def test_reduction_keeps_every_root_but_the_double_zero():
    """det Delta(lam) = a^2 det(a I + C - w B) for any lam and tau (Sylvester), and the
    reduced matrix is regular at 0 for every tau: the double root never moves."""
    law = ring_law()
    n, L = law.n, np.asarray(law.L_s)
    D = np.diag(np.diag(L))
    S = D - L
    C, B = reduced_pair(law)
    rng = np.random.default_rng(0)
    for lam, tau in zip(rng.standard_normal(4) + 1j * rng.standard_normal(4),
                        [0.0, 0.3, 0.9, 2.0], strict=True):
        a = (lam**2 + lam) * (lam + law.alpha)
        w = np.exp(-lam * tau)
        full = np.linalg.det(a * np.eye(n) + (D.conj() - w * S.conj().T) @ L)
        reduced = a**2 * np.linalg.det(a * np.eye(n - 2) + C - w * B)
        assert full == pytest.approx(reduced, rel=1e-9)
    at_zero = [np.linalg.det(C - w * B) for w in (1.0,)]
    gram = reduced_basis(law).conj().T @ L.conj().T @ L @ reduced_basis(law)
    assert at_zero[0] == pytest.approx(np.linalg.det(gram), rel=1e-9)
    assert abs(at_zero[0]) > 1e-6
    # negative control: unreduced, 0 is a root of the full matrix at every tau
    assert abs(np.linalg.det(L.conj().T @ L)) < 1e-12


def test_reduced_map_is_the_full_map_without_its_two_free_modes():
    law = ring_law()
    for k in (0, 3):
        full = np.linalg.eigvals(sampled_map(law, 0.01, 10, k, reduced=False))
        red = np.linalg.eigvals(sampled_map(law, 0.01, 10, k))
        near_one = np.sort(np.abs(full - 1))[:2]
        assert near_one.max() < 1e-6  # the free modes: z = 1 twice
        assert radius(sampled_map(law, 0.01, 10, k, reduced=False)) >= 1 - 1e-9
        rest = full[np.argsort(np.abs(full - 1))[2:]]
        # the shift register's roots at 0 are defective (spread ~1e-6): leave them out
        rest, red = rest[np.abs(rest) > 1e-3], red[np.abs(red) > 1e-3]
        assert rest.size == red.size
        for z in red:
            assert np.abs(rest - z).min() < 1e-8


def test_sampled_margin_is_the_last_stable_delay_of_the_map():
    """k* from the crossings agrees with the spectral radius of the map at every k <= k*+1."""
    law = ring_law()
    dt, sub = 0.02, 4
    m = delay_margin(law, dt, sub)
    assert m.steps is not None and m.steps > 3
    assert m.sampled == pytest.approx(m.steps * dt)
    rho = [radius(sampled_map(law, dt, sub, k)) for k in range(m.steps + 2)]
    assert max(rho[: m.steps + 1]) < 1
    assert rho[m.steps + 1] > 1


def test_sampled_margin_tends_to_the_continuous_one():
    law = ring_law()
    tau = delay_margin(law).continuous
    gaps = []
    for dt in (0.02, 0.01, 0.005):
        m = delay_margin(law, dt, 10)
        assert m.continuous == pytest.approx(tau, rel=1e-9)  # the sweep is the same
        gaps.append(abs(m.sampled - tau))
        assert gaps[-1] <= 2 * dt
    assert gaps[-1] < gaps[0]


def test_continuous_margin_is_where_a_root_reaches_the_axis():
    """At tau*, Delta(i omega) is singular; slightly below and above, the rightmost root of
    the delayed loop (sampled finely, 1 ms) is left of and right of the axis."""
    law = ring_law()
    m = delay_margin(law)
    n, L = law.n, np.asarray(law.L_s)
    D = np.diag(np.diag(L))
    lam = 1j * m.frequency
    a = (lam**2 + lam) * (lam + law.alpha)
    delta = a * np.eye(n) + (D.conj() - np.exp(-lam * m.continuous) * (D - L).conj().T) @ L
    sv = np.linalg.svd(delta, compute_uv=False)
    assert sv[-1] < 1e-9 * sv[0]
    fine = delay_margin(law, 0.001, 1)
    assert fine.sampled == pytest.approx(m.continuous, abs=0.003)


def test_higher_alpha_has_a_larger_margin_and_the_law_stays_stable_undelayed():
    taus = [delay_margin(ring_law(factor=f)).continuous for f in (1.2, 2.0, 3.0)]
    assert all(t > 0 for t in taus)
    assert taus == sorted(taus)


def consensus_map(law: FormationLaw, dt: float, k: int) -> np.ndarray:
    """v~_{j+1} = v~_j + dt (A v~_{j-k} - Deg v~_j): delayed neighbours, current self."""
    n = law.n
    A = np.zeros((n, n))
    A[law.comm[:, 0], law.comm[:, 1]] = law.a
    deg = np.diag(A.sum(1))
    T = np.zeros((n * (k + 1), n * (k + 1)))
    T[:n, :n] = np.eye(n) - dt * deg
    T[:n, k * n:(k + 1) * n] += dt * A
    for q in range(1, k + 1):
        T[q * n:(q + 1) * n, (q - 1) * n:q * n] = np.eye(n)
    return T


def test_consensus_with_delayed_neighbours_is_stable_for_every_delay():
    law = ring_law()
    for dt in (0.01, 0.2):
        assert consensus_delay_independent(law, dt)
        for k in (0, 1, 5, 40):
            z = np.linalg.eigvals(consensus_map(law, dt, k))
            z = z[np.argsort(np.abs(z - 1))]
            assert abs(z[0] - 1) < 1e-9  # the consensus mode
            assert np.abs(z[1:]).max() < 1
    # continuous: |i w + d_i| > d_i >= sum_j a_ij |exp(-i w tau)| for w != 0
    deg = np.bincount(law.comm[:, 0], weights=law.a)
    w = np.linspace(1e-3, 50, 500)
    assert np.all(np.abs(1j * w[:, None] + deg[None, :]) > deg[None, :])
    # negative control: beyond dt max d_i = 1 the claim fails for some delay
    dt = 1.4 / deg.max()
    assert not consensus_delay_independent(law, dt)
    worst = max(np.sort(np.abs(np.linalg.eigvals(consensus_map(law, dt, k))))[-2]
                for k in range(1, 8))
    assert worst > 1


def test_leader_follower_margin_matches_its_map():
    beta = np.array([0, 1, 2, 0.5 + 1j, 1.5 + 1j, 1 + 2j])
    sensing = [(2, 0), (2, 1), (3, 0), (3, 1), (4, 2), (4, 3), (5, 3), (5, 4)]
    law = FormationLaw.build(beta, sensing, leaders=[0, 1])
    m = delay_margin(law, 0.02, 4)
    assert math.isfinite(m.continuous) and m.continuous > 0
    assert m.steps is not None
    f = law.followers
    assert reduced_basis(law).shape == (6, f.size)
    rho = [radius(_follower_map(law, 0.02, 4, k)) for k in (m.steps, m.steps + 1)]
    assert rho[0] < 1 < rho[1]


def _follower_map(law: FormationLaw, dt: float, substeps: int, k: int) -> np.ndarray:
    """sampled_map restricted to the followers (the leaders' rows of L_s are 0)."""
    f = law.followers
    L = np.asarray(law.L_s)
    nf = f.size
    d = np.diag(L)[f]
    Lff = L[np.ix_(f, f)]
    SH = (np.diag(d) - Lff).conj().T
    c = (substeps - 1) / (2 * substeps)
    size = nf * (k + 3)
    T = np.zeros((size, size), complex)
    U = np.zeros((nf, size), complex)
    U[:, 2 * nf:3 * nf] -= np.diag(d.conj())
    U[:, (2 + k) * nf:(3 + k) * nf] += SH
    U[:, nf:2 * nf] -= np.eye(nf)
    T[:nf, :nf] = np.eye(nf)
    T[:nf, nf:2 * nf] += dt * np.eye(nf)
    T[:nf] += c * dt * dt * U
    T[nf:2 * nf, nf:2 * nf] = np.eye(nf)
    T[nf:2 * nf] += dt * U
    T[2 * nf:3 * nf, 2 * nf:3 * nf] = (1 - dt * law.alpha) * np.eye(nf)
    T[2 * nf:3 * nf, :nf] = dt * Lff
    for q in range(1, k + 1):
        T[(2 + q) * nf:(3 + q) * nf, (1 + q) * nf:(2 + q) * nf] = np.eye(nf)
    return T


def test_bad_arguments_name_the_field():
    law = ring_law()
    with pytest.raises(ValueError, match="dt"):
        delay_margin(law, -0.01)
    with pytest.raises(ValueError, match="substeps"):
        delay_margin(law, 0.01, 0)


def test_no_sampled_margin_where_its_argument_does_not_hold():
    law = ring_law()
    coarse = delay_margin(law, 0.3, 4)  # dt max_i d_i = 1.2: the consensus claim fails
    assert coarse.sampled is None and coarse.steps is None and "consensus" in coarse.note
    assert coarse.continuous == delay_margin(law).continuous
    comm = np.unique(np.concatenate([law.sensing, law.sensing[:, ::-1]]), axis=0)
    weak = FormationLaw.build(law.beta, law.sensing, comm=comm, a=np.full(len(comm), 0.1),
                              alpha=law.alpha)
    m = delay_margin(weak, 0.5, 4)
    assert m.sampled is None and m.steps == -1 and "unstable without delay" in m.note
    assert radius(sampled_map(weak, 0.5, 4, 0)) > 1
    assert radius(sampled_map(weak, 0.02, 4, 0)) < 1  # negative control
    assert delay_margin(weak, 0.02, 4).note == ""
