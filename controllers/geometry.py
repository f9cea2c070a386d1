"""Rectangle geometry: body frames, distances and neighbour search (paper §2.2, SPEC §2).

A box is ``(c, phi, l, w)``: centre ``c`` (complex ``x + 1j*y``), heading ``phi`` (radians,
angle of the body x-axis, counter-clockwise), length ``l`` along body x, width ``w`` along
body y. Every function broadcasts over numpy arrays; scalar inputs give numpy scalars.

Pure numpy + scipy: no simulator imports.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

__all__ = [
    "bounding_radius",
    "box_vertices",
    "candidate_pairs",
    "candidate_pairs_between",
    "paper_distance",
    "point_box_distance",
    "signed_distance",
    "to_body",
]

# Unit corners (+-1, +-1) in counter-clockwise order: (+,-), (+,+), (-,+), (-,-).
_SX = np.array([1.0, 1.0, -1.0, -1.0])
_SY = np.array([-1.0, 1.0, 1.0, -1.0])

# Below this many candidate pairs, brute force beats building a k-d tree.
_BRUTE_MAX = 4096


def _scalar(x: NDArray) -> NDArray:
    """Return a numpy scalar for 0-d input, the array itself otherwise."""
    return x[()]


def to_body(q: ArrayLike, c: ArrayLike, phi: ArrayLike) -> NDArray[np.complex128]:
    """World point(s) ``q`` in the body frame of the box at ``(c, phi)``.

    Eq. (1): ``q_body = R(phi) (q - c)``, ``R(phi) = [[cos, sin], [-sin, cos]]``, which in
    complex form is a rotation by ``-phi``.

    Parameters
    ----------
    q : array_like of complex
        World points.
    c : array_like of complex
        Box centres.
    phi : array_like of float
        Box headings (radians).

    Returns
    -------
    numpy.ndarray of complex
        ``(q - c) * exp(-1j*phi)``, broadcast shape.
    """
    q = np.asarray(q, dtype=complex)
    c = np.asarray(c, dtype=complex)
    phi = np.asarray(phi, dtype=float)
    return _scalar((q - c) * np.exp(-1j * phi))  # eq. (1)


def _corners(l: NDArray, w: NDArray) -> NDArray[np.complex128]:  # noqa: E741
    """Body-frame corners, shape ``(..., 4)``, counter-clockwise."""
    return 0.5 * l[..., None] * _SX + 0.5j * w[..., None] * _SY


def box_vertices(
    c: ArrayLike, phi: ArrayLike, l: ArrayLike, w: ArrayLike  # noqa: E741
) -> NDArray[np.complex128]:
    """World vertices of boxes, counter-clockwise.

    Parameters
    ----------
    c : array_like of complex
        Centres.
    phi : array_like of float
        Headings (radians).
    l, w : array_like of float
        Lengths (body x) and widths (body y).

    Returns
    -------
    numpy.ndarray of complex, shape ``(..., 4)``
        Vertices ``c + exp(1j*phi) (+-l/2 +- 1j*w/2)``, starting at ``(+l/2, -w/2)`` in the
        body frame and turning counter-clockwise.
    """
    c = np.asarray(c, dtype=complex)
    e = np.exp(1j * np.asarray(phi, dtype=float))
    corners = _corners(np.asarray(l, dtype=float), np.asarray(w, dtype=float))
    return c[..., None] + e[..., None] * corners


def point_box_distance(
    q: ArrayLike, c: ArrayLike, phi: ArrayLike, l: ArrayLike, w: ArrayLike  # noqa: E741
) -> NDArray[np.float64]:
    """Euclidean distance from point(s) ``q`` to the box(es), 0 inside.

    Paper §2.2: ``d_i(q) = hypot(max(|x| - l/2, 0), max(|y| - w/2, 0))`` with ``(x, y)`` the
    point in the box's body frame (eq. 1).

    Parameters
    ----------
    q : array_like of complex
        World points.
    c, phi, l, w : array_like
        Box centre, heading, length, width.

    Returns
    -------
    numpy.ndarray of float
        Distances, broadcast shape.
    """
    qb = np.asarray(to_body(q, c, phi))
    dx = np.maximum(np.abs(qb.real) - 0.5 * np.asarray(l, dtype=float), 0.0)
    dy = np.maximum(np.abs(qb.imag) - 0.5 * np.asarray(w, dtype=float), 0.0)
    return _scalar(np.hypot(dx, dy))


def _vertex_gaps(
    d: NDArray, rel: NDArray, hl: NDArray, hw: NDArray, hl2: NDArray, hw2: NDArray
) -> NDArray[np.complex128]:
    """Gaps from the vertices of box 2 to box 1, in box 1's frame, shape ``(..., 4)``.

    ``d`` is box 2's centre in box 1's frame, ``rel = e2 / e1`` its relative rotation,
    ``(hl, hw)`` box 1's half sizes and ``(hl2, hw2)`` box 2's. A gap is
    ``vertex - clamp(vertex, box 1)``; its modulus is ``d_1(vertex)``.
    """
    v = d[..., None] + rel[..., None] * (hl2[..., None] * _SX + 1j * hw2[..., None] * _SY)
    gx = v.real - np.clip(v.real, -hl[..., None], hl[..., None])
    gy = v.imag - np.clip(v.imag, -hw[..., None], hw[..., None])
    return gx + 1j * gy


def _gaps(
    ca: NDArray, ea: NDArray, hla: NDArray, hwa: NDArray,
    cb: NDArray, eb: NDArray, hlb: NDArray, hwb: NDArray,
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
    """Shared core: the 8 vertex-box gaps and the centre offsets in both frames.

    Returns ``(gab, gba, dA, dB, rel)``: ``gab`` vertices of b against a (a's frame),
    ``gba`` vertices of a against b (b's frame), ``dA = (ca - cb)/ea``, ``dB = (ca - cb)/eb``,
    ``rel = eb/ea``.
    """
    dab = ca - cb
    dA = dab * ea.conj()  # eq. (1): a - b in a's frame
    dB = dab * eb.conj()  # a - b in b's frame
    rel = eb * ea.conj()
    gab = _vertex_gaps(-dA, rel, hla, hwa, hlb, hwb)
    gba = _vertex_gaps(dB, rel.conj(), hlb, hwb, hla, hwa)
    return gab, gba, dA, dB, rel


def _prepare(
    ca: ArrayLike, phia: ArrayLike, la: ArrayLike, wa: ArrayLike,
    cb: ArrayLike, phib: ArrayLike, lb: ArrayLike, wb: ArrayLike,
) -> list[NDArray]:
    """Broadcast the 8 inputs to arrays of one shape."""
    arrs = [
        np.asarray(ca, dtype=complex), np.asarray(phia, dtype=float),
        np.asarray(la, dtype=float), np.asarray(wa, dtype=float),
        np.asarray(cb, dtype=complex), np.asarray(phib, dtype=float),
        np.asarray(lb, dtype=float), np.asarray(wb, dtype=float),
    ]
    return list(np.broadcast_arrays(*arrs))


def _canonical(
    ca: NDArray, phia: NDArray, la: NDArray, wa: NDArray,
    cb: NDArray, phib: NDArray, lb: NDArray, wb: NDArray,
) -> tuple[NDArray[np.bool_], list[NDArray]]:
    """Order each pair canonically: swap a and b where a > b lexicographically.

    Makes results exactly symmetric under swapping the arguments (numpy's complex product
    may use FMA, so the same formula with a and b exchanged can round differently).
    Returns the swap mask and the 8 reordered arrays.
    """
    swap = _lex_greater([ca.real, ca.imag, phia, la, wa], [cb.real, cb.imag, phib, lb, wb])
    a, b = [ca, phia, la, wa], [cb, phib, lb, wb]
    if swap.any():
        a, b = (
            [np.where(swap, y, x) for x, y in zip(a, b, strict=True)],
            [np.where(swap, x, y) for x, y in zip(a, b, strict=True)],
        )
    return swap, [*a, *b]


def paper_distance(
    ca: ArrayLike, phia: ArrayLike, la: ArrayLike, wa: ArrayLike,
    cb: ArrayLike, phib: ArrayLike, lb: ArrayLike, wb: ArrayLike,
) -> NDArray[np.float64]:
    """The paper's vertex-only rectangle distance d_ij (§2.2).

    ``d_ab = min(min_k d_a(vertex_k of b), min_k d_b(vertex_k of a))``.

    For disjoint boxes this is the exact Euclidean distance (the closest pair of two disjoint
    convex polygons always has a vertex at one end). It is NOT an overlap test: overlapping
    boxes need not contain each other's vertices, e.g. two 4x1 boxes crossed like '+' give
    1.5. Use :func:`signed_distance` for anything that must see overlap.

    Parameters
    ----------
    ca, phia, la, wa : array_like
        Box a: centre (complex), heading, length, width.
    cb, phib, lb, wb : array_like
        Box b.

    Returns
    -------
    numpy.ndarray of float
        d_ab, broadcast shape.
    """
    arrs = _prepare(ca, phia, la, wa, cb, phib, lb, wb)
    _, (ca, phia, la, wa, cb, phib, lb, wb) = _canonical(*arrs)
    ea, eb = np.exp(1j * phia), np.exp(1j * phib)
    gab, gba, *_ = _gaps(ca, ea, 0.5 * la, 0.5 * wa, cb, eb, 0.5 * lb, 0.5 * wb)
    g = np.concatenate([gab, gba], axis=-1)
    return _scalar(np.sqrt(np.min(g.real**2 + g.imag**2, axis=-1)))


def _lex_greater(keys_a: list[NDArray], keys_b: list[NDArray]) -> NDArray[np.bool_]:
    """Elementwise lexicographic ``keys_a > keys_b``."""
    gt = np.zeros(keys_a[0].shape, dtype=bool)
    eq = np.ones(keys_a[0].shape, dtype=bool)
    for ka, kb in zip(keys_a, keys_b, strict=True):
        gt |= eq & (ka > kb)
        eq &= ka == kb
    return gt


def signed_distance(
    ca: ArrayLike, phia: ArrayLike, la: ArrayLike, wa: ArrayLike,
    cb: ArrayLike, phib: ArrayLike, lb: ArrayLike, wb: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """Signed distance between boxes a and b and its gradient with respect to ``ca``.

    SPEC §2. Separating axes are the edge normals of both boxes; on each axis the push-out is
    ``o = min(max_b - min_a, max_a - min_b) = h_a + h_b - |t|`` (``h`` the projected
    half-extents, ``t`` the projected centre offset).

    * Disjoint (some ``o < 0``): ``sd`` is the exact Euclidean distance (equal to
      :func:`paper_distance`) and ``n = (p_a - p_b) / |p_a - p_b|`` for the closest points
      (a vertex and its clamped projection on the other box; the first minimiser among the
      8 vertex-box candidates).
    * Touching or overlapping: ``sd = -min o`` (the penetration depth, 0 when touching) and
      ``n`` is the minimising axis, oriented to push a out of b.

    Headings are held fixed. Swapping a and b gives the same ``sd`` and exactly ``-n``:
    ties are broken in a canonical order of the pair (so only bit-identical boxes, whose
    gradient is undefined, get the same ``n`` both ways).

    Parameters
    ----------
    ca, phia, la, wa : array_like
        Box a: centre (complex), heading, length, width.
    cb, phib, lb, wb : array_like
        Box b.

    Returns
    -------
    sd : numpy.ndarray of float
        Signed distance, negative = penetration depth.
    n : numpy.ndarray of complex
        Unit gradient ``d sd / d ca`` (``d sd / d cb = -n``).
    """
    arrs = _prepare(ca, phia, la, wa, cb, phib, lb, wb)
    # Canonical order: compute with (a, b) swapped where a > b, negate n at the end.
    swap, (ca, phia, la, wa, cb, phib, lb, wb) = _canonical(*arrs)
    ea, eb = np.exp(1j * phia), np.exp(1j * phib)  # one exp per box
    hla, hwa, hlb, hwb = 0.5 * la, 0.5 * wa, 0.5 * lb, 0.5 * wb
    gab, gba, dA, dB, rel = _gaps(ca, ea, hla, hwa, cb, eb, hlb, hwb)

    # SAT on the axes ea, i ea, eb, i eb: o = h_a + h_b - |t|.
    cr, sr = np.abs(rel.real), np.abs(rel.imag)
    t = np.stack([dA.real, dA.imag, dB.real, dB.imag], axis=-1)
    h = np.stack(
        [
            hla + (hlb * cr + hwb * sr),
            hwa + (hlb * sr + hwb * cr),
            hlb + (hla * cr + hwa * sr),
            hwb + (hla * sr + hwa * cr),
        ],
        axis=-1,
    )
    o = h - np.abs(t)
    k = np.argmin(o, axis=-1)[..., None]
    o_min = np.take_along_axis(o, k, axis=-1)[..., 0]
    t_min = np.take_along_axis(t, k, axis=-1)[..., 0]
    axes = np.stack([ea, 1j * ea, eb, 1j * eb], axis=-1)
    n_sat = np.take_along_axis(axes, k, axis=-1)[..., 0]
    n_sat = np.where(t_min < 0, -n_sat, n_sat)

    # Closest points among the 8 vertex-box candidates. The vector from b's point to a's
    # point is -gab (a's frame) for a vertex of b, +gba (b's frame) for a vertex of a.
    g = np.concatenate([gab, gba], axis=-1)
    g2 = g.real**2 + g.imag**2
    m = np.argmin(g2, axis=-1)[..., None]
    dist = np.sqrt(np.take_along_axis(g2, m, axis=-1)[..., 0])
    g_min = np.take_along_axis(g, m, axis=-1)[..., 0]
    m = m[..., 0]
    world = np.where(m < 4, -g_min * ea, g_min * eb)

    disjoint = o_min < 0
    closest = disjoint & (dist > 0)
    sd = np.where(disjoint, dist, 0.0 - o_min)  # 0.0 - x: touching gives +0.0, not -0.0
    n = np.where(closest, world / np.where(closest, dist, 1.0), n_sat)
    n = np.where(swap, -n, n)
    return _scalar(sd), _scalar(n)


def bounding_radius(l: ArrayLike, w: ArrayLike) -> NDArray[np.float64]:  # noqa: E741
    """Radius of the circle circumscribing an ``l x w`` box: ``hypot(l, w) / 2``."""
    return _scalar(0.5 * np.hypot(np.asarray(l, dtype=float), np.asarray(w, dtype=float)))


def _sort_pairs(i: NDArray, j: NDArray) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    i = i.astype(np.int64, copy=False)
    j = j.astype(np.int64, copy=False)
    order = np.lexsort((j, i))
    return i[order], j[order]


def _empty_pairs() -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    return np.zeros(0, np.int64), np.zeros(0, np.int64)


def candidate_pairs(
    c: ArrayLike, radius: ArrayLike, cutoff: float
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """All pairs ``i < j`` whose bounding circles are within ``cutoff``.

    A pair is kept iff ``|c_i - c_j| - r_i - r_j <= cutoff``; since the boxes lie inside
    their circles, every pair with signed distance ``<= cutoff`` is kept. Cost ~ O(N + pairs):
    a k-d tree finds the pairs within ``cutoff + 2 max(r)``, then the test is applied exactly
    (small N: brute force, same result).

    Parameters
    ----------
    c : array_like of complex, shape (N,)
        Centres.
    radius : array_like of float, shape (N,) or scalar
        Bounding radii (:func:`bounding_radius`).
    cutoff : float
        Gap between circles below which a pair is a candidate.

    Returns
    -------
    i, j : numpy.ndarray of int64
        Pair indices, ``i < j``, sorted lexicographically.
    """
    c = np.asarray(c, dtype=complex).ravel()
    n = c.size
    r = np.broadcast_to(np.asarray(radius, dtype=float), (n,))
    if n < 2:
        return _empty_pairs()
    reach = float(cutoff) + 2.0 * float(r.max())
    if not reach >= 0.0:
        return _empty_pairs()
    if n * (n - 1) // 2 <= _BRUTE_MAX:
        i, j = np.triu_indices(n, 1)
    else:
        xy = np.column_stack([c.real, c.imag])
        # Slightly generous radius: the exact test below decides.
        ij = cKDTree(xy).query_pairs(reach * (1 + 1e-9) + 1e-12, output_type="ndarray")
        i, j = ij[:, 0], ij[:, 1]
        lo = np.minimum(i, j)
        j = np.maximum(i, j)
        i = lo
    keep = np.abs(c[i] - c[j]) - r[i] - r[j] <= cutoff
    return _sort_pairs(i[keep], j[keep])


def candidate_pairs_between(
    ca: ArrayLike, ra: ArrayLike, cb: ArrayLike, rb: ArrayLike, cutoff: float
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """All pairs ``(i, k)``, i in set a, k in set b, with bounding circles within ``cutoff``.

    A pair is kept iff ``|ca_i - cb_k| - ra_i - rb_k <= cutoff``. Cost ~ O(N_a + N_b + pairs):
    a k-d tree on set a is queried around each member of b with its own reach
    ``rb_k + cutoff + max(ra)``, so one large member of b (a wall) does not widen the search
    for the others.

    Parameters
    ----------
    ca : array_like of complex, shape (Na,)
        Centres of set a (e.g. agents).
    ra : array_like of float, shape (Na,) or scalar
        Their bounding radii.
    cb : array_like of complex, shape (Nb,)
        Centres of set b (e.g. obstacles).
    rb : array_like of float, shape (Nb,) or scalar
        Their bounding radii.
    cutoff : float
        Gap between circles below which a pair is a candidate.

    Returns
    -------
    i, k : numpy.ndarray of int64
        Indices into a and b, sorted lexicographically.
    """
    ca = np.asarray(ca, dtype=complex).ravel()
    cb = np.asarray(cb, dtype=complex).ravel()
    na, nb = ca.size, cb.size
    ra = np.broadcast_to(np.asarray(ra, dtype=float), (na,))
    rb = np.broadcast_to(np.asarray(rb, dtype=float), (nb,))
    if na == 0 or nb == 0:
        return _empty_pairs()
    if na * nb <= _BRUTE_MAX:
        i, k = np.divmod(np.arange(na * nb, dtype=np.int64), nb)
    else:
        reach = rb + (float(cutoff) + float(ra.max()))
        ok = np.flatnonzero(reach >= 0.0)
        if ok.size == 0:
            return _empty_pairs()
        tree = cKDTree(np.column_stack([ca.real, ca.imag]))
        hits = tree.query_ball_point(
            np.column_stack([cb.real[ok], cb.imag[ok]]), reach[ok] * (1 + 1e-9) + 1e-12
        )
        counts = np.fromiter((len(h) for h in hits), dtype=np.int64, count=ok.size)
        if counts.sum() == 0:
            return _empty_pairs()
        i = np.concatenate([np.asarray(h, dtype=np.int64) for h in hits if h])
        k = np.repeat(ok, counts)
    keep = np.abs(ca[i] - cb[k]) - ra[i] - rb[k] <= cutoff
    return _sort_pairs(i[keep], k[keep])
