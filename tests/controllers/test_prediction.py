"""Tests of controllers.prediction: predicted final poses, their distances and the scale the
boxes need (docs/paper.md §3, §4)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.spatial import cKDTree

from controllers.formation import FormationLaw
from controllers.geometry import signed_distance
from controllers.laplacian import closed_loop_matrix, fit_formation
from controllers.prediction import (
    _TREE_LEAF,
    SCALE_RTOL,
    _nearest_pair,
    final_positions,
    least_distance,
    link_distances,
    pairs_within,
    predict,
    scale_limit,
    scale_needed,
)

PAIR = np.array([-1.0, 1.0], complex)  # beta of two agents on the x-axis
L2, W2 = np.ones(2), np.full(2, 0.5)  # two 1 x 0.5 boxes
PHI2 = np.zeros(2)
HEX = np.exp(1j * np.pi * np.arange(6) / 3)


def two_agent_law() -> FormationLaw:
    # Both agents are roots (no sensing): L_s = 0, so every state is a formation of PAIR.
    return FormationLaw.build(PAIR, np.zeros((0, 2), np.int64), comm=[[0, 1], [1, 0]])


def brute_min(p, phi, lengths, widths):
    i, j = np.triu_indices(len(p), 1)
    sd, _ = signed_distance(p[i], phi[i], lengths[i], widths[i], p[j], phi[j], lengths[j],
                            widths[j])
    return sd


def predict2(p0, v0=(0, 0), vt0=(0, 0), phi=PHI2, R_a=0.6, R_m=6.0):
    z = np.zeros(2, complex)
    return predict(two_agent_law(), np.asarray(p0, complex), np.asarray(v0, complex), z,
                   np.asarray(vt0, complex), phi, L2, W2, [[0, 1]], R_a, R_m)


# --------------------------------------------------------------------- hand cases -----------


def test_two_boxes_at_rest_stay_where_they_are():
    pred = predict2([-2, 2])
    assert pred.leaderless
    assert pred.w1 == pytest.approx(2.0) and pred.w2 == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(pred.p, [-2, 2], atol=1e-12)
    assert pred.least_distance == pytest.approx(3.0)  # 4 between centres - 2 half lengths
    assert pred.least_pair == (0, 1) and pred.close_pairs == 0
    assert pred.max_link_distance == pytest.approx(3.0) and pred.max_link_pair == (0, 1)
    assert pred.reachable


def test_initial_velocity_and_v_tilde_move_the_final_formation():
    # q = p0 + v0 (docs/paper.md §3): v0 = [1, -1] brings the boxes to +-1, sd = 1.
    assert predict2([-2, 2], v0=[1, -1]).least_distance == pytest.approx(1.0)
    # v~0 = [1, -1]: vbar = 0 and int v~ dt = (L_c + 1 c^T)^-1 v~0 = [0.5, -0.5].
    pred = predict2([-2, 2], vt0=[1, -1])
    assert pred.vbar == pytest.approx(0.0)
    np.testing.assert_allclose(pred.p, [-1.5, 1.5], atol=1e-12)


def test_headings_are_kept():
    # Both boxes turned a quarter: their widths (0.5) face each other along x.
    pred = predict2([-2, 2], phi=np.full(2, np.pi / 2))
    assert pred.least_distance == pytest.approx(3.5)


def test_boxes_within_R_a_are_unreachable_with_the_scale_they_need():
    pred = predict2([-2, 2], v0=[1.5, -1.5])  # ends at +-0.5: touching
    assert abs(pred.w1) == pytest.approx(0.5)
    assert pred.least_distance == pytest.approx(0.0, abs=1e-12)
    assert pred.close_pairs == 1
    assert not pred.separated and pred.links_held and not pred.reachable
    assert pred.scale_needed == pytest.approx(0.8, rel=1e-8)  # 2 s - 1 = 0.6
    assert pred.scale_pair == (0, 1)


def test_a_link_beyond_R_m_is_unreachable():
    pred = predict2([-2, 2], R_m=2.5)
    assert pred.separated and not pred.links_held and not pred.reachable
    assert pred.scale_limit == pytest.approx(1.75, rel=1e-8)  # 2 s - 1 = 2.5


def test_scale_needed_hand_values():
    # Along x: sd = 2 s - 1; along y: sd = 2 s - 0.5.
    assert scale_needed(PAIR, 0.0, PHI2, L2, W2, 0.6)[0] == pytest.approx(0.8, rel=1e-8)
    assert scale_needed(PAIR, np.pi / 2, PHI2, L2, W2, 0.6)[0] == pytest.approx(0.55, rel=1e-8)
    # Along the diagonal the offset (t, t), t = sqrt(2) s, clears the 2 x 1 Minkowski
    # rectangle past its corner: (t - 1)^2 + (t - 0.5)^2 = 0.36.
    t = (3 + np.sqrt(9 - 8 * 0.89)) / 4
    s, pair = scale_needed(PAIR, np.pi / 4, PHI2, L2, W2, 0.6)
    assert s == pytest.approx(t / np.sqrt(2), rel=1e-8) and pair == (0, 1)


def test_scale_limit_hand_value_and_no_links():
    assert scale_limit(PAIR, 0.0, PHI2, L2, W2, [[0, 1]], 6.0) == pytest.approx(3.5, rel=1e-8)
    assert scale_limit(PAIR, 0.0, PHI2, L2, W2, np.zeros((0, 2)), 6.0) == np.inf


# --------------------------------------------------------------- scale bisection -----------


def random_boxes(n, seed):
    rng = np.random.default_rng(seed)
    beta = rng.uniform(-2, 2, n) + 1j * rng.uniform(-2, 2, n)
    return beta, rng.uniform(-np.pi, np.pi, n), rng.uniform(0.2, 1.0, n), rng.uniform(0.1, 0.5, n)


@pytest.mark.parametrize("seed", range(4))
def test_least_distance_is_non_decreasing_in_the_scale(seed):
    # The reason bisection is valid (see scale_needed): per pair, not only for the least.
    beta, phi, lengths, widths = random_boxes(8, seed)
    scales = np.linspace(0.0, 3.0, 301)
    sd = np.array([brute_min(s * np.exp(0.7j) * beta, phi, lengths, widths) for s in scales])
    assert np.all(np.diff(sd, axis=0) >= -1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_scale_needed_is_the_boundary(seed):
    beta, phi, lengths, widths = random_boxes(10, seed)
    R_a, rot = 0.6, 0.4
    s, pair = scale_needed(beta, rot, phi, lengths, widths, R_a)
    shape = np.exp(1j * rot) * beta
    assert brute_min(s * shape, phi, lengths, widths).min() >= R_a
    below = brute_min(s * (1 - 10 * SCALE_RTOL) * shape, phi, lengths, widths)
    assert below.min() < R_a
    i, j = np.triu_indices(10, 1)
    assert pair == (int(i[np.argmin(below)]), int(j[np.argmin(below)]))


def test_scale_limit_is_the_boundary():
    beta, phi, lengths, widths = random_boxes(10, 7)
    links = np.array([[0, 1], [2, 5], [3, 9]])
    s = scale_limit(beta, 0.2, phi, lengths, widths, links, 4.0)
    shape = np.exp(0.2j) * beta
    assert np.all(link_distances(s * shape, phi, lengths, widths, links) < 4.0)
    assert np.any(link_distances(s * (1 + 10 * SCALE_RTOL) * shape, phi, lengths, widths,
                                 links) >= 4.0)


# ---------------------------------------------------------------- least distance -----------


@pytest.mark.parametrize("n", [2, 7, 150])  # 150: the k-d tree path of candidate_pairs
def test_least_distance_matches_brute_force(n):
    rng = np.random.default_rng(n)
    p = rng.uniform(-8, 8, n) + 1j * rng.uniform(-8, 8, n)
    phi = rng.uniform(-np.pi, np.pi, n)
    lengths, widths = rng.uniform(0.2, 1.0, n), rng.uniform(0.1, 0.5, n)
    sd = brute_min(p, phi, lengths, widths)
    d, pair = least_distance(p, phi, lengths, widths)
    i, j = np.triu_indices(n, 1)
    assert d == sd.min() and pair == (int(i[np.argmin(sd)]), int(j[np.argmin(sd)]))
    within = pairs_within(p, phi, lengths, widths, 1.0)[2]
    assert len(within) == np.count_nonzero(sd <= 1.0)


def test_least_distance_of_coincident_centres():
    p = np.zeros(3, complex)
    d, pair = least_distance(p, np.zeros(3), np.ones(3), np.full(3, 0.5))
    assert d == pytest.approx(-0.5) and pair == (0, 1)


def test_least_distance_of_one_agent():
    assert least_distance([0j], [0.0], [1.0], [0.5]) == (np.inf, None)


def test_nearest_pair_without_the_tree_is_the_trees_pair_ties_included():
    # up to the tree's leaf size the pair comes from all pairs; it must be the k-d tree's
    # (the scale search starts from it), also between equally near agents on a lattice
    rng = np.random.default_rng(3)
    for trial in range(2000):
        n = int(rng.integers(2, _TREE_LEAF + 1))
        p = rng.integers(0, 4, n) + 1j * rng.integers(0, 4, n)
        if trial % 2:
            p = p * np.exp(1j * rng.choice([np.pi / 2, 0.3]))
        xy = np.column_stack([p.real, p.imag])
        dist, idx = cKDTree(xy).query(xy, k=2)
        a = int(np.argmin(dist[:, 1]))
        b = int(idx[a, 1]) if idx[a, 1] != a else int(idx[a, 0])
        assert _nearest_pair(np.asarray(p, complex)) == (a, b), p


# --------------------------------------------------------------- the formation -------------


def test_leaderless_final_positions_match_the_integrated_linear_loop():
    rng = np.random.default_rng(3)
    sensing = [[i, (i + o) % 6] for i in range(6) for o in (1, 2)]
    law = FormationLaw.build(HEX, sensing)
    p0, v0, pt0, vt0 = (rng.standard_normal(6) + 1j * rng.standard_normal(6) for _ in range(4))
    p, w1, w2, vbar = final_positions(law, p0, v0, pt0, vt0)
    x = sla.expm(closed_loop_matrix(law.L_s, law.L_c, law.alpha) * 400.0) @ np.concatenate(
        [p0, v0, pt0, vt0])
    fw1, _, err = fit_formation(x[:6], HEX)
    assert err < 1e-8
    assert complex(fw1) == pytest.approx(w1, abs=1e-8)
    # What remains is the drift vbar t; p itself has none.
    np.testing.assert_allclose(x[:6] - 400.0 * vbar, p, atol=1e-6)
    np.testing.assert_allclose(p, w1 * HEX + w2)


def leader_law() -> FormationLaw:
    sensing = [[f, q] for f in range(2, 6) for q in (0, 1)]
    return FormationLaw.build(HEX, sensing, alpha=0.5, leaders=[0, 1])


def test_leader_follower_targets():
    law = leader_law()
    z = np.zeros(6, complex)
    w1, w2 = 2 * np.exp(0.3j), 1 - 2j
    p, fw1, fw2, vbar = final_positions(law, z, z, z, z, w1 * HEX[:2] + w2,
                                        leader_velocities=[1 + 1j, 1 + 1j])
    np.testing.assert_allclose(p, w1 * HEX + w2, atol=1e-12)  # -L_ff^-1 L_fl p_l
    assert fw1 == pytest.approx(w1) and fw2 == pytest.approx(w2)
    assert vbar == pytest.approx(1 + 1j)
    pred = predict(law, z, z, z, z, np.zeros(6), np.full(6, 0.6), np.full(6, 0.3),
                   np.zeros((0, 2)), 0.6, 6.0, leader_positions=w1 * HEX[:2] + w2)
    assert not pred.leaderless and pred.reachable and pred.max_link_distance is None
    # Leaders 0.5 apart instead of 2: the boxes overlap and need the scale back.
    tight = predict(law, z, z, z, z, np.zeros(6), np.full(6, 0.6), np.full(6, 0.3),
                    np.zeros((0, 2)), 0.6, 6.0, leader_positions=0.25 * HEX[:2])
    assert not tight.reachable and abs(tight.w1) == pytest.approx(0.25)
    assert tight.scale_needed > 1.0


def test_leader_follower_needs_the_leaders_positions():
    law = leader_law()
    z = np.zeros(6, complex)
    with pytest.raises(ValueError, match="leaders' final reference positions"):
        final_positions(law, z, z, z, z)
    with pytest.raises(ValueError, match="1 leader positions for 2 leaders"):
        final_positions(law, z, z, z, z, [0j])


def test_prediction_is_frozen_and_leaves_the_inputs_writable():
    phi = np.zeros(2)
    pred = predict2([-2, 2], phi=phi)
    assert not pred.p.flags.writeable and not pred.phi.flags.writeable
    assert phi.flags.writeable
