"""The sparse checks of eq. (4) against the dense reference (controllers/spectrum.py)."""

from __future__ import annotations

import numpy as np
import pytest

import controllers.formation as formation
from controllers.formation import FormationLaw
from controllers.graph import GraphError, two_roots
from controllers.laplacian import (
    check_formation,
    complex_weights,
    predicted_formation,
    sensing_laplacian,
    sparse_sensing_laplacian,
)
from controllers.spectrum import kernel_threshold, settling_rate, spectrum


def random_two_rooted(rng: np.random.Generator, n: int) -> np.ndarray:
    """Each non-root senses 2 or 3 earlier nodes of a random order; roots sense nobody."""
    order = rng.permutation(n)
    rows = []
    for k in range(2, n):
        m = int(rng.integers(2, min(3, k) + 1))
        rows += [[order[k], j] for j in rng.choice(order[:k], m, replace=False)]
    return np.unique(np.array(rows, np.int64), axis=0)


def directed_grid(cols: int) -> np.ndarray:
    """swarm_100's pattern on a cols x cols grid: each agent senses its left and lower
    neighbours (the first row its two left ones, the first column the two below); roots 0, 1.
    2-rooted, with sigma_3 shrinking exponentially in cols."""
    rows = []
    for y in range(cols):
        for x in range(cols):
            i = y * cols + x
            if y == 0 and x >= 2:
                rows += [[i, i - 1], [i, i - 2]]
            elif y > 0 and x == 0:
                rows += [[i, i - cols], [i, i - cols + 1]]
            elif y > 0:
                rows += [[i, i - 1], [i, i - cols]]
    return np.array(sorted(rows), np.int64)


def basis(beta: np.ndarray) -> np.ndarray:
    return np.column_stack([np.ones(beta.size), beta])


@pytest.mark.parametrize("seed", range(6))
def test_sparse_sigma_3_and_bound_agree_with_dense(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(10, 201))
    sensing = random_two_rooted(rng, n)
    beta = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    s = complex_weights(beta, sensing, rng)
    dense = spectrum(sensing_laplacian(n, sensing, s), basis(beta))
    sparse = spectrum(sparse_sensing_laplacian(n, sensing, s), basis(beta))
    assert (dense.method, sparse.method) == ("dense", "sparse")
    assert sparse.sigma_low == pytest.approx(dense.sigma_low, rel=1e-7)
    # certified: never below the exact value, and tight to a percent
    assert dense.sigma_max <= sparse.sigma_max <= 1.01 * dense.sigma_max
    assert sparse.resolved and dense.resolved


def test_sparse_sigma_min_of_followers_agrees_with_dense():
    rng = np.random.default_rng(9)
    n = 120
    sensing = random_two_rooted(rng, n)
    beta = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    s = complex_weights(beta, sensing, rng)
    roots = two_roots(n, sensing)
    assert roots is not None
    f = np.setdiff1d(np.arange(n), roots)
    dense = spectrum(sensing_laplacian(n, sensing, s)[np.ix_(f, f)])
    sparse = spectrum(sparse_sensing_laplacian(n, sensing, s)[f][:, f])
    assert dense.kernel == sparse.kernel == 0
    assert dense.sigma_max <= sparse.sigma_max <= 1.01 * dense.sigma_max
    assert sparse.sigma_low == pytest.approx(dense.sigma_low, rel=1e-7)


def test_sparse_and_dense_refuse_degenerate_weights_alike():
    rng = np.random.default_rng(4)
    n = 60
    sensing = random_two_rooted(rng, n)
    beta = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    s = complex_weights(beta, sensing, rng)
    check_formation(n, sensing, sparse_sensing_laplacian(n, sensing, s), beta)  # control
    s[sensing[:, 0] == sensing[-1, 0]] = 0  # one agent's row vanishes: ker grows to 3
    with pytest.raises(GraphError, match="ker L_s has dimension 3"):
        check_formation(n, sensing, sensing_laplacian(n, sensing, s), beta)
    with pytest.raises(GraphError, match=r"ker L_s is larger than span\{1, beta\}"):
        check_formation(n, sensing, sparse_sensing_laplacian(n, sensing, s), beta)


def test_sparse_refuses_graph_that_is_not_2_rooted():
    rng = np.random.default_rng(5)
    n = 40
    sensing = random_two_rooted(rng, n)
    cut = np.unique(sensing[:, 0])[-1]
    rows = sensing[sensing[:, 0] != cut]  # one more node that senses nobody: 3 roots
    beta = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    s = complex_weights(beta, rows, rng)
    with pytest.raises(GraphError, match="not 2-rooted"):
        check_formation(n, rows, sparse_sensing_laplacian(n, rows, s), beta)
    assert spectrum(sparse_sensing_laplacian(n, rows, s), basis(beta)).sigma_low < 1e-12


def test_ill_conditioned_2_rooted_graph_refused_at_large_n_with_sigma_3():
    cols = 60  # 3,600 agents, sparse path; 2-rooted (the forced roots 0 and 1)
    n = cols * cols
    sensing = directed_grid(cols)
    k = np.arange(n)
    beta = (k % cols) * 1.2 + 1j * (k // cols) * 1.2
    assert two_roots(n, sensing) == (0, 1)
    with pytest.raises(GraphError) as err:
        FormationLaw.build(beta, sensing)
    text = str(err.value)
    assert "the graph is 2-rooted" in text and "sigma_3(L_s) = " in text
    assert "better-conditioned sensing graph" in text
    # negative control: the same pattern at 10 x 10 is resolved (sigma_3 = 1.5e-3)
    small = directed_grid(10)
    law = FormationLaw.build((k[:100] % 10) * 1.2 + 1j * (k[:100] // 10) * 1.2, small)
    assert law.spectrum.sigma_low == pytest.approx(1.5e-3, rel=0.05)


def test_law_sparse_path_matches_dense(monkeypatch):
    """The same law through the sparse path: the same alpha bound (to the certificate's
    slack), consensus weights, final formation and followers' targets."""
    rng = np.random.default_rng(2)
    n = 80
    sensing = random_two_rooted(rng, n)
    beta = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    comm = np.unique(np.array([[i, (i + 1) % n] for i in range(n)]
                              + [[i, (i + 7) % n] for i in range(0, n, 3)]), axis=0)
    a = rng.uniform(0.5, 2.0, len(comm))
    roots = two_roots(n, sensing)
    assert roots is not None
    state = [rng.standard_normal(n) + 1j * rng.standard_normal(n) for _ in range(4)]
    p_l = np.array([0.0, 3 + 1j])

    def laws() -> tuple[FormationLaw, FormationLaw]:
        return (FormationLaw.build(beta, sensing, comm=comm, a=a, rng=np.random.default_rng(1)),
                FormationLaw.build(beta, sensing, comm=comm, a=a, leaders=roots,
                                   rng=np.random.default_rng(1)))

    def outcome(law: FormationLaw, lf: FormationLaw) -> list:
        return [law.dense, law.alpha_bound, law.spectrum.sigma_low, law.consensus_weights,
                predicted_formation(*state, law.L_c if law.dense else law.sparse_L_c, beta),
                lf.follower_formation(p_l), lf.spectrum.sigma_low, lf.alpha_bound]

    dense = outcome(*laws())
    monkeypatch.setattr(formation, "DENSE_MAX", 10)
    sparse = outcome(*laws())
    assert dense[0] and not sparse[0]
    assert dense[1] <= sparse[1] <= 1.01 * dense[1]
    assert sparse[2] == pytest.approx(dense[2], rel=1e-7)
    np.testing.assert_allclose(sparse[3], dense[3], rtol=1e-10)
    np.testing.assert_allclose(sparse[4], dense[4], rtol=1e-9)
    np.testing.assert_allclose(sparse[5], dense[5], rtol=1e-9, atol=1e-12)
    assert sparse[6] == pytest.approx(dense[6], rel=1e-7)
    assert dense[7] <= sparse[7] <= 1.01 * dense[7]


def test_threshold_and_settling_rate():
    assert kernel_threshold(10, 2.0) == kernel_threshold(100, 2.0) == 100 * 2.0 * 2.0**-52
    assert kernel_threshold(10_000, 2.0) == 100 * kernel_threshold(100, 2.0)
    # small sigma: the slow root of lambda^3 + (1 + a) lambda^2 + a lambda + sigma^2
    assert settling_rate(3.0, 1e-3) == pytest.approx(1e-6 / 3.0, rel=1e-5)
    rate = settling_rate(2.0, 0.7)
    roots = np.roots([1, 3.0, 2.0, 0.49])
    assert rate == pytest.approx(-roots.real.max()) and 0 < rate < 2.0
    assert settling_rate(2.0, 0.0) == pytest.approx(0.0, abs=1e-12)
