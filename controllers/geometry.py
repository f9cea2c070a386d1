"""Rectangle geometry: body frames and distances (paper §2.2, eq. 1; docs/paper.md §2).

A box is ``(c, phi, l, w)``: centre ``c`` (complex ``x + 1j*y``), heading ``phi`` (radians,
angle of the body x-axis, counter-clockwise), length ``l`` along body x, width ``w`` along
body y. Every function broadcasts over numpy arrays; scalar inputs give numpy scalars.
Finding the pairs close enough to measure is :mod:`controllers.neighbours`.

Pure numpy + scipy: no simulator imports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "as_scalar",
    "bounding_radius",
    "box_table",
    "box_vertices",
    "closest_features",
    "paper_distance",
    "point_box_distance",
    "signed_distance",
    "signed_distance_indexed",
    "to_body",
]

# Unit corners (+-1, +-1) in counter-clockwise order: (+,-), (+,+), (-,+), (-,-).
_SX = np.array([1.0, 1.0, -1.0, -1.0])
_SY = np.array([-1.0, 1.0, 1.0, -1.0])

# signed_distance, chosen by measurement: pairs per block of the vectorized core. It keeps
# the stacked temporaries small: larger ones page-faulted on every call (glibc returns freed
# memory above ~128 kB to the OS), which cost more than the per-call overhead.
_BLOCK = 2048


def as_scalar(x: NDArray) -> NDArray:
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
    return as_scalar((q - c) * np.exp(-1j * phi))  # eq. (1)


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
    return as_scalar(np.hypot(dx, dy))


# The pair array from _prepare has 12 rows per pair: 0-1 centre of a (x, y), 2-3 centre of
# b, 4-7 cos a, cos b, sin a, sin b, 8-11 la, lb, wa, wb. Rows 4-11 reshape to [quantity,
# box] blocks, so that one quantity of both boxes is one contiguous operand and both boxes
# (both frames, both vertex groups) go through the same numpy call.
_SWAP = np.array([2, 3, 0, 1, 5, 4, 7, 6, 9, 8, 11, 10])  # the rows of (b, a)
_KEY = ((0, 2), (1, 3), (4, 5), (6, 7), (8, 9), (10, 11))  # a's and b's x, y, cos, sin, l, w

# Products of rc or rs with the half sizes of the other box, indexed [ux/uy, x/y, group]:
# _U_ROW picks rc or rs from R = [rc, rs], _U_SIGN[0] gives the sign. Signed, they are the
# half axes of the box owning each vertex group, g0 ux = (rc, rs) hlb, uy = (-rs, rc) hwb,
# g1 ux = (rc, -rs) hla, uy = (rs, rc) hwa; from |rc|, |rs| (_U_SIGN[1]), ux + uy is that
# box's half extent on the other box's axes, [x/y, box], as the SAT needs it.
_U_ROW = np.array([[[0, 0], [1, 1]], [[1, 1], [0, 0]]])
_U_SIGN = np.array([[[[1.0, 1.0], [1.0, -1.0]], [[-1.0, 1.0], [1.0, 1.0]]],
                    np.ones((2, 2, 2))])[..., None]  # signed, absolute
_GROUP_SIGN = np.array([[-1.0], [1.0]])  # group 0 sees c_b - c_a = -dA, group 1 sees +dB
# Where the columns x, y, cos, sin, l, w of a box_table row go in the pair array, for box a
# and for box b.
_A_ROWS = np.array([0, 1, 4, 6, 8, 10])
_B_ROWS = np.array([2, 3, 5, 7, 9, 11])


def _prepare(
    ca: ArrayLike, phia: ArrayLike, la: ArrayLike, wa: ArrayLike,
    cb: ArrayLike, phib: ArrayLike, lb: ArrayLike, wb: ArrayLike,
    ea: ArrayLike | None, eb: ArrayLike | None,
) -> NDArray[np.float64]:
    """The inputs broadcast into one real array of shape ``(12, *shape)`` (rows above).

    The heading enters through ``e = exp(1j*phi)``, evaluated once per box (or given by the
    caller). One array lets the swap of a and b and the selection of ties act on all
    quantities at once.
    """
    ca = np.asarray(ca, dtype=complex)
    cb = np.asarray(cb, dtype=complex)
    ea = np.exp(1j * np.asarray(phia, dtype=float)) if ea is None else np.asarray(ea, complex)
    eb = np.exp(1j * np.asarray(phib, dtype=float)) if eb is None else np.asarray(eb, complex)
    cols = (
        ca.real, ca.imag, cb.real, cb.imag, ea.real, eb.real, ea.imag, eb.imag,
        np.asarray(la, float), np.asarray(lb, float), np.asarray(wa, float), np.asarray(wb, float),
    )
    shape = ca.shape
    if shape and all(x.shape == shape for x in cols):  # one pair per element: one copy
        return np.concatenate(cols).reshape(12, *shape)
    Q = np.empty((12, *np.broadcast(*cols).shape))
    for k, x in enumerate(cols):
        Q[k] = x  # assignment broadcasts: no broadcast_to views
    return Q


def _swap_mask(Q: NDArray) -> NDArray[np.bool_]:
    """Where box a sorts after box b (lexicographically on x, y, cos, sin, l, w)."""
    swap = Q[0] > Q[2]
    eq = Q[0] == Q[2]
    for i, j in _KEY[1:]:
        if not eq.any():  # usually decided by x alone
            break
        swap |= eq & (Q[i] > Q[j])
        eq &= Q[i] == Q[j]
    return swap


def _canonical(Q: NDArray) -> tuple[NDArray[np.bool_], NDArray]:
    """Swap a and b where a sorts after b: the mask and the pairs in canonical order."""
    swap = _swap_mask(Q)
    return swap, np.where(swap, Q.take(_SWAP, axis=0), Q)


def _frames(Q: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Relative frames of the pairs in ``Q`` (shape ``(12, M)``).

    Returns ``T, H, u, proj``. ``T[:, k]`` is ``c_a - c_b`` in box k's frame (eq. 1):
    ``T = [[dA_x, dB_x], [dA_y, dB_y]]``; ``H = [[hla, hlb], [hwa, hwb]]`` the half sizes;
    ``u`` the half axes of the box owning each vertex group in the frame of the other, and
    ``proj`` the half extents of each box on the other's axes (see ``_U_ROW``), both from
    ``rc + 1j*rs = exp(1j*(phib - phia))`` (b's axes seen from a).

    Real arithmetic, one rounding per operation (the signs are exact), so that exchanging
    a and b reproduces every quantity exactly (negated or permuted): dA <-> -dB, rs -> -rs,
    and the two vertex groups trade places.
    """
    m = Q.shape[1]
    d = Q[0:2] - Q[2:4]  # [dx, dy]
    e = Q[4:8].reshape(2, 2, m)  # [[ca, cb], [sa, sb]]
    p, q = e * d[:, None], e * d[::-1, None]  # [[c dx], [s dy]], [[c dy], [s dx]]
    T = np.empty((2, 2, m))
    np.add(p[0], p[1], out=T[0])  # c dx + s dy
    np.subtract(q[0], q[1], out=T[1])  # c dy - s dx
    p, q = e[:, 0] * e[:, 1], e[:, 0] * e[::-1, 1]  # [ca cb, sa sb], [ca sb, sa cb]
    R = np.empty((2, 2, m))  # [[rc, rs], [|rc|, |rs|]]
    np.add(p[0], p[1], out=R[0, 0])
    np.subtract(q[0], q[1], out=R[0, 1])
    np.abs(R[0], out=R[1])
    H = 0.5 * Q[8:12].reshape(2, 2, m)
    u = R.take(_U_ROW, axis=1) * (H[:, None, ::-1] * _U_SIGN)  # (-rs) hwb = -(rs hwb): exact
    return T, H, u[0], u[1, 0] + u[1, 1]


def _vertex_gaps(T: NDArray, H: NDArray, u: NDArray) -> tuple[NDArray, NDArray]:
    """Gaps ``vertex - clamp(vertex, box)`` of the 8 vertex-box candidates and their squares.

    Returns ``gap`` of shape ``(4, 2, 2, M)`` (vertex, x/y, group) and ``gap2`` of shape
    ``(4, 2, M)``; group k is measured in box k's frame (group 0: b's vertices against a,
    group 1: a's against b). The vertices are stored in the order (+-) (-+) (++) (--), i.e.
    CCW vertices 0, 2, 1, 3: the halves ``[:2]`` and ``[2:]`` pair 0 with 1 and 2 with 3.
    |gap| is the paper's d_1(vertex) (§2.2).
    """
    corner_m, corner_p = u[0] - u[1], u[0] + u[1]  # corners (+, -) and (+, +)
    centre = T * _GROUP_SIGN  # the owner's centre: -dA (group 0), +dB (group 1)
    v = np.empty((4, *T.shape))
    np.add(centre, corner_m, out=v[0])
    np.subtract(centre, corner_m, out=v[1])
    np.add(centre, corner_p, out=v[2])
    np.subtract(centre, corner_p, out=v[3])
    clamp = np.maximum(v, -H)
    np.minimum(clamp, H, out=clamp)
    gap = np.subtract(v, clamp, out=v)  # in place: fewer large temporaries
    gap2 = np.multiply(gap, gap, out=clamp)
    return gap, gap2[:, 0] + gap2[:, 1]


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
    Q = _prepare(ca, phia, la, wa, cb, phib, lb, wb, ea, eb)
    shape = Q.shape[1:]
    Q = Q.reshape(12, -1)
    d2 = np.empty(Q.shape[1])
    for start in range(0, len(d2), _BLOCK):  # blocks: see _signed_blocks
        b = slice(start, start + _BLOCK)
        T, H, u, _ = _frames(Q[:, b])
        d2[b] = _vertex_gaps(T, H, u)[1].min(axis=(0, 1))
    return as_scalar(np.sqrt(d2).reshape(shape))


def _sat_axis(
    T: NDArray, e: NDArray, o: NDArray, o_min: NDArray
) -> tuple[NDArray, NDArray]:
    """The SAT push-out axis ``[ux, uy]`` and where a tie made the order of a and b matter.

    The axis is the first of e_a, i e_a, e_b, i e_b with ``o == o_min``, oriented to push a
    out of b. ``T``, ``o`` are stacked [x/y, box], ``e = [[ca, cb], [sa, sb]]``. Per axis,
    the offset t and the unit axis sit in one array, so that one np.where per axis picks
    all three.
    """
    z = np.empty((3, *T.shape))  # [t / ux / uy, x/y, box]
    z[0] = T
    z[1, 0] = e[0]
    np.negative(e[1], out=z[1, 1])
    z[2] = e[::-1]
    at = o == o_min
    sel = z[:, 1, 1]  # the axes in order: (x, a), (y, a), (x, b), (y, b); ties -> first
    for j, k in ((0, 1), (1, 0), (0, 0)):
        sel = np.where(at[j, k], z[:, j, k], sel)
    t_min, axis = sel[0], sel[1:]
    np.negative(axis, out=axis, where=t_min < 0)
    n_min = at.view(np.int8)  # how many axes attain o_min
    n_min = n_min[0] + n_min[1]
    return axis, (n_min[0] + n_min[1] > 1) | (t_min == 0)


def _signed_block(Q: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """sd, n = [nx, ny] and tie for the pairs in ``Q`` (shape ``(12, M)``), in given order.

    ``tie`` marks where a tie between SAT axes made the order of a and b matter (touching
    or overlapping boxes only); ties between closest points are settled here.
    """
    m = Q.shape[1]
    e = Q[4:8].reshape(2, 2, m)  # [[ca, cb], [sa, sb]]
    T, H, u, proj = _frames(Q)
    # SAT on the axes e_a, i e_a, e_b, i e_b: o = h_a + h_b - |t|, stacked [x/y, box]
    o = (H + proj) - np.abs(T)
    o_min = np.minimum(o[0], o[1])  # [min(o0, o1), min(o2, o3)]
    o_min = np.minimum(o_min[0], o_min[1])

    # Closest points among the 8 vertex-box candidates: the first smallest gap per group, by
    # a two-round tournament (strict <, so ties go to the earlier CCW vertex).
    gap, gap2 = _vertex_gaps(T, H, u)
    better = gap2[2:] < gap2[:2]  # vertex 1 vs 0 and 3 vs 2
    d2 = np.minimum(gap2[2:], gap2[:2])
    g = np.where(better[:, None], gap[2:], gap[:2])
    better = d2[1] < d2[0]  # {2, 3} vs {0, 1}
    d2 = np.minimum(d2[1], d2[0])
    g = np.where(better, g[1], g[0])  # [gx, gy] per group
    # The vector from b's point to a's point, in the world frame: -gap rotated by e_a
    # (group 0) or +gap rotated by e_b (group 1), term by term as in w[x/y, group].
    cg, cg_swap = e * g, e * g[::-1]  # [[c gx], [s gy]], [[c gy], [s gx]]
    w = np.empty((2, 2, m))
    np.subtract(cg[1, 0], cg[0, 0], out=w[0, 0])  # sa gy0 - ca gx0
    np.subtract(cg[0, 1], cg[1, 1], out=w[0, 1])  # cb gx1 - sb gy1
    wy = cg_swap[1] + cg_swap[0]  # s gx + c gy
    np.negative(wy[0], out=w[1, 0])
    w[1, 1] = wy[1]
    d2_0, d2_1 = d2[0], d2[1]
    group1 = d2_1 < d2_0
    tie = d2_0 == d2_1
    if tie.any():
        # Both groups attain the distance: take the group that the canonical order (a
        # sorts before b) takes, group 1 where a sorts after b. Exchanging a and b swaps
        # the groups exactly (see _frames), so this equals evaluating (b, a) and negating.
        at = np.flatnonzero(tie)
        group1[at] = _swap_mask(Q[:, at])
    w = np.where(group1, w[:, 1], w[:, 0])
    dist = np.sqrt(np.minimum(d2_0, d2_1))

    disjoint = o_min < 0
    closest = disjoint & (dist > 0)
    if closest.all():  # the usual case (separated boxes): no SAT axis needed
        return dist, w * (1.0 / dist), np.zeros(m, dtype=bool)
    axis, sat_tie = _sat_axis(T, e, o, o_min)
    sd = np.where(disjoint, dist, 0.0 - o_min)  # 0.0 - x: touching gives +0.0, not -0.0
    inv = 1.0 / np.where(closest, dist, 1.0)
    n = np.where(closest, w * inv, axis)
    return sd, n, ~closest & sat_tie


def _signed_blocks(Q: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """:func:`_signed_block` over blocks of at most ``_BLOCK`` pairs.

    The stacked temporaries hold up to 16 values per pair; blocks keep them in cache and out
    of the allocator's mmap path (whole-array temporaries made 10,000 pairs ~40% slower).
    """
    m = Q.shape[1]
    if m <= _BLOCK:
        return _signed_block(Q)
    sd, n, tie = np.empty(m), np.empty((2, m)), np.empty(m, dtype=bool)
    for start in range(0, m, _BLOCK):
        b = slice(start, start + _BLOCK)
        sd[b], n[:, b], tie[b] = _signed_block(Q[:, b])
    return sd, n, tie


def _signed_core(Q: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """sd, n (as nx, ny) in the given order, and where a tie made the order matter."""
    shape = Q.shape[1:]
    sd, n, tie = _signed_blocks(Q.reshape(12, -1))
    return sd.reshape(shape), n[0].reshape(shape), n[1].reshape(shape), tie.reshape(shape)


def signed_distance(
    ca: ArrayLike, phia: ArrayLike, la: ArrayLike, wa: ArrayLike,
    cb: ArrayLike, phib: ArrayLike, lb: ArrayLike, wb: ArrayLike,
    *, ea: ArrayLike | None = None, eb: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """Signed distance between boxes a and b and its gradient with respect to ``ca``.

    docs/paper.md §2. Separating axes are the edge normals of both boxes; on each axis the
    push-out is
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
    ``-n``: where a tie makes the choice depend on the argument order, the choice is the
    one of a canonical order (only bit-identical boxes, whose gradient is undefined, get the
    same ``n`` both ways).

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
    Q = _prepare(ca, phia, la, wa, cb, phib, lb, wb, ea, eb)
    sd, n = _signed_pairs(Q.reshape(12, -1))
    return as_scalar(sd.reshape(Q.shape[1:])), as_scalar(n.reshape(Q.shape[1:]))


def box_table(c: ArrayLike, e: ArrayLike, l: ArrayLike, w: ArrayLike  # noqa: E741
              ) -> NDArray[np.float64]:
    """One row ``x, y, cos, sin, l, w`` per box, for :func:`signed_distance_indexed`.

    Parameters
    ----------
    c : array_like of complex, shape (N,)
        Centres.
    e : array_like of complex, shape (N,)
        ``exp(1j*phi)``.
    l, w : array_like of float, shape (N,)
        Lengths and widths.
    """
    c, e = np.asarray(c, dtype=complex), np.asarray(e, dtype=complex)
    return np.stack([c.real, c.imag, e.real, e.imag, np.asarray(l, dtype=float),
                     np.asarray(w, dtype=float)], axis=1)


def signed_distance_indexed(
    boxes: NDArray[np.float64], a: ArrayLike, b: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """:func:`signed_distance` of the boxes in rows ``a[k]`` and ``b[k]`` of ``boxes``.

    ``boxes`` is a :func:`box_table`. The same numbers bit for bit: gathering two table rows
    per pair costs a fraction of gathering eight arrays per side and stacking them.
    """
    a, b = np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64)
    Q = np.empty((12, len(a)))
    Q[_A_ROWS] = boxes.take(a, axis=0).T
    Q[_B_ROWS] = boxes.take(b, axis=0).T
    return _signed_pairs(Q)


def _signed_pairs(Q: NDArray) -> tuple[NDArray[np.float64], NDArray[np.complex128]]:
    """sd and n (complex) of the pairs in ``Q`` (shape ``(12, M)``), in the given order."""
    # A tie between SAT axes (touching or overlapping boxes) is re-evaluated in canonical
    # order (a <= b), negating n where that swaps a and b.
    sd, n, tie = _signed_blocks(Q)
    if tie.any():
        swap, sub = _canonical(Q[:, tie])
        nk = _signed_blocks(sub)[1]
        n[:, tie] = np.where(swap, -nk, nk)
    return sd, n[0] + 1j * n[1]


def bounding_radius(l: ArrayLike, w: ArrayLike) -> NDArray[np.float64]:  # noqa: E741
    """Radius of the circle circumscribing an ``l x w`` box: ``hypot(l, w) / 2``."""
    return as_scalar(0.5 * np.hypot(np.asarray(l, dtype=float), np.asarray(w, dtype=float)))


@dataclass(frozen=True)
class Features:
    """The closest features of two boxes (:func:`closest_features`).

    Attributes
    ----------
    vertex : str
        The vertex at one end, e.g. ``"a vertex 2"`` (vertices numbered as
        :func:`box_vertices`).
    feature : str
        What it is closest to on the other box: an edge named by its outward normal in that
        box's frame (``"b edge +x"``: the edge at ``x = +l/2``) or a vertex (``"b vertex 0"``).
    distance : float
        The vertex's signed distance to the other box: outside, the Euclidean distance;
        inside, minus the distance to the nearest edge.
    """

    vertex: str
    feature: str
    distance: float

    @property
    def direction(self) -> str:
        """Where the gradient of the distance comes from: the edge's normal (whichever of
        its vertices is the closer), else the line through the two vertices."""
        return self.feature if " edge " in self.feature else f"{self.vertex} - {self.feature}"


def _vertex_feature(q: complex, hl: float, hw: float) -> tuple[float, str]:
    """Signed distance of the body-frame point ``q`` to the box ``|x| <= hl, |y| <= hw``
    and the feature that attains it (an edge ``+x``, ``-x``, ``+y``, ``-y`` or a vertex)."""
    ox, oy = abs(q.real) - hl, abs(q.imag) - hw
    sx, sy = "+" if q.real >= 0 else "-", "+" if q.imag >= 0 else "-"
    if ox > 0 and oy > 0:  # beyond a corner: the distance to that vertex
        k = {"+-": 0, "++": 1, "-+": 2, "--": 3}[sx + sy]  # as _SX, _SY
        return float(np.hypot(ox, oy)), f"vertex {k}"
    return float(max(ox, oy)), f"edge {sx}x" if ox >= oy else f"edge {sy}y"


def closest_features(ca: complex, phia: float, la: float, wa: float,
                     cb: complex, phib: float, lb: float, wb: float) -> Features:
    """Which features of boxes a and b attain their distance (one pair, docs/paper.md §2).

    Of the 8 vertex-box candidates of :func:`signed_distance` (each vertex of one box
    against the other box), the one of least signed distance: for disjoint boxes the
    vertex and the edge or vertex that :func:`signed_distance` measures, for overlapping
    ones the deepest vertex and the edge it is nearest to. Where this changes between two
    instants the distance is not smooth between them: its gradient, the direction a barrier
    acts on, came from another feature (:attr:`Features.direction`).

    Parameters
    ----------
    ca, phia, la, wa : complex, float, float, float
        Box a: centre, heading, length, width.
    cb, phib, lb, wb : complex, float, float, float
        Box b.

    Returns
    -------
    Features
    """
    boxes = {"a": (complex(ca), float(phia), float(la), float(wa)),
             "b": (complex(cb), float(phib), float(lb), float(wb))}
    best: Features | None = None
    for owner, other in (("b", "a"), ("a", "b")):  # the order of signed_distance's groups
        c, phi, l, w = boxes[owner]  # noqa: E741
        co, phio, lo, wo = boxes[other]
        for k, v in enumerate(box_vertices(c, phi, l, w)):
            d, feature = _vertex_feature(complex(to_body(v, co, phio)), lo / 2, wo / 2)
            if best is None or d < best.distance:
                best = Features(f"{owner} vertex {k}", f"{other} {feature}", d)
    assert best is not None
    return best
