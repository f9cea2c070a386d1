"""What the tan barriers of eqs. (5) and (7) share (docs/paper.md §4).

``Theta`` (eq. 5, :mod:`controllers.avoidance`) and ``Lambda`` (eq. 7,
:mod:`controllers.connectivity`) both live on a band ``inner < d < outer`` of the signed
distance and need ``0 < mu < pi / (2 (outer**2 - inner**2))`` so that ``tan`` stays inside
``(0, pi/2)``. This module holds the checks of the band, of ``mu`` and of the clamp
``delta`` (error messages in each caller's own names, see :class:`BarrierNames`), the
stopping bound behind ``mu3_bound`` / ``mu4_bound``, and the pair helpers of
``repulsion`` / ``attraction``. The potentials and their derivatives stay in their modules.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from controllers.graph import segment_sum

__all__ = [
    "BarrierNames",
    "as_pairs",
    "auto_mu",
    "check_barrier",
    "check_delta",
    "pair_sum",
    "scalar_or_array",
    "stopping_bound",
    "touched",
]


@dataclass(frozen=True)
class BarrierNames:
    """How a barrier and its parameters are called in error messages.

    Attributes
    ----------
    region : str
        Name of the region (``"avoidance"``).
    inner, outer : str
        Names of the radii (``"r_a"``, ``"R_a"``).
    mu : str
        Name of the barrier constant (``"mu1"``); its default is called ``mu + "_auto"``.
    """

    region: str
    inner: str
    outer: str
    mu: str


def scalar_or_array(x: np.ndarray) -> np.ndarray | float:
    """Return a Python float for 0-d results, the array otherwise."""
    return float(x) if x.ndim == 0 else x


def _region_error(inner: float, outer: float, names: BarrierNames) -> ValueError:
    r, R = names.inner, names.outer
    return ValueError(
        f"{names.region} region needs 0 < {r} < {R}, got {r}={inner!r}, {R}={outer!r}"
    )


def check_barrier(
    inner: float, outer: float, mu: float, names: BarrierNames, fraction: float
) -> None:
    """Validate the region ``0 < inner < outer`` (finite) and ``0 < mu < upper``.

    ``upper = pi / (2 (outer**2 - inner**2))``; ``fraction * upper`` is quoted as the
    ``auto`` value in the message.

    Raises
    ------
    ValueError
        Naming the region or the allowed range of ``mu``, in ``names``.
    """
    if not (np.isfinite(inner) and np.isfinite(outer) and 0 < inner < outer):
        raise _region_error(inner, outer, names)
    upper = np.pi / (2 * (outer**2 - inner**2))
    if not (np.isfinite(mu) and 0 < mu < upper):
        r, R, m = names.inner, names.outer, names.mu
        raise ValueError(
            f"{m}={mu!r} out of range: need 0 < {m} < pi/(2({R}^2 - {r}^2)) = {upper:.7g} "
            f"for {r}={inner!r}, {R}={outer!r} ({m}_auto gives {fraction * upper:.7g})"
        )


def auto_mu(inner: float, outer: float, names: BarrierNames, fraction: float) -> float:
    """``fraction * pi / (2 (outer**2 - inner**2))`` after checking the region."""
    check_barrier(inner, outer, np.finfo(float).tiny, names, fraction)
    return fraction * np.pi / (2 * (outer**2 - inner**2))


def check_delta(delta: float, inner: float, outer: float, names: BarrierNames) -> None:
    """Validate the clamp distance: ``0 < delta < outer - inner`` (finite)."""
    if not (np.isfinite(delta) and 0 < delta < outer - inner):
        raise ValueError(
            f"delta={delta!r} out of range: need 0 < delta < {names.outer} - {names.inner} "
            f"= {outer - inner:.7g}"
        )


def stopping_bound(
    v_n: ArrayLike, inner: float, outer: float, names: BarrierNames
) -> np.ndarray | float:
    """``v_n**2 / (4 (outer - inner))`` for ``0 < inner < outer`` (a float for scalar ``v_n``)."""
    if not (0 < inner < outer):
        raise _region_error(inner, outer, names)
    v_n = np.asarray(v_n, dtype=float)
    return scalar_or_array(v_n**2 / (4 * (outer - inner)))


@overload
def as_pairs(
    n: int, i: ArrayLike, j: None, d: ArrayLike, nij: ArrayLike, what: str
) -> tuple[np.ndarray, None, np.ndarray, np.ndarray]: ...


@overload
def as_pairs(
    n: int, i: ArrayLike, j: ArrayLike, d: ArrayLike, nij: ArrayLike, what: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...


def as_pairs(
    n: int, i: ArrayLike, j: ArrayLike | None, d: ArrayLike, nij: ArrayLike, what: str
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
    """Validate pair arrays: equal 1-d lengths, indices in ``[0, n)``, finite values.

    Returns ``(i, j, d, nij)`` as flat ``int64``, ``int64`` (or None), ``float`` and
    ``complex`` arrays; ``what`` starts every error message.
    """
    i = np.asarray(i, dtype=np.int64).reshape(-1)
    jj = None if j is None else np.asarray(j, dtype=np.int64).reshape(-1)
    d = np.asarray(d, dtype=float).reshape(-1)
    nij = np.asarray(nij, dtype=complex).reshape(-1)
    m = len(i)
    if (jj is not None and len(jj) != m) or len(d) != m or len(nij) != m:
        lens = f"i={m}, j={'-' if jj is None else len(jj)}, d={len(d)}, n={len(nij)}"
        raise ValueError(f"{what}: pair arrays differ in length ({lens})")
    for name, idx in (("i", i), ("j", jj)):
        if idx is not None and m and (idx.min() < 0 or idx.max() >= n):
            raise ValueError(
                f"{what}: index {name} out of range [0, {n}): {idx.min()}..{idx.max()}"
            )
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(nij))):
        raise ValueError(f"{what}: distances and gradients must be finite")
    return i, jj, d, nij


def pair_sum(n: int, i: np.ndarray, j: np.ndarray | None, w: np.ndarray) -> np.ndarray:
    """Scatter complex pair terms: ``out[i] += w`` and ``out[j] -= w`` (antisymmetric pairs).

    Parameters
    ----------
    n : int
        Number of agents.
    i, j : numpy.ndarray of int64
        Pair ends (``j=None``: one-sided, e.g. agent-obstacle pairs).
    w : numpy.ndarray of complex
        Term for end ``i``; end ``j`` gets ``-w`` (``n_ji = -n_ij``).

    Returns
    -------
    numpy.ndarray of complex, shape (n,)
        Sums in index order (:func:`controllers.graph.segment_sum`, ``np.bincount``:
        deterministic).
    """
    w = np.asarray(w, dtype=complex)  # complex out even for real w
    out = segment_sum(i, w, n)
    if j is not None:
        out -= segment_sum(j, w, n)
    return out


def touched(n: int, idx: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Boolean (n,): agents appearing in ``idx[mask]``."""
    return np.bincount(idx[mask], minlength=n) > 0
