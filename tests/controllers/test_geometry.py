"""Tests of controllers.geometry (paper §2.2, eq. 1; docs/paper.md §2 and §6)."""

from __future__ import annotations

import numpy as np
import pymunk
import pytest

from controllers import geometry
from controllers.geometry import (
    bounding_radius,
    box_table,
    box_vertices,
    paper_distance,
    point_box_distance,
    signed_distance,
    signed_distance_indexed,
    to_body,
)
from controllers.neighbours import (
    NeighbourList,
    candidate_pairs,
    candidate_pairs_between,
    centre_line_gap,
)

S2 = np.sqrt(2.0)
A = (0j, 0.0, 2.0, 1.0)

# ---------------------------------------------------------------------------------------
# Independent reference geometry (real 2-vectors, rotation matrices, segment distances).
# ---------------------------------------------------------------------------------------


def ref_vertices(c, phi, length, width):
    """World vertices, shape (..., 4, 2), via an explicit rotation matrix."""
    c, phi, l, w = np.broadcast_arrays(np.asarray(c, complex), phi, length, width)  # noqa: E741
    local = np.stack(
        [
            np.stack([l / 2, -w / 2], -1),
            np.stack([l / 2, w / 2], -1),
            np.stack([-l / 2, w / 2], -1),
            np.stack([-l / 2, -w / 2], -1),
        ],
        -2,
    )  # (..., 4, 2)
    cs, sn = np.cos(phi)[..., None], np.sin(phi)[..., None]
    x = cs * local[..., 0] - sn * local[..., 1] + c.real[..., None]
    y = sn * local[..., 0] + cs * local[..., 1] + c.imag[..., None]
    return np.stack([x, y], -1)


def _cross(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _point_segment(p, a, b):
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, -1) / np.sum(ab * ab, -1), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def _segments_cross(p1, p2, q1, q2):
    d1 = _cross(p2 - p1, q1 - p1)
    d2 = _cross(p2 - p1, q2 - p1)
    d3 = _cross(q2 - q1, p1 - q1)
    d4 = _cross(q2 - q1, p2 - q1)
    return (d1 * d2 <= 0) & (d3 * d4 <= 0)


def _inside(p, verts):
    """Point p (..., 2) inside or on the CCW convex polygon verts (..., 4, 2)."""
    e = np.roll(verts, -1, axis=-2) - verts
    return np.all(_cross(e, p[..., None, :] - verts) >= 0, axis=-1)


def ref_distance_and_overlap(a, b):
    """Brute-force edge-to-edge distance and an overlap flag (edges cross or containment)."""
    va, vb = ref_vertices(*a), ref_vertices(*b)
    ea = (va, np.roll(va, -1, axis=-2))
    eb = (vb, np.roll(vb, -1, axis=-2))
    # all 16 edge pairs: (..., 4, 1) against (..., 1, 4)
    p1, p2 = ea[0][..., :, None, :], ea[1][..., :, None, :]
    q1, q2 = eb[0][..., None, :, :], eb[1][..., None, :, :]
    seg = np.minimum.reduce(
        [
            _point_segment(p1, q1, q2),
            _point_segment(p2, q1, q2),
            _point_segment(q1, p1, p2),
            _point_segment(q2, p1, p2),
        ]
    )
    crossing = _segments_cross(p1, p2, q1, q2)
    seg = np.where(crossing, 0.0, seg)
    dist = seg.min(axis=(-2, -1))
    contains = _inside(va[..., 0, :], vb) | _inside(vb[..., 0, :], va)
    overlap = crossing.any(axis=(-2, -1)) | contains
    return dist, overlap


def random_boxes(rng, n, spread=4.0):
    c = rng.uniform(-spread, spread, n) + 1j * rng.uniform(-spread, spread, n)
    phi = rng.uniform(-np.pi, np.pi, n)
    l = rng.uniform(0.2, 3.0, n)  # noqa: E741
    w = rng.uniform(0.1, 2.0, n)
    return c, phi, l, w


def random_pairs(seed, want, overlapping, spread):
    rng = np.random.default_rng(seed)
    a = random_boxes(rng, 20 * want, spread)
    b = random_boxes(rng, 20 * want, spread)
    dist, ov = ref_distance_and_overlap(a, b)
    keep = np.flatnonzero(ov if overlapping else (~ov & (dist > 0)))[:want]
    assert keep.size == want
    return tuple(x[keep] for x in a), tuple(x[keep] for x in b), dist[keep]


@pytest.fixture(scope="module")
def disjoint():
    return random_pairs(1, 1000, overlapping=False, spread=2.5)


@pytest.fixture(scope="module")
def overlapping():
    return random_pairs(2, 500, overlapping=True, spread=1.0)


def shift(box, dz):
    return (box[0] + dz, *box[1:])


# ---------------------------------------------------------------------------------------
# Basic maps
# ---------------------------------------------------------------------------------------


def test_to_body_is_eq1_rotation_matrix():
    rng = np.random.default_rng(0)
    q = rng.normal(size=50) + 1j * rng.normal(size=50)
    c = rng.normal(size=50) + 1j * rng.normal(size=50)
    phi = rng.uniform(-4, 4, 50)
    d = np.stack([(q - c).real, (q - c).imag])
    R = np.array([[np.cos(phi), np.sin(phi)], [-np.sin(phi), np.cos(phi)]])  # eq. (1)
    body = np.einsum("ijn,jn->in", R, d)
    z = to_body(q, c, phi)
    np.testing.assert_allclose(z.real, body[0], atol=1e-14)
    np.testing.assert_allclose(z.imag, body[1], atol=1e-14)


def test_box_vertices_ccw_and_match_reference():
    rng = np.random.default_rng(3)
    box = random_boxes(rng, 20)
    v = box_vertices(*box)
    assert v.shape == (20, 4)
    ref = ref_vertices(*box)
    np.testing.assert_allclose(v.real, ref[..., 0], atol=1e-13)
    np.testing.assert_allclose(v.imag, ref[..., 1], atol=1e-13)
    # shoelace: CCW gives +l*w
    area = 0.5 * np.sum(_cross(ref, np.roll(ref, -1, axis=-2)), axis=-1)
    np.testing.assert_allclose(area, box[2] * box[3], rtol=1e-12)


def test_point_box_distance():
    # A = 2x1 at the origin: inside, on the edge, beside, diagonal
    assert point_box_distance(0.3 + 0.2j, *A) == 0.0
    assert point_box_distance(1.0 + 0.5j, *A) == 0.0
    assert point_box_distance(3.0 + 0.1j, *A) == pytest.approx(2.0)
    assert point_box_distance(4.0 + 4.5j, *A) == pytest.approx(5.0)
    # rotated box: the same point relative to the body
    d = point_box_distance(np.exp(0.7j) * (4.0 + 4.5j) + 1 + 1j, 1 + 1j, 0.7, 2.0, 1.0)
    assert d == pytest.approx(5.0, abs=1e-12)
    # broadcasting
    q = np.array([[0.0], [3.0]]) + np.array([0.0, 1j, 2j])
    assert point_box_distance(q, *A).shape == (2, 3)


def test_bounding_radius():
    assert bounding_radius(3.0, 4.0) == pytest.approx(2.5)
    np.testing.assert_allclose(bounding_radius([2.0, 0.6], [1.0, 0.3]),
                               np.hypot([2.0, 0.6], [1.0, 0.3]) / 2)


# ---------------------------------------------------------------------------------------
# docs/paper.md §6 worked values
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("b", "d", "n"),
    [
        ((3 + 0j, 0.0, 2.0, 1.0), 1.0, -1.0),
        ((3 + 2j, 0.0, 2.0, 1.0), S2, -(1 + 1j) / S2),
        ((3 + 0j, np.pi / 4, 1.0, 1.0), 2 - S2 / 2, -1.0),
    ],
)
def test_spec_disjoint_values(b, d, n):
    assert paper_distance(*A, *b) == pytest.approx(d, abs=1e-14)
    sd, nn = signed_distance(*A, *b)
    assert sd == pytest.approx(d, abs=1e-14)
    assert abs(nn - n) < 1e-14


def test_spec_touching():
    b = (2 + 0j, 0.0, 2.0, 1.0)
    assert paper_distance(*A, *b) == 0.0
    sd, n = signed_distance(*A, *b)
    assert sd == 0.0 and not np.signbit(sd)
    assert abs(n - (-1)) < 1e-15


def test_spec_overlapping():
    b = (1.5 + 0j, 0.0, 2.0, 1.0)
    assert paper_distance(*A, *b) == 0.0
    sd, n = signed_distance(*A, *b)
    assert sd == pytest.approx(-0.5)
    assert abs(n - (-1)) < 1e-15
    sd, n = signed_distance(*A, *A)  # concentric identical
    assert sd == pytest.approx(-1.0)
    assert abs(abs(n) - 1) < 1e-15 and abs(n.real) < 1e-15  # along the short axis


def test_spec_plus_cross_is_not_seen_by_paper_distance():
    a = (0j, 0.0, 4.0, 1.0)
    b = (0j, np.pi / 2, 4.0, 1.0)
    assert paper_distance(*a, *b) == pytest.approx(1.5)
    sd, n = signed_distance(*a, *b)
    assert sd == pytest.approx(-2.5)
    assert abs(abs(n) - 1) < 1e-15


def test_spec_rotated_a():
    a = (0j, np.pi / 2, 2.0, 1.0)
    b = (3 + 0j, 0.0, 2.0, 1.0)
    assert paper_distance(*a, *b) == pytest.approx(1.5)
    sd, n = signed_distance(*a, *b)
    assert sd == pytest.approx(1.5)
    assert abs(n - (-1)) < 1e-14


# ---------------------------------------------------------------------------------------
# Random pairs against the independent reference
# ---------------------------------------------------------------------------------------


def test_disjoint_matches_brute_force(disjoint):
    a, b, ref = disjoint
    np.testing.assert_allclose(paper_distance(*a, *b), ref, rtol=0, atol=1e-12)
    sd, n = signed_distance(*a, *b)
    np.testing.assert_allclose(sd, ref, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(sd, paper_distance(*a, *b))  # same arithmetic, bit for bit
    np.testing.assert_allclose(np.abs(n), 1.0, rtol=0, atol=1e-14)


def test_disjoint_gradient_is_finite_difference(disjoint):
    a, b, ref = disjoint
    far = ref > 1e-3  # the central difference must not reach contact
    a = tuple(x[far] for x in a)
    b = tuple(x[far] for x in b)
    _, n = signed_distance(*a, *b)
    h = 1e-6
    gx = (signed_distance(*shift(a, h), *b)[0] - signed_distance(*shift(a, -h), *b)[0]) / (2 * h)
    gy = (signed_distance(*shift(a, 1j * h), *b)[0]
          - signed_distance(*shift(a, -1j * h), *b)[0]) / (2 * h)
    np.testing.assert_allclose(gx, n.real, rtol=0, atol=1e-6)
    np.testing.assert_allclose(gy, n.imag, rtol=0, atol=1e-6)
    # gradient with respect to cb is -n
    gxb = (signed_distance(*a, *shift(b, h))[0] - signed_distance(*a, *shift(b, -h))[0]) / (2 * h)
    np.testing.assert_allclose(gxb, -n.real, rtol=0, atol=1e-6)


def test_overlapping_push_out_is_minimal(overlapping):
    a, b, _ = overlapping
    sd, n = signed_distance(*a, *b)
    assert np.all(sd < 0)
    np.testing.assert_allclose(np.abs(n), 1.0, rtol=0, atol=1e-14)
    # pushing by the depth (+1e-9) separates or touches ...
    out = shift(a, (-sd + 1e-9) * n)
    assert np.all(signed_distance(*out, *b)[0] >= 0)
    assert not ref_distance_and_overlap(out, b)[1].any()
    # ... and a hair less leaves them overlapping
    almost = shift(a, -sd * n * (1 - 1e-6))
    assert np.all(signed_distance(*almost, *b)[0] < 0)
    assert ref_distance_and_overlap(almost, b)[1].all()
    # no other direction separates with a shorter move (depth is minimal)
    for ang in np.linspace(0, 2 * np.pi, 24, endpoint=False):
        moved = shift(a, -sd * (1 - 1e-6) * np.exp(1j * ang))
        assert ref_distance_and_overlap(moved, b)[1].all()


def test_overlapping_gradient_is_finite_difference(overlapping):
    a, b, _ = overlapping
    n = signed_distance(*a, *b)[1]
    h = 1e-7
    gx = (signed_distance(*shift(a, h), *b)[0] - signed_distance(*shift(a, -h), *b)[0]) / (2 * h)
    gy = (signed_distance(*shift(a, 1j * h), *b)[0]
          - signed_distance(*shift(a, -1j * h), *b)[0]) / (2 * h)
    # away from ties between axes (where sd has a kink) the gradient is the oriented axis
    ok = (np.abs(gx - n.real) < 1e-6) & (np.abs(gy - n.imag) < 1e-6)
    assert ok.mean() > 0.98


def test_rigid_motion_invariance(disjoint, overlapping):
    rng = np.random.default_rng(7)
    for a, b, _ in (disjoint, overlapping):
        sd, n = signed_distance(*a, *b)
        pd = paper_distance(*a, *b)
        for _ in range(3):
            rot = np.exp(1j * rng.uniform(-np.pi, np.pi))
            z = complex(rng.normal(scale=10), rng.normal(scale=10))

            def move(box, rot=rot, z=z):
                return (z + rot * box[0], box[1] + np.angle(rot), box[2], box[3])

            sd2, n2 = signed_distance(*move(a), *move(b))
            np.testing.assert_allclose(sd2, sd, rtol=0, atol=1e-11)
            np.testing.assert_allclose(n2, rot * n, rtol=0, atol=1e-9)
            np.testing.assert_allclose(paper_distance(*move(a), *move(b)), pd, rtol=0, atol=1e-11)


def test_swap_keeps_sd_and_negates_n_exactly(disjoint, overlapping):
    for a, b, _ in (disjoint, overlapping):
        sd_ab, n_ab = signed_distance(*a, *b)
        sd_ba, n_ba = signed_distance(*b, *a)
        np.testing.assert_array_equal(sd_ab, sd_ba)
        np.testing.assert_array_equal(n_ba, -n_ab)
        np.testing.assert_array_equal(paper_distance(*a, *b), paper_distance(*b, *a))
    # ties: touching, coincident centres, the '+' cross, equal axes
    cases = [
        (A, (2 + 0j, 0.0, 2.0, 1.0)),
        (A, (0j, 0.0, 2.0, 2.0)),
        (A, (0j, 0.0, 1.0, 1.0)),
        ((0j, 0.0, 4.0, 1.0), (0j, np.pi / 2, 4.0, 1.0)),
        (A, (0.5 + 0j, np.pi, 2.0, 1.0)),
        (A, (3 + 0j, 0.0, 2.0, 1.0)),
    ]
    for a, b in cases:
        sd_ab, n_ab = signed_distance(*a, *b)
        sd_ba, n_ba = signed_distance(*b, *a)
        assert sd_ab == sd_ba and n_ba == -n_ab and abs(abs(n_ab) - 1) < 1e-15


def structured_boxes(rng, n):
    """Boxes on a half-integer grid with right-angle headings: ties everywhere."""
    c = rng.integers(-3, 4, n) + 0.5j * rng.integers(-3, 4, n)
    return c, rng.integers(0, 4, n) * (np.pi / 2), rng.choice([1.0, 2.0], n), rng.choice(
        [0.5, 1.0], n
    )


def test_ties_are_broken_canonically():
    rng = np.random.default_rng(9)
    a, b = structured_boxes(rng, 20000), structured_boxes(rng, 20000)
    identical = np.all([x == y for x, y in zip(a, b, strict=True)], axis=0)
    sd_ab, n_ab = signed_distance(*a, *b)
    sd_ba, n_ba = signed_distance(*b, *a)
    np.testing.assert_array_equal(sd_ab, sd_ba)
    np.testing.assert_array_equal(n_ba[~identical], -n_ab[~identical])
    np.testing.assert_allclose(np.abs(n_ab), 1.0, rtol=0, atol=1e-15)
    # the fast given-order path agrees bit for bit with evaluating every pair canonically
    arrs = geometry._prepare(*a, *b, None, None)
    swap, sub = geometry._canonical(arrs)
    sd_c, nx_c, ny_c, _ = geometry._signed_core(sub)
    n_c = nx_c + 1j * ny_c
    np.testing.assert_array_equal(sd_ab, sd_c)
    np.testing.assert_array_equal(n_ab, np.where(swap, -n_c, n_c))


def test_precomputed_headings_give_identical_results(disjoint, overlapping):
    for a, b, _ in (disjoint, overlapping):
        ea, eb = np.exp(1j * a[1]), np.exp(1j * b[1])
        sd, n = signed_distance(*a, *b)
        sd_e, n_e = signed_distance(*a, *b, ea=ea, eb=eb)
        np.testing.assert_array_equal(sd, sd_e)
        np.testing.assert_array_equal(n, n_e)
        np.testing.assert_array_equal(paper_distance(*a, *b, ea=ea, eb=eb),
                                      paper_distance(*a, *b))


def test_broadcasting_and_scalars():
    sd, n = signed_distance(*A, 3.0, 0.0, 2.0, 1.0)
    assert np.ndim(sd) == 0 and np.ndim(n) == 0
    ca = np.zeros((5, 1), complex)
    cb = np.linspace(0, 6, 7)[None, :]
    sd, n = signed_distance(ca, 0.0, 2.0, 1.0, cb, 0.0, 2.0, 1.0)
    assert sd.shape == n.shape == (5, 7)
    assert paper_distance(ca, 0.0, 2.0, 1.0, cb, 0.0, 2.0, 1.0).shape == (5, 7)
    np.testing.assert_allclose(sd[0], [-1.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0])  # -min o at 0, 1


def test_agrees_with_pymunk_point_queries(disjoint):
    a, b, _ = disjoint
    m = 200
    space = pymunk.Space()
    shapes = []
    for box in (a, b):
        row = []
        for c, phi, l, w in zip(*(x[:m] for x in box), strict=True):  # noqa: E741
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            body.position = (c.real, c.imag)
            body.angle = phi
            shape = pymunk.Poly.create_box(body, (l, w))
            space.add(body, shape)
            space.reindex_shapes_for_body(body)
            row.append(shape)
        shapes.append(row)
    pm = np.empty(m)
    for k, (sa, sb) in enumerate(zip(*shapes, strict=True)):
        dist = [sb.point_query(sa.body.local_to_world(v)).distance for v in sa.get_vertices()]
        dist += [sa.point_query(sb.body.local_to_world(v)).distance for v in sb.get_vertices()]
        pm[k] = min(dist)
    sd, _ = signed_distance(*(x[:m] for x in a), *(x[:m] for x in b))
    np.testing.assert_allclose(sd, pm, rtol=0, atol=1e-9)


# ---------------------------------------------------------------------------------------
# Neighbour search
# ---------------------------------------------------------------------------------------


def brute_pairs(c, r, cutoff):
    """All i < j by the O(N^2) definition, as a sorted list of tuples."""
    n = len(c)
    r = np.broadcast_to(r, (n,))
    gap = np.abs(c[:, None] - c[None, :]) - r[:, None] - r[None, :]
    i, j = np.nonzero(np.triu(gap <= cutoff, 1))  # row-major: already sorted
    return list(zip(i.tolist(), j.tolist(), strict=True))


def check_pairs(i, j):
    assert i.dtype == np.int64 and j.dtype == np.int64
    assert i.shape == j.shape
    keys = list(zip(i.tolist(), j.tolist(), strict=True))
    assert keys == sorted(set(keys))
    return keys


@pytest.mark.parametrize("n", [0, 1, 2, 7, 60, 150, 600])
def test_candidate_pairs_equals_brute_force(n):
    rng = np.random.default_rng(n)
    side = np.sqrt(max(n, 1)) * 1.5  # constant density
    c = rng.uniform(0, side, n) + 1j * rng.uniform(0, side, n)
    r = bounding_radius(rng.uniform(0.2, 1.0, n), rng.uniform(0.1, 0.5, n))
    for cutoff in (0.0, 0.6, 2.0, -0.3):
        keys = check_pairs(*candidate_pairs(c, r, cutoff))
        assert all(a < b for a, b in keys)
        assert keys == brute_pairs(c, r, cutoff)
    # scalar radius
    assert check_pairs(*candidate_pairs(c, 0.4, 0.5)) == brute_pairs(c, 0.4, 0.5)


def test_candidate_pairs_between_equals_brute_force():
    rng = np.random.default_rng(11)
    for na, nb in [(0, 3), (4, 0), (1, 1), (30, 5), (400, 40)]:
        ca = rng.uniform(0, 20, na) + 1j * rng.uniform(0, 20, na)
        cb = rng.uniform(0, 20, nb) + 1j * rng.uniform(0, 20, nb)
        ra = rng.uniform(0.2, 0.6, na)
        rb = rng.uniform(0.2, 1.0, nb)
        if nb:
            rb[0] = 8.0  # one wall-sized obstacle
        for cutoff in (0.0, 0.7, -0.1):
            keys = check_pairs(*candidate_pairs_between(ca, ra, cb, rb, cutoff))
            ref = sorted(
                (i, k)
                for i in range(na)
                for k in range(nb)
                if abs(ca[i] - cb[k]) - ra[i] - rb[k] <= cutoff
            )
            assert keys == ref


def test_candidate_pairs_cover_signed_distance():
    # every pair with sd <= cutoff is a candidate
    rng = np.random.default_rng(5)
    c, phi, l, w = random_boxes(rng, 300, spread=12.0)  # noqa: E741
    cutoff = 0.5
    i, j = candidate_pairs(c, bounding_radius(l, w), cutoff)
    ii, jj = np.triu_indices(300, 1)
    sd, _ = signed_distance(c[ii], phi[ii], l[ii], w[ii], c[jj], phi[jj], l[jj], w[jj])
    close = set(zip(ii[sd <= cutoff].tolist(), jj[sd <= cutoff].tolist(), strict=True))
    assert close <= set(zip(i.tolist(), j.tolist(), strict=True))


def test_neighbour_list_equals_candidate_pairs_along_a_random_walk():
    rng = np.random.default_rng(8)
    n = 200
    c = rng.uniform(0, 20, n) + 1j * rng.uniform(0, 20, n)
    r = bounding_radius(rng.uniform(0.2, 1.0, n), rng.uniform(0.1, 0.5, n))
    nl = NeighbourList(r, 0.6, skin=0.3)
    for step in range(150):
        c = c + 0.01 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
        if step == 100:
            c[7] += 0.2  # one jump beyond skin / 2 forces a rebuild
        builds = nl.builds
        i, j = nl(c)
        ri, rj = candidate_pairs(c, r, 0.6)
        np.testing.assert_array_equal(i, ri)
        np.testing.assert_array_equal(j, rj)
        if step == 100:
            assert nl.builds == builds + 1
    assert 2 <= nl.builds < 50  # the list is reused across many calls


def test_neighbour_list_rejects_a_non_positive_skin():
    with pytest.raises(ValueError, match="skin must be > 0"):
        NeighbourList(0.5, 0.6, skin=0.0)


def test_centre_line_gap_is_a_lower_bound_on_signed_distance():
    rng = np.random.default_rng(9)
    a, b = random_boxes(rng, 4000), random_boxes(rng, 4000)
    sd, _ = signed_distance(*a, *b)
    gap = centre_line_gap(a[0], np.exp(1j * a[1]), a[2], a[3],
                          b[0], np.exp(1j * b[1]), b[2], b[3])
    assert (sd < 0).sum() > 100 and (sd > 0).sum() > 100
    assert np.all(gap <= sd + 1e-12)


def test_centre_line_gap_exact_cases():
    # Side by side along x: the shadows on the centre line are the boxes' lengths.
    assert centre_line_gap(0j, 1, 2.0, 1.0, 3 + 0j, 1, 2.0, 1.0) == pytest.approx(1.0)
    # Stacked along y, one turned by 90 degrees: shadows 1 (width) and 2 (length).
    assert centre_line_gap(0j, 1, 2.0, 1.0, 4j, 1j, 2.0, 1.0) == pytest.approx(2.5)
    assert centre_line_gap(1j, 1, 2.0, 1.0, 1j, 1, 2.0, 1.0) == -np.inf  # same centre


@pytest.mark.parametrize("m", [40, 3000])  # one block and several
def test_signed_distance_indexed_is_signed_distance_bit_for_bit(m):
    rng = np.random.default_rng(m)
    c, phi, l, w = random_boxes(rng, 300)  # noqa: E741
    phi[:100] = 0.0  # aligned boxes: ties between vertex groups
    a, b = rng.integers(0, 300, m), rng.integers(0, 300, m)
    sd, n = signed_distance_indexed(box_table(c, np.exp(1j * phi), l, w), a, b)
    ref_sd, ref_n = signed_distance(c[a], phi[a], l[a], w[a], c[b], phi[b], l[b], w[b])
    assert (sd < 0).any() and (sd > 0).any()
    np.testing.assert_array_equal(sd, ref_sd)
    np.testing.assert_array_equal(n, ref_n)


def test_closest_features_attain_the_signed_distance_of_disjoint_boxes():
    from controllers.geometry import closest_features
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(200):
        a = (complex(*rng.normal(size=2)), rng.uniform(-np.pi, np.pi), *rng.uniform(0.1, 2, 2))
        b = (complex(*rng.normal(size=2) * 3), rng.uniform(-np.pi, np.pi),
             *rng.uniform(0.1, 2, 2))
        sd = float(signed_distance(*a, *b)[0])
        if sd > 0:
            assert closest_features(*a, *b).distance == pytest.approx(sd, abs=1e-12)
            checked += 1
    assert checked > 50


def test_closest_features_name_the_vertex_and_the_edge_or_vertex():
    from controllers.geometry import closest_features
    # b to the right of a, turned: its vertex faces a's +x end edge
    f = closest_features(0j, 0.0, 1.0, 0.5, 2 + 0.1j, 0.3, 1.0, 0.5)
    assert f.feature == "a edge +x" and f.vertex.startswith("b vertex")
    assert f.direction == "a edge +x"
    # corner to corner, diagonally apart: two vertices, the direction is the line through them
    f = closest_features(0j, 0.0, 1.0, 1.0, 2 + 2j, 0.0, 1.0, 1.0)
    assert {f.vertex, f.feature} == {"a vertex 1", "b vertex 3"}
    assert f.direction == f"{f.vertex} - {f.feature}"
    # overlapping: the deepest vertex, at minus its depth
    f = closest_features(0j, 0.0, 1.0, 1.0, 0.9 + 0.2j, 0.0, 1.0, 1.0)
    assert f.distance == pytest.approx(-0.1) and " edge " in f.feature
