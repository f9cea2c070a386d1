"""Tests of controllers.formation (eq. 4; docs/paper.md §3)."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest
import scipy.linalg as sla

from controllers.formation import (
    AUTO_ALPHA_FACTOR,
    FormationLaw,
    LocalAgent,
    formation_rates,
    leader_tracking,
    local_rates,
)
from controllers.graph import GraphError
from controllers.laplacian import (
    alpha_bound,
    closed_loop_matrix,
    complex_weights,
    sensing_laplacian,
)

HEX = 2 * np.exp(1j * np.pi * np.arange(6) / 3)
HEX_SENSING = np.array(sorted([[i, (i + o) % 6] for i in range(6) for o in (1, 2)]))
SQUARE = np.array([0, 1, 1 + 1j, 1j])
SQUARE_SENSING = np.array([[2, 0], [2, 1], [3, 1], [3, 2]])


def random_two_rooted(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(sensing, roots): each non-root senses >= 2 earlier nodes in a random order, plus
    extra edges; with probability 1/2 the roots sense two agents as well."""
    order = rng.permutation(n)
    rows = []
    for k in range(2, n):
        m = int(rng.integers(2, min(4, k) + 1))
        rows += [[order[k], j] for j in rng.choice(order[:k], m, replace=False)]
        if rng.random() < 0.3:
            rows.append([order[k], int(rng.choice(np.delete(np.arange(n), order[k])))])
    if rng.random() < 0.5:
        for r in order[:2]:
            rows += [[r, j] for j in rng.choice(np.delete(np.arange(n), r), 2, replace=False)]
    return np.unique(np.array(rows, np.int64), axis=0), np.sort(order[:2])


def random_state(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    return [rng.standard_normal(n) + 1j * rng.standard_normal(n) for _ in range(4)]


def random_law(seed: int, leader_follower: bool) -> FormationLaw:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 16))
    sensing, roots = random_two_rooted(rng, n)
    beta = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    if rng.random() < 0.5:
        comm, a = None, None  # undirected closure of sensing
    else:  # directed ring plus chords, random weights
        extra = [[int(i), int(j)] for i, j in rng.integers(0, n, (n, 2)) if i != j]
        comm = np.unique(np.array([[i, (i + 1) % n] for i in range(n)] + extra), axis=0)
        a = rng.uniform(0.2, 3.0, len(comm))
    leaders = roots if leader_follower else ()
    return FormationLaw.build(beta, sensing, comm=comm, a=a, leaders=leaders, rng=rng)


@functools.cache
def settling_law(seed: int) -> FormationLaw:
    """A random leader-follower law with n >= 8 whose slowest follower mode is not too slow
    (sigma_min(L_ff) > 0.05), so that expm over the settling time stays fast and accurate."""
    for k in range(1000 * seed, 1000 * seed + 1000):
        law = random_law(k, leader_follower=True)
        if law.n >= 8 and np.linalg.svd(law.L_ff, compute_uv=False)[-1] > 0.05:
            return law
    raise AssertionError("no well-conditioned law found")


def rate_matrix(law: FormationLaw) -> np.ndarray:
    """The (complex-linear) map x -> dx/dt of [p, v, p~, v~] under formation_rates."""
    n = law.n
    M = np.zeros((4 * n, 4 * n), complex)
    for k in range(4 * n):
        x = np.zeros(4 * n, complex)
        x[k] = 1.0
        p, v, pt, vt = x.reshape(4, n)
        u, dpt, dvt = formation_rates(law, p, v, pt, vt)
        M[:, k] = np.concatenate([v, u, dpt, dvt])
    return M


# ---------------------------------------------------------------------------------------
# Construction
# ---------------------------------------------------------------------------------------


def test_build_hexagon_defaults():
    rng = np.random.default_rng(0)
    perm = rng.permutation(len(HEX_SENSING))
    law = FormationLaw.build(HEX, HEX_SENSING[perm])
    np.testing.assert_array_equal(law.sensing, HEX_SENSING)  # stored sorted
    np.testing.assert_allclose(law.s, complex_weights(HEX, HEX_SENSING))
    assert law.alpha_bound == pytest.approx(0.862973, abs=1e-6)
    assert law.alpha == pytest.approx(AUTO_ALPHA_FACTOR * law.alpha_bound)
    assert law.alpha == pytest.approx(1.2945, abs=1e-4)  # docs/paper.md §7
    closure = np.unique(np.concatenate([HEX_SENSING, HEX_SENSING[:, ::-1]]), axis=0)
    np.testing.assert_array_equal(law.comm, closure)
    np.testing.assert_array_equal(law.a, 1.0)
    np.testing.assert_allclose(law.L_s, sensing_laplacian(6, HEX_SENSING, law.s))
    np.testing.assert_allclose(law.L_c @ np.ones(6), 0)
    assert law.leaders.size == 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        law.alpha = 2.0
    with pytest.raises(ValueError):
        law.s[0] = 0


def test_build_explicit_alpha_and_unnormalised():
    law = FormationLaw.build(SQUARE, SQUARE_SENSING, alpha=3.0, normalise=False)
    assert law.alpha == 3.0
    np.testing.assert_array_equal(law.L_s[2], [1j, -1 - 1j, 1, 0])
    assert law.alpha_bound == pytest.approx(2.160531, abs=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"alpha": 0.5}, ValueError, r"alpha = 0.5 must exceed the stability bound 0\.862973"),
        ({"alpha": 0.8629729104375978}, ValueError, r"bound 0\.862973.*'auto' gives 1\.294459"),
        ({"alpha": "fast"}, ValueError, "number or 'auto'"),
        ({"comm": [[0, 1], [1, 0]]}, GraphError, "no spanning tree"),
        ({"comm": [[0, 1], [1, 2]], "a": [1.0, -1.0]}, ValueError, r"a\[1\] = -1"),
        ({"comm": [[0, 1], [1, 2]], "a": [1.0]}, ValueError, "1 communication weights for 2"),
        ({"comm": [[0, 0]]}, ValueError, "self loop"),
        ({"leaders": [0]}, GraphError, "at least 2 leaders"),
        ({"leaders": [0, 9]}, ValueError, r"node ids in \[0, 6\)"),
        ({"leaders": [1, 1]}, ValueError, "duplicates"),
    ],
)
def test_build_refusals_hexagon(kwargs, error, match):
    with pytest.raises(error, match=match):
        FormationLaw.build(HEX, HEX_SENSING, **kwargs)


@pytest.mark.parametrize(
    ("sensing", "error", "match"),
    [
        ([[0, 6], [0, 1]], ValueError, r"sensing edge 0 = \(0, 6\) has a node id outside \[0, 6\)"),
        ([[0, -1], [0, 1]], ValueError, "outside"),
        (np.concatenate([HEX_SENSING, [[2, 2]]]), ValueError, r"\(2, 2\) is a self loop"),
        (np.concatenate([HEX_SENSING, [[3, 4]]]), ValueError, r"\(3, 4\) appears more than once"),
        ([[0, 1, 2]], ValueError, r"shape \(E, 2\)"),
        ([[0.5, 1]], ValueError, "integer"),
        (
            [[2, 0], [2, 1], [3, 2], [3, 4], [4, 2], [4, 3], [5, 3], [5, 4]],
            GraphError,
            "removing node 2 cuts nodes 3, 4, 5 off from the roots {0, 1}",
        ),
        ([[2, 0], [2, 1], [3, 2], [4, 2], [4, 3]], GraphError, "node 3 has exactly one"),
    ],
)
def test_build_refusals_graph(sensing, error, match):
    beta = np.exp(1j * np.arange(6))
    with pytest.raises(error, match=match):
        FormationLaw.build(beta, sensing)


def test_build_refuses_coincident_beta():
    beta = HEX.copy()
    beta[4] = beta[1]
    with pytest.raises(GraphError, match="beta points 1 and 4 coincide"):
        FormationLaw.build(beta, HEX_SENSING)


def test_build_leader_follower_refusals():
    # leaders {2, 3}: followers 0 and 1 sense nobody, L_ff is singular
    with pytest.raises(GraphError, match=r"L_ff .* is singular"):
        FormationLaw.build(SQUARE, SQUARE_SENSING, leaders=[2, 3])
    # follower 3 hears no leader
    comm = [[2, 0], [2, 1]]
    with pytest.raises(GraphError, match="follower 3 has no communication path"):
        FormationLaw.build(SQUARE, SQUARE_SENSING, comm=comm, leaders=[0, 1])
    # alpha is checked against the bound of L_ff
    law = FormationLaw.build(SQUARE, SQUARE_SENSING, leaders=[0, 1])
    assert law.alpha_bound == pytest.approx(alpha_bound(law.L_s[2:, 2:]))
    with pytest.raises(ValueError, match=f"{law.alpha_bound:.6f}"):
        FormationLaw.build(SQUARE, SQUARE_SENSING, leaders=[0, 1], alpha=0.99 * law.alpha_bound)


def test_leaders_rows_are_ignored():
    # leader 0 with exactly one in-neighbour is fine: its row is ignored (s = 0)
    sensing = np.concatenate([SQUARE_SENSING, [[0, 3]]])
    law = FormationLaw.build(SQUARE, sensing, leaders=[0, 1])
    np.testing.assert_array_equal(law.L_s[:2], 0)
    assert law.s[np.flatnonzero((law.sensing == [0, 3]).all(1))[0]] == 0


# ---------------------------------------------------------------------------------------
# The law: vectorized == matrix == per agent
# ---------------------------------------------------------------------------------------


def test_rates_equal_closed_loop_matrix():
    law = random_law(3, leader_follower=False)
    A = closed_loop_matrix(law.L_s, law.L_c, law.alpha)
    np.testing.assert_allclose(rate_matrix(law), A, atol=1e-14)


@pytest.mark.parametrize("leader_follower", [False, True])
def test_vectorized_equals_local(leader_follower):
    for seed in range(25):
        law = random_law(seed, leader_follower)
        rng = np.random.default_rng(100 + seed)
        state = random_state(rng, law.n)
        if leader_follower:
            state[2][law.leaders] = 0  # leaders' p~ held at 0
        vec = formation_rates(law, *state)
        loc = local_rates(law, *state)
        for x, y in zip(vec, loc, strict=True):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12)
        if leader_follower:
            for x in vec:
                np.testing.assert_array_equal(x[law.leaders], 0)


def test_local_agent_uses_own_data_only():
    law = random_law(5, leader_follower=False)
    i = 3
    ag = LocalAgent.from_law(law, i)
    rows = law.sensing[:, 0] == i
    np.testing.assert_array_equal(ag.sensed, law.sensing[rows, 1])
    np.testing.assert_array_equal(ag.heard, law.comm[law.comm[:, 0] == i, 1])
    assert set(ag.messages(1.0 + 2.0j)) == set(ag.sensed.tolist())
    # translation invariance: only relative positions enter
    rng = np.random.default_rng(0)
    p, v, pt, vt = random_state(rng, law.n)
    a1 = formation_rates(law, p, v, pt, vt)
    a2 = formation_rates(law, p + (5 - 7j), v, pt, vt)
    for x, y in zip(a1, a2, strict=True):
        np.testing.assert_allclose(x, y, atol=1e-12)


def test_formation_is_an_equilibrium():
    """p = w1 beta + w2 + vbar t, v = v~ = vbar, p~ = 0 gives zero rates (u_f = 0)."""
    law = FormationLaw.build(HEX, HEX_SENSING)
    vbar = 0.2 + 0.1j
    u, dpt, dvt = formation_rates(
        law, (1 - 2j) * HEX + 3, np.full(6, vbar), np.zeros(6), np.full(6, vbar)
    )
    for x in (u, dpt, dvt):
        np.testing.assert_allclose(x, 0, atol=1e-14)


# ---------------------------------------------------------------------------------------
# Leader-follower convergence
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("v_ref", [0j, 0.3 + 0.2j])
def test_followers_converge_to_leader_formation(seed, v_ref):
    """Integrate x' = M x (M built from formation_rates): followers -> -L_ff^-1 L_fl p_l."""
    law = settling_law(seed)
    n, lead, f = law.n, law.leaders, law.followers
    rng = np.random.default_rng(seed)
    p, v, pt, vt = random_state(rng, n)
    v[lead], vt[lead], pt[lead] = v_ref, v_ref, 0  # leaders: constant reference velocity
    M = rate_matrix(law)
    idx = np.concatenate([f + k * n for k in range(4)])
    ev = np.linalg.eigvals(M[np.ix_(idx, idx)])
    assert ev.real.max() < 0  # follower block is Hurwitz above the L_ff bound
    T = 40.0 / -ev.real.max()
    xT = sla.expm(M * T) @ np.concatenate([p, v, pt, vt])
    pT, vT = xT[:n], xT[n : 2 * n]
    np.testing.assert_allclose(pT[lead], p[lead] + v_ref * T, atol=1e-9)
    np.testing.assert_allclose(pT[f], law.follower_formation(pT[lead]), atol=1e-6)
    np.testing.assert_allclose(vT, v_ref, atol=1e-6)
    # the leaders fix scale and rotation: the limit is the formation through p_l
    B = np.column_stack([law.beta[lead], np.ones(lead.size)])
    w = np.linalg.solve(B, pT[lead])
    np.testing.assert_allclose(pT, w[0] * law.beta + w[1], atol=1e-6)


def test_leader_follower_bound_is_sharp():
    law = random_law(4, leader_follower=True)
    f = law.followers
    for factor, stable in [(0.999, False), (1.001, True)]:
        lf = dataclasses.replace(law, alpha=factor * law.alpha_bound)
        n = law.n
        idx = np.concatenate([f + k * n for k in range(3)])  # [p, v, p~] of followers
        ev = np.linalg.eigvals(rate_matrix(lf)[np.ix_(idx, idx)])
        assert (ev.real.max() < 0) == stable


def test_leader_tracking():
    a = leader_tracking(1 + 1j, 0.5j, 2 + 0j, 1 + 0j, 0.1j, kp=2.0, kd=3.0)
    assert a == pytest.approx(0.1j + 2 * (1 - 1j) + 3 * (1 - 0.5j))
    p = np.array([0, 1j])
    np.testing.assert_allclose(leader_tracking(p, p, p, p, np.ones(2), 1.0, 1.0), 1.0)
