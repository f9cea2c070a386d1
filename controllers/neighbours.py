"""Neighbour search: the pairs of boxes close enough to measure (a broad phase).

Every pair within a cutoff must be found (a missed pair is a missed barrier), and no more
than needed should be measured with :func:`controllers.geometry.signed_distance`. Bounding
circles give a superset cheaply (:func:`candidate_pairs`, a k-d tree for large N),
:class:`NeighbourList` keeps it between steps (a Verlet list), and the centre-line shadow
gap (:func:`centre_line_gap`) drops pairs whose circles are close but whose boxes are not.

Pure numpy + scipy: no simulator imports.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controllers.geometry import as_scalar

__all__ = ["NeighbourList", "candidate_pairs", "candidate_pairs_between", "centre_line_gap"]

# Below this many candidate pairs, brute force beats building a k-d tree.
_BRUTE_MAX = 4096


def centre_line_gap(
    ca: ArrayLike, ea: ArrayLike, la: ArrayLike, wa: ArrayLike,
    cb: ArrayLike, eb: ArrayLike, lb: ArrayLike, wb: ArrayLike,
) -> NDArray[np.float64]:
    """A lower bound on the distance between boxes: the gap of their shadows on the line
    through both centres (a separating-axis test; ``-inf`` for coincident centres).

    Cheaper than :func:`~controllers.geometry.signed_distance` by an order of magnitude: a
    broad phase that drops pairs whose bounding circles are close but whose boxes are not
    (e.g. side by side).

    Parameters
    ----------
    ca, cb : array_like of complex
        Centres.
    ea, eb : array_like of complex
        ``exp(1j*phi)`` of each box.
    la, wa, lb, wb : array_like of float
        Lengths and widths.
    """
    d = np.asarray(cb, dtype=complex) - np.asarray(ca, dtype=complex)
    r = np.abs(d)
    u = np.divide(d, r, out=np.zeros_like(d), where=r > 0)
    ua = u * np.conj(ea)  # the centre line in each box's frame
    ub = u * np.conj(eb)
    shadow = (np.asarray(la, float) * np.abs(ua.real) + np.asarray(wa, float) * np.abs(ua.imag)
              + np.asarray(lb, float) * np.abs(ub.real) + np.asarray(wb, float) * np.abs(ub.imag))
    return as_scalar(np.where(r > 0, r - 0.5 * shadow, -np.inf))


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
        Bounding radii (:func:`~controllers.geometry.bounding_radius`).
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
        from scipy.spatial import cKDTree  # imported here: only large N needs it

        xy = np.column_stack([c.real, c.imag])
        # Slightly generous radius: the exact test below decides.
        ij = cKDTree(xy).query_pairs(reach * (1 + 1e-9) + 1e-12, output_type="ndarray")
        i, j = ij[:, 0], ij[:, 1]
        lo = np.minimum(i, j)
        j = np.maximum(i, j)
        i = lo
    keep = _within(c, r, i, c, r, j, cutoff)
    return _sort_pairs(i[keep], j[keep])


def _within(ca: NDArray, ra: NDArray, i: NDArray, cb: NDArray, rb: NDArray, j: NDArray,
            cutoff: float) -> NDArray:
    """The exact candidate test: bounding circles of a[i] and b[j] within ``cutoff``."""
    return np.abs(ca[i] - cb[j]) - ra[i] - rb[j] <= cutoff


class NeighbourList:
    """:func:`candidate_pairs` for boxes that move a little between calls (a Verlet list).

    The k-d tree runs, with ``cutoff + skin``, only when some box has moved more than
    ``skin / 2`` since the last build, so no pair within ``cutoff`` can be missing from the
    stored list; every call applies the exact test of :func:`candidate_pairs` to it. The
    result is always exactly ``candidate_pairs(c, radius, cutoff)``, in the same order.

    Parameters
    ----------
    radius : array_like of float, shape (N,) or scalar
        Bounding radii (:func:`~controllers.geometry.bounding_radius`).
    cutoff : float
        Gap between circles below which a pair is a candidate.
    skin : float
        Extra reach of the stored list (> 0): larger means fewer builds, longer lists.
    """

    def __init__(self, radius: ArrayLike, cutoff: float, skin: float) -> None:
        if not skin > 0:
            raise ValueError(f"NeighbourList skin must be > 0, got {skin!r}")
        self.radius = np.asarray(radius, dtype=float)
        self.cutoff = float(cutoff)
        self.skin = float(skin)
        self.builds = 0
        self._c0: NDArray[np.complex128] | None = None
        self._i, self._j = _empty_pairs()

    def __call__(self, c: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Pairs ``i < j`` within ``cutoff`` at centres ``c``, sorted lexicographically."""
        c = np.asarray(c, dtype=complex).ravel()
        i, j = self.superset(c)
        r = np.broadcast_to(self.radius, c.shape)
        keep = _within(c, r, i, c, r, j, self.cutoff)
        return i[keep], j[keep]

    def superset(self, c: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """The stored list, rebuilt first if some box has moved more than ``skin / 2``: a
        sorted superset of the pairs within ``cutoff``, which the exact test of
        :func:`candidate_pairs` narrows to them."""
        c = np.asarray(c, dtype=complex).ravel()
        # The 1e-6 margin keeps rounding in the displacement from ever deciding a build.
        if (self._c0 is None or self._c0.shape != c.shape
                or 2.0 * self._displacement(c, self._c0) > self.skin * (1 - 1e-6)):
            self._i, self._j = self._build(c, self.cutoff + self.skin)
            self._c0 = c.copy()
            self.builds += 1
        return self._i, self._j

    def _build(self, c: NDArray[np.complex128], cutoff: float
               ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """The stored list's pairs (:func:`candidate_pairs`; the compiled list overrides)."""
        return candidate_pairs(c, self.radius, cutoff)

    def _displacement(self, c: NDArray[np.complex128], c0: NDArray[np.complex128]) -> float:
        """The largest move of a centre since the last build."""
        return float(np.abs(c - c0).max(initial=0.0))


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
        from scipy.spatial import cKDTree

        tree = cKDTree(np.column_stack([ca.real, ca.imag]))
        hits = tree.query_ball_point(
            np.column_stack([cb.real[ok], cb.imag[ok]]), reach[ok] * (1 + 1e-9) + 1e-12
        )
        counts = np.fromiter((len(h) for h in hits), dtype=np.int64, count=ok.size)
        if counts.sum() == 0:
            return _empty_pairs()
        i = np.concatenate([np.asarray(h, dtype=np.int64) for h in hits if h])
        k = np.repeat(ok, counts)
    keep = _within(ca, ra, i, cb, rb, k, cutoff)
    return _sort_pairs(i[keep], k[keep])
