"""Tests of controllers.laplacian (paper §2.1, eq. 4; docs/paper.md §3 and §6)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.linalg as sla

from controllers.graph import GraphError, explain_two_roots, two_roots
from controllers.laplacian import (
    alpha_bound,
    check_formation,
    closed_loop_matrix,
    communication_laplacian,
    complex_weights,
    fit_formation,
    kernel_dimension,
    left_null_vector,
    predicted_formation,
    sensing_laplacian,
)

S2, S3 = np.sqrt(2.0), np.sqrt(3.0)
SQUARE = np.array([0, 1, 1 + 1j, 1j])
SQUARE_SENSING = np.array([[2, 0], [2, 1], [3, 1], [3, 2]])
HEX = 2 * np.exp(1j * np.pi * np.arange(6) / 3)
CUT_VERTEX = np.array([[2, 0], [2, 1], [3, 2], [3, 4], [4, 2], [4, 3], [5, 3], [5, 4]])


def circulant(n: int, offsets=(1, 2)) -> np.ndarray:
    """N_i+ = {i + o mod n : o in offsets}, sorted rows."""
    rows = [[i, (i + o) % n] for i in range(n) for o in offsets]
    return np.array(sorted(rows), np.int64)


HEX_SENSING = circulant(6)


def random_two_rooted(rng: np.random.Generator, n: int) -> np.ndarray:
    """A random 2-rooted sensing graph: each non-root senses >= 2 earlier nodes (in a random
    order), plus extra edges (the roots may get 2 in-neighbours too)."""
    order = rng.permutation(n)
    rows = []
    for k in range(2, n):
        m = int(rng.integers(2, min(4, k) + 1))
        rows += [[order[k], j] for j in rng.choice(order[:k], m, replace=False)]
    for k in range(2, n):  # extra edges into non-roots keep 2-rootedness
        if rng.random() < 0.3:
            rows.append([order[k], int(rng.choice(np.delete(np.arange(n), order[k])))])
    if rng.random() < 0.5:  # roots sense two others
        for r in order[:2]:
            rows += [[r, j] for j in rng.choice(np.delete(np.arange(n), r), 2, replace=False)]
    return np.unique(np.array(rows, np.int64), axis=0)


def random_beta(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.standard_normal(n) + 1j * rng.standard_normal(n)


def laplacian_of(beta, sensing, rng=None, normalise=True):
    s = complex_weights(beta, sensing, rng, normalise=normalise)
    return sensing_laplacian(len(beta), sensing, s)


def ref_two_roots(n: int, edges) -> list[tuple[int, int]]:
    """Every 2-root pair, straight from the definition (plain BFS, no scipy)."""
    outs: dict[int, set[int]] = {q: set() for q in range(n)}
    for i, j in edges:
        outs[int(j)].add(int(i))  # i senses j: information j -> i

    def reach(starts, removed):
        seen = {r for r in starts if r != removed}
        stack = list(seen)
        while stack:
            u = stack.pop()
            for w in outs[u] - seen:
                if w != removed:
                    seen.add(w)
                    stack.append(w)
        return seen

    every = set(range(n))
    return [
        q
        for q in itertools.combinations(range(n), 2)
        if all(reach(q, x) >= every - {x} for x in range(n))
    ]


def random_digraph(rng: np.random.Generator, n: int) -> np.ndarray:
    """In-degrees in {0, 2, 3, 4}; half the graphs are two loosely joined clusters, so both
    2-rooted and not 2-rooted graphs (with and without surplus roots) are common."""
    group = rng.integers(0, 2, n) if rng.random() < 0.5 else np.zeros(n, int)
    rows = []
    for i in range(n):
        m = min(int(rng.choice([0, 2, 3, 4], p=[0.3, 0.45, 0.2, 0.05])), n - 1)
        m = 0 if m == 1 else m
        others = np.delete(np.arange(n), i)
        w = np.where(group[others] == group[i], 1.0, 0.03)
        rows += [[i, j] for j in rng.choice(others, m, replace=False, p=w / w.sum())]
    return np.array(sorted(rows), np.int64).reshape(-1, 2)


# ---------------------------------------------------------------------------------------
# docs/paper.md §6 worked values
# ---------------------------------------------------------------------------------------


def test_square_example_unnormalised():
    L = laplacian_of(SQUARE, SQUARE_SENSING, normalise=False)
    np.testing.assert_array_equal(L[2], [1j, -1 - 1j, 1, 0])
    np.testing.assert_array_equal(L[3], [0, -1, 1 - 1j, 1j])
    np.testing.assert_array_equal(L[:2], 0)
    assert np.linalg.matrix_rank(L) == 2
    assert kernel_dimension(L) == 2
    ev = np.linalg.eigvalsh(L.conj().T @ L)
    np.testing.assert_allclose(ev, [0, 0, 4 - 2 * S2, 4 + 2 * S2], atol=1e-12)
    assert alpha_bound(L) == pytest.approx(2.160531, abs=1e-6)
    assert two_roots(4, SQUARE_SENSING) == (0, 1)
    check_formation(4, SQUARE_SENSING, L)


def test_hexagon_example_normalised():
    s = complex_weights(HEX, HEX_SENSING)
    np.testing.assert_allclose(np.bincount(HEX_SENSING[:, 0], np.abs(s)), 1.0)
    L = sensing_laplacian(6, HEX_SENSING, s)
    sv = np.linalg.svd(L, compute_uv=False)
    np.testing.assert_allclose(sv, [3 - S3, 3 - S3, (3 - S3) / 2, (3 - S3) / 2, 0, 0], atol=1e-12)
    assert alpha_bound(L) == pytest.approx(0.862973, abs=1e-6)
    check_formation(6, HEX_SENSING, L)


def test_cut_vertex_refused_naming_node_2():
    beta = np.exp(1j * np.arange(6))
    L = laplacian_of(beta, CUT_VERTEX)
    assert kernel_dimension(L) == 3
    assert two_roots(6, CUT_VERTEX) is None
    with pytest.raises(GraphError, match="removing node 2 cuts nodes 3, 4, 5 off") as err:
        check_formation(6, CUT_VERTEX, L)
    assert "roots {0, 1}" in str(err.value)
    assert "ker L_s has dimension 3" in str(err.value)


def test_one_in_neighbour_refused():
    sensing = [[2, 0], [2, 1], [3, 2]]
    with pytest.raises(
        GraphError,
        match=r"node 3 has exactly one sensing in-neighbour \(2\); a node needs 0 \(root\) or >= 2",
    ):
        complex_weights(SQUARE, sensing)


def test_coincident_beta_refused():
    beta = np.array([0, 1, 2, 1j, 1, 3])
    with pytest.raises(GraphError, match="beta points 1 and 4 coincide"):
        complex_weights(beta, circulant(6))


def test_degenerate_weights_kernel_message():
    # a 2-rooted graph whose weights on row 3 are zeroed: the kernel grows to 3
    s = complex_weights(SQUARE, SQUARE_SENSING)
    s[SQUARE_SENSING[:, 0] == 3] = 0
    L = sensing_laplacian(4, SQUARE_SENSING, s)
    with pytest.raises(
        GraphError, match=r"ker L_s has dimension 3, expected 2 \(span\{1, beta\}\)"
    ):
        check_formation(4, SQUARE_SENSING, L)


# ---------------------------------------------------------------------------------------
# Weights, L_s and 2-rootedness on random graphs
# ---------------------------------------------------------------------------------------


def test_random_two_rooted_kernel_is_span_1_beta():
    rng = np.random.default_rng(11)
    for _ in range(40):
        n = int(rng.integers(4, 13))
        sensing = random_two_rooted(rng, n)
        beta = random_beta(rng, n)
        s = complex_weights(beta, sensing, rng)
        np.testing.assert_allclose(
            np.bincount(sensing[:, 0], np.abs(s), n)[np.bincount(sensing[:, 0], minlength=n) > 0],
            1.0,
        )
        L = sensing_laplacian(n, sensing, s)
        np.testing.assert_allclose(L @ np.ones(n), 0, atol=1e-12)
        np.testing.assert_allclose(L @ beta, 0, atol=1e-12)
        assert kernel_dimension(L) == 2
        assert np.linalg.matrix_rank(L) == n - 2
        pair = two_roots(n, sensing)
        assert pair is not None and pair in ref_two_roots(n, sensing)
        check_formation(n, sensing, L)


def test_weights_are_deterministic_from_rng():
    rng = np.random.default_rng(3)
    sensing = random_two_rooted(rng, 9)
    beta = random_beta(rng, 9)
    s1 = complex_weights(beta, sensing, np.random.default_rng(5))
    s2 = complex_weights(beta, sensing, np.random.default_rng(5))
    np.testing.assert_array_equal(s1, s2)


def test_two_roots_matches_definition_and_rank():
    """Graph theory == brute-force definition == generic rank test, on random digraphs."""
    rng = np.random.default_rng(0)
    n_rooted = n_subtle = 0
    for _ in range(300):
        n = int(rng.integers(3, 9))
        sensing = random_digraph(rng, n)
        pair = two_roots(n, sensing)
        ref = ref_two_roots(n, sensing)
        assert (pair is None) == (not ref)
        assert pair is None or pair in ref
        assert (explain_two_roots(n, sensing) is None) == (pair is not None)
        L = laplacian_of(random_beta(rng, n), sensing, rng)
        assert (kernel_dimension(L) == 2) == (pair is not None)
        n_rooted += pair is not None
        n_subtle += (
            pair is None and np.count_nonzero(np.bincount(sensing[:, 0], minlength=n) < 2) <= 2
        )
    assert 150 < n_rooted < 270  # both outcomes are well represented
    assert n_subtle > 25  # not 2-rooted although at most 2 nodes have < 2 in-neighbours


def test_forced_roots_and_too_many_roots():
    # nodes 0 and 1 sense nobody: they must be the roots
    assert two_roots(4, SQUARE_SENSING) == (0, 1)
    # three agents sensing nobody
    sensing = [[3, 0], [3, 1], [4, 1], [4, 2]]
    assert two_roots(5, sensing) is None
    assert "nodes 0, 1, 2 sense nobody" in explain_two_roots(5, sensing)
    # strongly connected circulant: no forced roots, the search finds a pair
    assert two_roots(50, circulant(50)) == (0, 1)


def test_not_two_rooted_without_forced_roots_is_explained():
    # two circulant rings {0..5}, {6..11} joined only through node 0: removing 0 cuts ring 2
    ring1 = circulant(6)
    ring2 = circulant(6) + 6
    bridge = np.array([[6, 0]])
    sensing = np.concatenate([ring1, ring2, bridge])
    sensing = np.unique(sensing, axis=0)
    assert two_roots(12, sensing) is None
    assert not ref_two_roots(12, sensing)
    msg = explain_two_roots(12, sensing)
    assert msg.startswith("sensing graph is not 2-rooted")
    assert "best pair" in msg


# ---------------------------------------------------------------------------------------
# Communication graph
# ---------------------------------------------------------------------------------------


def test_left_null_vector_directed():
    rng = np.random.default_rng(2)
    n = 7
    comm = np.array([[i, (i + 1) % n] for i in range(n)] + [[0, 3], [5, 2]])
    L_c = communication_laplacian(n, comm, rng.uniform(0.5, 2.0, len(comm)))
    c = left_null_vector(L_c)
    np.testing.assert_allclose(c @ L_c, 0, atol=1e-12)
    assert c.sum() == pytest.approx(1.0)
    assert np.all(c > 0)


def test_left_null_vector_refuses_two_groups():
    comm = np.array([[0, 1], [1, 0], [2, 3], [3, 2]])
    L_c = communication_laplacian(4, comm, np.ones(4))
    with pytest.raises(GraphError, match=r"no spanning tree.*\{0, 1\} and \{2, 3\}"):
        left_null_vector(L_c)


def test_communication_weights_must_be_positive():
    with pytest.raises(ValueError, match=r"a\[1\] = 0.0"):
        communication_laplacian(3, [[0, 1], [1, 2]], [1.0, 0.0])


# ---------------------------------------------------------------------------------------
# Linear closed loop: stability bound, zero eigenvalues, final formation
# ---------------------------------------------------------------------------------------


def _hexagon():
    L_s = laplacian_of(HEX, HEX_SENSING)
    comm = np.unique(np.concatenate([HEX_SENSING, HEX_SENSING[:, ::-1]]), axis=0)
    return L_s, communication_laplacian(6, comm, np.ones(len(comm)))


def _random_system(seed: int, n: int = 8):
    """A random 2-rooted system whose slowest mode is not too slow (sigma_{n-2} > 0.1, so
    expm over the settling time stays accurate)."""
    rng = np.random.default_rng(seed)
    while True:
        sensing = random_two_rooted(rng, n)
        beta = random_beta(rng, n)
        L_s = laplacian_of(beta, sensing, rng)
        if np.linalg.svd(L_s, compute_uv=False)[-3] > 0.1:
            break
    comm = np.array([[i, (i + 1) % n] for i in range(n)] + [[0, n // 2]])  # directed ring
    L_c = communication_laplacian(n, comm, rng.uniform(0.5, 2.0, len(comm)))
    return rng, beta, L_s, L_c


ZERO = 1e-6  # |lambda| below this is a zero eigenvalue (Jordan splitting is ~1e-8)


@pytest.mark.parametrize("system", ["hexagon", "random"])
def test_alpha_bound_is_sharp_and_zero_eigenvalues(system):
    """K_1 ([p, v, p~] block): eigenvalue 0 exactly twice, semisimple (ker L_s).

    Full 4n matrix: eigenvalue 0 has algebraic multiplicity 3 (K_1's two plus -L_c's one)
    but geometric multiplicity 2: rank A = 4n - 2, rank A^2 = 4n - 3. The 2x2 Jordan block
    is the drift p ~ vbar t 1 (v~ = 1 feeds v -> 1 -> p = t 1, and 1 is in ker L_s).
    """
    L_s, L_c = _hexagon() if system == "hexagon" else _random_system(4)[2:]
    n = L_s.shape[0]
    bound = alpha_bound(L_s)
    for factor, stable in [(0.999, False), (1.001, True)]:
        A = closed_loop_matrix(L_s, L_c, factor * bound)
        K1 = A[: 3 * n, : 3 * n]
        ev1 = np.linalg.eigvals(K1)
        ev = np.linalg.eigvals(A)
        zero1, zero = np.abs(ev1) < ZERO, np.abs(ev) < ZERO
        assert zero1.sum() == 2
        assert zero.sum() == 3
        assert np.min(np.abs(ev[~zero])) > 1e-4  # well separated from the zero cluster
        assert (ev1[~zero1].real.max() < 0) == stable
        assert (ev[~zero].real.max() < 0) == stable
        assert np.linalg.matrix_rank(K1, tol=1e-9) == 3 * n - 2
        assert np.linalg.matrix_rank(A, tol=1e-9) == 4 * n - 2
        assert np.linalg.matrix_rank(A @ A, tol=1e-9) == 4 * n - 3
        assert np.linalg.matrix_rank(A @ A @ A, tol=1e-9) == 4 * n - 3


def test_paper_plus_L_c_diverges():
    L_s, L_c = _hexagon()
    A = closed_loop_matrix(L_s, L_c, 1.5 * alpha_bound(L_s))
    n = 6
    A[3 * n :, 3 * n :] = L_c  # as printed in the paper
    assert np.linalg.eigvals(A).real.max() > 1.0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_integrated_loop_reaches_predicted_formation(seed):
    """expm of the 4n system, directed weighted comm graph, p~(0) != 0, v~(0) spread."""
    rng, beta, L_s, L_c = _random_system(seed)
    n = beta.size
    alpha = 1.5 * alpha_bound(L_s)
    A = closed_loop_matrix(L_s, L_c, alpha)
    x0 = 3 * (rng.standard_normal(4 * n) + 1j * rng.standard_normal(4 * n))
    p0, v0, pt0, vt0 = x0.reshape(4, n)
    w1, w2, vbar = predicted_formation(p0, v0, pt0, vt0, L_c, beta)
    nonzero = np.linalg.eigvals(A)
    rate = -nonzero[np.abs(nonzero) > ZERO].real.max()
    T = 40.0 / rate
    xT = sla.expm(A * T) @ x0
    np.testing.assert_allclose(xT[:n] - vbar * T, w1 * beta + w2, atol=1e-6)
    np.testing.assert_allclose(xT[n : 2 * n], vbar, atol=1e-6)
    np.testing.assert_allclose(xT[3 * n :], vbar, atol=1e-6)
    np.testing.assert_allclose(xT[2 * n : 3 * n], 0, atol=1e-6)
    # p~(0) has no influence on the final formation (left null vectors [u^H, u^H, 0, .])
    x1 = x0.copy()
    x1[2 * n : 3 * n] = 0
    xT1 = sla.expm(A * T) @ x1
    np.testing.assert_allclose(xT1[:n], xT[:n], atol=1e-6)


def test_invariant_u_h_p_plus_v():
    """d/dt u^H (p + v) = u^H v~ for u in ker L_s, whatever p~ is."""
    rng, beta, L_s, L_c = _random_system(7)
    n = beta.size
    A = closed_loop_matrix(L_s, L_c, 1.5 * alpha_bound(L_s))
    x = rng.standard_normal(4 * n) + 1j * rng.standard_normal(4 * n)
    dx = A @ x
    for u in (np.ones(n), beta):
        lhs = u.conj() @ (dx[:n] + dx[n : 2 * n])
        assert lhs == pytest.approx(u.conj() @ x[3 * n :], abs=1e-12)


# ---------------------------------------------------------------------------------------
# fit_formation
# ---------------------------------------------------------------------------------------


def test_fit_formation_exact_and_batched():
    rng = np.random.default_rng(5)
    w1, w2 = 2.0 - 0.5j, 1.0 + 3.0j
    p = w1 * HEX + w2
    f1, f2, err = fit_formation(p, HEX)
    assert f1 == pytest.approx(w1) and f2 == pytest.approx(w2) and err < 1e-12
    noise = 0.1 * (rng.standard_normal((5, 6)) + 1j * rng.standard_normal((5, 6)))
    P = p + noise
    F1, F2, E = fit_formation(P, HEX)
    assert F1.shape == F2.shape == E.shape == (5,)
    for t in range(5):
        g1, g2, e = fit_formation(P[t], HEX)
        assert F1[t] == pytest.approx(g1) and F2[t] == pytest.approx(g2)
        B = np.column_stack([HEX, np.ones(6)])
        proj = B @ np.linalg.lstsq(B, P[t], rcond=None)[0]
        ref = np.linalg.norm(P[t] - proj) / np.linalg.norm(proj - P[t].mean())
        assert e == pytest.approx(ref) == E[t]


def test_fit_formation_is_the_numpy_norm_and_mean_bit_for_bit():
    # the fit spells np.linalg.norm and p.mean out (they cost more than the arithmetic at
    # small n); the trajectories' formation errors must not move by a bit
    rng = np.random.default_rng(11)
    for n in (3, 10, 101):
        beta = np.exp(2j * np.pi * np.arange(n) / n) * (1 + 0.3 * rng.random(n))
        P = 1.3 * beta + rng.standard_normal((50, n)) + 1j * rng.standard_normal((50, n))
        B = np.column_stack([beta, np.ones(n)])
        for p in (P, P[0]):
            w = p @ np.linalg.pinv(B).T
            proj = w @ B.T
            mean = p.mean(axis=-1, keepdims=True)
            ref = np.linalg.norm(p - proj, axis=-1) / np.linalg.norm(proj - mean, axis=-1)
            w1, w2, err = fit_formation(p, beta)
            assert np.array_equal(w1, w[..., 0]) and np.array_equal(w2, w[..., 1])
            assert np.array_equal(err, ref) and np.shape(err) == np.shape(ref)


def test_fit_formation_collapsed():
    beta = HEX
    _, _, err = fit_formation(np.full(6, 1 + 1j), beta)
    assert err == 0.0
    # orthogonal to span{1, beta}: no formation at all
    q = np.exp(2j * np.pi * 2 * np.arange(6) / 6)  # orthogonal to 1 and to HEX
    _, _, err = fit_formation(q, beta)
    assert np.isinf(err)


def test_alpha_bound_matches_lambda_max():
    rng = np.random.default_rng(8)
    L = rng.standard_normal((5, 5)) + 1j * rng.standard_normal((5, 5))
    lam = np.linalg.eigvalsh(L.conj().T @ L).max()
    assert alpha_bound(L) == pytest.approx((np.sqrt(1 + 4 * lam) - 1) / 2)
