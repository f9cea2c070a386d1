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


_Arrays = list[NDArray]


def _prepare(
    ca: ArrayLike, phia: ArrayLike, la: ArrayLike, wa: ArrayLike,
    cb: ArrayLike, phib: ArrayLike, lb: ArrayLike, wb: ArrayLike,
    ea: ArrayLike | None, eb: ArrayLike | None,
) -> _Arrays:
    """Broadcast the inputs to one shape: 12 real arrays, box a then box b.

    The order is ``ax, ay, cos_a, sin_a, la, wa, bx, by, cos_b, sin_b, lb, wb``; the heading
    enters through ``e = exp(1j*phi)``, evaluated once per box (or given by the caller).
    """
    ca = np.asarray(ca, dtype=complex)
    cb = np.asarray(cb, dtype=complex)
    ea = np.exp(1j * np.asarray(phia, dtype=float)) if ea is None else np.asarray(ea, complex)
    eb = np.exp(1j * np.asarray(phib, dtype=float)) if eb is None else np.asarray(eb, complex)
    arrs = [
        ca.real, ca.imag, ea.real, ea.imag, np.asarray(la, float), np.asarray(wa, float),
        cb.real, cb.imag, eb.real, eb.imag, np.asarray(lb, float), np.asarray(wb, float),
    ]
    return list(np.broadcast_arrays(*arrs))


def _canonical(arrs: _Arrays) -> tuple[NDArray[np.bool_], _Arrays]:
    """Swap a and b where a sorts after b (lexicographically on x, y, cos, sin, l, w)."""
    a, b = arrs[:6], arrs[6:]
    swap = np.zeros(a[0].shape, dtype=bool)
    eq = np.ones(a[0].shape, dtype=bool)
    for ka, kb in zip(a, b, strict=True):
        swap |= eq & (ka > kb)
        eq &= ka == kb
        if not eq.any():
            break
    new_a = [np.where(swap, y, x) for x, y in zip(a, b, strict=True)]
    new_b = [np.where(swap, x, y) for x, y in zip(a, b, strict=True)]
    return swap, new_a + new_b


class _Pair:
    """Relative frames of a pair of boxes (shared by both distances).

    Written in real arithmetic, one rounding per operation, so that exchanging a and b
    reproduces every quantity exactly (negated or permuted): dA <-> -dB, rs -> -rs, and
    the two vertex groups trade places.
    """

    __slots__ = ("ca", "cb", "dA", "dB", "hla", "hlb", "hwa", "hwb", "rc", "rs", "sa", "sb")

    def __init__(self, arrs: _Arrays) -> None:
        ax, ay, self.ca, self.sa, la, wa, bx, by, self.cb, self.sb, lb, wb = arrs
        self.hla, self.hwa, self.hlb, self.hwb = 0.5 * la, 0.5 * wa, 0.5 * lb, 0.5 * wb
        dx, dy = ax - bx, ay - by
        # eq. (1): c_a - c_b in a's frame (dA) and in b's frame (dB)
        self.dA = (self.ca * dx + self.sa * dy, self.ca * dy - self.sa * dx)
        self.dB = (self.cb * dx + self.sb * dy, self.cb * dy - self.sb * dx)
        # exp(1j*(phib - phia)): b's axes seen from a
        self.rc = self.cb * self.ca + self.sb * self.sa
        self.rs = self.sb * self.ca - self.cb * self.sa

    def groups(self) -> tuple[tuple, tuple]:
        """The two vertex groups: (centre, ux, uy, hl, hw) of box 2 in box 1's frame.

        Group 0: vertices of b against a (a's frame); group 1: vertices of a against b.
        A vertex is ``centre + sx*ux + sy*uy`` (sx, sy = +-1).
        """
        rc, rs = self.rc, self.rs
        g0 = (
            (-self.dA[0], -self.dA[1]),
            (rc * self.hlb, rs * self.hlb),
            (-rs * self.hwb, rc * self.hwb),
            self.hla,
            self.hwa,
        )
        g1 = (
            self.dB,
            (rc * self.hla, -rs * self.hla),
            (rs * self.hwa, rc * self.hwa),
            self.hlb,
            self.hwb,
        )
        return g0, g1


def _closest_in_group(
    centre: tuple, ux: tuple, uy: tuple, hl: NDArray, hw: NDArray, need_gap: bool = True
) -> tuple[NDArray, NDArray | None, NDArray | None]:
    """Smallest vertex gap of one group: (g2, gx, gy), gap = vertex - clamp(vertex).

    |gap| is the paper's d_1(vertex) (§2.2). Ties go to the first vertex (CCW order).
    """
    px, py = ux[0] + uy[0], ux[1] + uy[1]  # corner (+, +)
    mx, my = ux[0] - uy[0], ux[1] - uy[1]  # corner (+, -)
    nhl, nhw = -hl, -hw
    g2_min = gx_min = gy_min = None
    for sx, sy in ((mx, my), (px, py), (-mx, -my), (-px, -py)):  # CCW: (+-) (++) (-+) (--)
        vx, vy = centre[0] + sx, centre[1] + sy
        gx = vx - np.minimum(np.maximum(vx, nhl), hl)  # vertex - clamp(vertex, box)
        gy = vy - np.minimum(np.maximum(vy, nhw), hw)
        g2 = gx * gx + gy * gy
        if g2_min is None:
            g2_min, gx_min, gy_min = g2, gx, gy
        elif need_gap:
            better = g2 < g2_min
            g2_min = np.minimum(g2, g2_min)
            gx_min = np.where(better, gx, gx_min)
            gy_min = np.where(better, gy, gy_min)
        else:
            g2_min = np.minimum(g2, g2_min)
    return g2_min, gx_min, gy_min


def paper_distance(
    ca: ArrayLike, phia: ArrayLike, la: ArrayLike, wa: ArrayLike,
    cb: ArrayLike, phib: ArrayLike, lb: ArrayLike, wb: ArrayLike,
    *, ea: ArrayLike | None = None, eb: ArrayLike | None = None,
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
    ea, eb : array_like of complex, optional
        ``exp(1j*phia)``, ``exp(1j*phib)`` if the caller has them (e.g. computed once per
        agent, then gathered per pair); then ``phia``/``phib`` are not read.

    Returns
    -------
    numpy.ndarray of float
        d_ab, broadcast shape; exactly symmetric in a and b.
    """
    g0, g1 = _Pair(_prepare(ca, phia, la, wa, cb, phib, lb, wb, ea, eb)).groups()
    d2 = np.minimum(_closest_in_group(*g0, need_gap=False)[0],
                    _closest_in_group(*g1, need_gap=False)[0])
    return _scalar(np.sqrt(d2))


def _signed_core(arrs: _Arrays) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """sd, n (as nx, ny) in the given order, and where a tie made the order matter."""
    p = _Pair(arrs)

    # SAT on the axes e_a, i e_a, e_b, i e_b: o = h_a + h_b - |t|; ties -> first axis.
    cr, sr = np.abs(p.rc), np.abs(p.rs)
    axes = (
        (p.hla + (p.hlb * cr + p.hwb * sr), p.dA[0], p.ca, p.sa),
        (p.hwa + (p.hlb * sr + p.hwb * cr), p.dA[1], -p.sa, p.ca),
        (p.hlb + (p.hla * cr + p.hwa * sr), p.dB[0], p.cb, p.sb),
        (p.hwb + (p.hla * sr + p.hwa * cr), p.dB[1], -p.sb, p.cb),
    )
    os = [h - np.abs(t) for h, t, _, _ in axes]
    o_min = np.minimum(np.minimum(os[0], os[1]), np.minimum(os[2], os[3]))
    t_min, ux, uy = axes[3][1:]
    for o, (_, t, axx, axy) in zip(os[2::-1], axes[2::-1], strict=True):  # first wins
        at = o == o_min
        t_min = np.where(at, t, t_min)
        ux = np.where(at, axx, ux)
        uy = np.where(at, axy, uy)
    flip = t_min < 0  # orient the axis to push a out of b
    ux = np.where(flip, -ux, ux)
    uy = np.where(flip, -uy, uy)
    n_min = sum((o == o_min).view(np.int8) for o in os)
    sat_tie = (n_min > 1) | (t_min == 0)

    # Closest points among the 8 vertex-box candidates. The vector from b's point to a's
    # point is -gap in a's frame (vertex of b) or +gap in b's frame (vertex of a).
    g0, g1 = p.groups()
    d2_0, gx0, gy0 = _closest_in_group(*g0)
    d2_1, gx1, gy1 = _closest_in_group(*g1)
    use1 = d2_1 < d2_0
    dist = np.sqrt(np.minimum(d2_0, d2_1))
    wx = np.where(use1, p.cb * gx1 - p.sb * gy1, p.sa * gy0 - p.ca * gx0)
    wy = np.where(use1, p.sb * gx1 + p.cb * gy1, -(p.sa * gx0 + p.ca * gy0))

    disjoint = o_min < 0
    closest = disjoint & (dist > 0)
    sd = np.where(disjoint, dist, 0.0 - o_min)  # 0.0 - x: touching gives +0.0, not -0.0
    inv = 1.0 / np.where(closest, dist, 1.0)
    nx = np.where(closest, wx * inv, ux)
    ny = np.where(closest, wy * inv, uy)
    tie = np.where(closest, d2_0 == d2_1, sat_tie)
    return sd, nx, ny, tie


def signed_distance(
    ca: ArrayLike, phia: ArrayLike, la: ArrayLike, wa: ArrayLike,
    cb: ArrayLike, phib: ArrayLike, lb: ArrayLike, wb: ArrayLike,
    *, ea: ArrayLike | None = None, eb: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """Signed distance between boxes a and b and its gradient with respect to ``ca``.

    SPEC §2. Separating axes are the edge normals of both boxes; on each axis the push-out is
    ``o = min(max_b - min_a, max_a - min_b) = h_a + h_b - |t|`` (``h`` the projected
    half-extents, ``t`` the projected offset of the centres).

    * Disjoint (some ``o < 0``): ``sd`` is the exact Euclidean distance (bit for bit
      :func:`paper_distance`) and ``n = (p_a - p_b) / |p_a - p_b|`` for the closest points
      (a vertex and its clamped projection on the other box, the first minimiser among the
      8 vertex-box candidates).
    * Touching or overlapping: ``sd = -min o`` (the penetration depth, 0 when touching) and
      ``n`` is the minimising axis (the first of the four on ties), oriented to push a out
      of b.

    Headings are held fixed. Swapping a and b gives exactly the same ``sd`` and exactly
    ``-n``: where a tie makes the choice depend on the argument order, the pair is
    re-evaluated in a canonical order (only bit-identical boxes, whose gradient is undefined,
    get the same ``n`` both ways).

    Parameters
    ----------
    ca, phia, la, wa : array_like
        Box a: centre (complex), heading, length, width.
    cb, phib, lb, wb : array_like
        Box b.
    ea, eb : array_like of complex, optional
        ``exp(1j*phia)``, ``exp(1j*phib)`` if the caller has them (e.g. computed once per
        agent, then gathered per pair); then ``phia``/``phib`` are not read.

    Returns
    -------
    sd : numpy.ndarray of float
        Signed distance, negative = penetration depth.
    n : numpy.ndarray of complex
        Unit gradient ``d sd / d ca`` (``d sd / d cb = -n``).
    """
    arrs = _prepare(ca, phia, la, wa, cb, phib, lb, wb, ea, eb)
    sd, nx, ny, tie = _signed_core(arrs)
    if tie.any():
        # Re-evaluate the ties in canonical order (a <= b), negating n where swapped.
        swap, sub = _canonical([x[tie] for x in arrs])
        _, nxk, nyk, _ = _signed_core(sub)
        nx[tie] = np.where(swap, -nxk, nxk)
        ny[tie] = np.where(swap, -nyk, nyk)
    return _scalar(sd), _scalar(nx + 1j * ny)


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
