"""Complex Laplacians and the linear closed loop of eq. (4) (docs/paper.md §3).

Conventions (docs/design.md): ``n`` agents; a sensing row ``(i, j)`` of an ``int64 (E, 2)``
array means agent ``i`` senses agent ``j`` (``j`` in ``N_i+``), so information flows
``j -> i``; a communication row ``(i, j)`` means ``j`` is in ``M_i`` with weight
``a[e] > 0``. The desired formation ``beta`` is a complex ``(n,)`` array of distinct points.

Linear closed loop (docs/paper.md §3; state order ``[p, v, p~, v~]``)::

    dp/dt  = v
    dv/dt  = -v - L_s^H p~ + v~
    dp~/dt = L_s p - alpha p~
    dv~/dt = -L_c v~                       (the paper prints +L_c: a typo that diverges)

Zero eigenvalues. ``K_1`` (the ``[p, v, p~]`` block, input ``v~``) has the eigenvalue 0
with algebraic = geometric multiplicity 2 (eigenvectors ``[x, 0, 0]``, ``x`` in
``ker L_s = span{1, beta}``); every other eigenvalue is stable iff
``alpha (1 + alpha) > sigma_max(L_s)**2``. The full ``4n x 4n`` matrix adds the simple zero
eigenvalue of ``-L_c``, and the cascade ``v~ -> v`` maps that eigenvector ``1`` onto the
``1`` of ``ker L_s``: the eigenvalue 0 then has algebraic multiplicity 3 but geometric
multiplicity 2 (a 2 x 2 Jordan block). That Jordan chain is the drift ``p ~ vbar t 1``.

Final formation. The left null vectors of ``K_1`` are ``[u^H, u^H, 0]`` for ``u`` in
``ker L_s`` (from ``y3 L_s = 0`` and ``y2 L_s^H = -alpha y3`` follows
``|L_s y2^H|^2 = 0``, hence ``y3 = 0``), so ``u^H (p + v)`` obeys
``d/dt u^H (p + v) = u^H v~`` and ``p~(0)`` never enters the final formation.

Pure numpy + scipy: no simulator imports.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controllers.graph import (
    GraphError,
    as_edges,
    decidable,
    explain_two_roots,
    fmt_nodes,
    segment_sum,
    source_components,
)
from controllers.spectrum import (
    Spectrum,
    SpectrumError,
    settling_rate,
    sigma_max_bound,
    sparse_laplacian,
    spectrum,
)

if TYPE_CHECKING:  # pragma: no cover
    from scipy.sparse import csc_matrix

__all__ = [
    "KERNEL_RTOL",
    "FormationFit",
    "alpha_bound",
    "alpha_from_sigma",
    "check_formation",
    "closed_loop_matrix",
    "communication_laplacian",
    "complex_weights",
    "fit_formation",
    "kernel_dimension",
    "left_null_vector",
    "predicted_formation",
    "sensing_laplacian",
    "sparse_communication_laplacian",
    "sparse_sensing_laplacian",
]

#: Relative tolerance of every rank decision: a singular value ``sigma`` counts as zero when
#: ``sigma <= KERNEL_RTOL * sigma_max``. (Circulant N_i+ = {i+1, i+2}, beta on a circle,
#: n = 1000: smallest non-zero sigma / sigma_max = 2e-5, zero ones ~1e-16.)
KERNEL_RTOL = 1e-9

#: ``|L_s x| / |x|`` above this times ``sigma_max`` for ``x`` in ``{1, beta}``: the weights
#: do not annihilate the formation.
_RESIDUAL_RTOL = 1e-8

#: Two beta points closer than this (relative to the spread of beta) coincide.
_COINCIDE_RTOL = 1e-12


def _check_distinct(beta: NDArray[np.complex128]) -> None:
    """GraphError naming the first pair of coincident beta points."""
    if beta.size < 2:
        return
    scale = float(np.max(np.abs(beta - beta.mean()))) or 1.0
    radius = _COINCIDE_RTOL * scale
    if beta.size <= 512:  # all pairs: cheaper than importing and building a k-d tree
        i, j = np.triu_indices(beta.size, 1)
        pairs = np.column_stack([i, j])[np.abs(beta[i] - beta[j]) <= radius]
    else:
        from scipy.spatial import cKDTree

        pts = np.column_stack([beta.real, beta.imag])
        pairs = cKDTree(pts).query_pairs(radius, output_type="ndarray")
    if len(pairs):
        i, j = sorted(map(tuple, np.sort(pairs, axis=1)))[0]
        raise GraphError(f"beta points {i} and {j} coincide ({beta[i]} and {beta[j]})")


def complex_weights(
    beta: ArrayLike,
    sensing: ArrayLike,
    rng: np.random.Generator | None = None,
    *,
    normalise: bool = True,
) -> NDArray[np.complex128]:
    """Complex weights ``s_ij`` with ``sum_{j in N_i+} s_ij (beta_j - beta_i) = 0``
    (docs/paper.md §3).

    Parameters
    ----------
    beta : array_like
        ``(n,)`` complex desired formation, distinct points.
    sensing : array_like
        ``(E, 2)`` sensing rows ``(i, j)``.
    rng : numpy.random.Generator, optional
        Source of the generic null-space combination for agents with more than 2
        in-neighbours (drawn in increasing agent order). ``None`` uses
        ``np.random.default_rng(0)``; it is not consulted when every agent has 0 or 2
        in-neighbours.
    normalise : bool
        Scale each row to ``sum_j |s_ij| = 1`` (default). The docs/paper.md §6 worked example is
        unnormalised.

    Returns
    -------
    ndarray of complex, shape (E,)
        ``s[e]`` is the weight of sensing row ``e``.

    Raises
    ------
    GraphError
        Coincident beta points, or an agent with exactly one in-neighbour (only ``s = 0``
        solves its equation).
    """
    beta = np.asarray(beta, np.complex128).ravel()
    n = beta.size
    edges = as_edges(n, sensing, "sensing")
    _check_distinct(beta)
    i, j = edges[:, 0], edges[:, 1]
    deg = np.bincount(i, minlength=n)
    ones = np.flatnonzero(deg == 1)
    if ones.size:
        q = int(ones[0])
        raise GraphError(
            f"node {q} has exactly one sensing in-neighbour ({int(j[i == q][0])}); "
            "a node needs 0 (root) or >= 2"
        )
    s = np.zeros(len(edges), np.complex128)
    order = np.argsort(i, kind="stable")  # edges grouped by agent, input order kept
    start = np.concatenate([[0], np.cumsum(deg)])
    # 2 in-neighbours {j, k}: s_ij = beta_k - beta_i, s_ik = beta_i - beta_j
    two = np.flatnonzero(deg == 2)
    e1, e2 = order[start[two]], order[start[two] + 1]
    s[e1] = beta[j[e2]] - beta[two]
    s[e2] = beta[two] - beta[j[e1]]
    # m > 2: a generic vector of the (m - 1)-dim null space of the row [beta_j - beta_i]_j
    many = np.flatnonzero(deg > 2)
    if many.size:
        rng = np.random.default_rng(0) if rng is None else rng
        for q in many.tolist():
            e = order[start[q] : start[q + 1]]
            row = (beta[j[e]] - beta[q])[None, :]
            basis = np.linalg.svd(row)[2][1:].conj().T  # (m, m - 1), row @ basis = 0
            m1 = basis.shape[1]
            s[e] = basis @ (rng.standard_normal(m1) + 1j * rng.standard_normal(m1))
    if normalise and len(edges):
        norm = segment_sum(i, np.abs(s), n)
        s = s / norm[i]
    return s


def sensing_laplacian(n: int, sensing: ArrayLike, s: ArrayLike) -> NDArray[np.complex128]:
    """``L_s = diag(sum_j s_ij) - [s_ij]`` (dense ``(n, n)`` complex; docs/paper.md §3).

    ``(L_s x)_i = sum_{j in N_i+} s_ij (x_i - x_j)``, so ``L_s 1 = 0`` always and
    ``L_s beta = 0`` when ``s`` comes from :func:`complex_weights`.
    """
    edges = as_edges(n, sensing, "sensing")
    s = np.asarray(s, np.complex128).ravel()
    if s.size != len(edges):
        raise ValueError(f"{s.size} weights for {len(edges)} sensing edges")
    L = np.zeros((n, n), np.complex128)
    L[edges[:, 0], edges[:, 1]] = -s  # edges are unique
    L[np.diag_indices(n)] += segment_sum(edges[:, 0], s, n)
    return L


def sparse_sensing_laplacian(n: int, sensing: ArrayLike, s: ArrayLike) -> csc_matrix:
    """:func:`sensing_laplacian` as a sparse (CSC) matrix, the same entries."""
    edges = as_edges(n, sensing, "sensing")
    s = np.asarray(s, np.complex128).ravel()
    if s.size != len(edges):
        raise ValueError(f"{s.size} weights for {len(edges)} sensing edges")
    return sparse_laplacian(n, edges[:, 0], edges[:, 1], s, segment_sum(edges[:, 0], s, n))


def kernel_dimension(M: ArrayLike, rtol: float = KERNEL_RTOL) -> int:
    """``dim ker M`` of a square matrix by SVD: singular values ``<= rtol * sigma_max``."""
    M = np.asarray(M)
    if M.size == 0:
        return M.shape[1] if M.ndim == 2 else 0
    sv = np.linalg.svd(M, compute_uv=False)
    return int(M.shape[1] - np.count_nonzero(sv > rtol * sv[0])) if sv[0] > 0 else M.shape[1]


def check_formation(
    n: int, sensing: ArrayLike, L_s: Any, beta: ArrayLike | None = None
) -> Spectrum:
    """Refuse a sensing graph / Laplacian that cannot reach the formation (docs/paper.md §3).

    Two tests: the sensing graph must be 2-rooted (graph theory, see :func:`two_roots`),
    and ``ker L_s`` must be ``span{1, beta}``: ``L_s 1 = L_s beta = 0`` and ``sigma_3(L_s)``
    above :func:`~controllers.spectrum.kernel_threshold` (``max(n, 100) eps sigma_max``).
    The second implies the first (a graph that is not 2-rooted has ``sigma_3 = 0`` for
    every weight), so where 2-rootedness is not :func:`~controllers.graph.decidable` (large
    graphs without a forced pair of roots) the rank decides alone.

    Parameters
    ----------
    n : int
        Number of agents.
    sensing : array_like
        ``(E, 2)`` sensing rows.
    L_s : ndarray or scipy sparse matrix
        Dense: the reference SVD; sparse: :mod:`controllers.spectrum`'s factorizations.
    beta : array_like, optional
        The formation (required for a sparse ``L_s``: the kernel basis ``[1, beta]``).

    Returns
    -------
    Spectrum
        ``sigma_3`` (``sigma_low``) and the upper bound on ``sigma_max``.

    Raises
    ------
    GraphError
        Naming the cause: which node is cut off by removing which node, or ``sigma_3`` and
        the kernel dimension, with what to change.
    """
    if L_s.shape != (n, n):
        raise ValueError(f"L_s must have shape ({n}, {n}), got {L_s.shape}")
    dense = isinstance(L_s, np.ndarray)
    if beta is None:
        if not dense:
            raise ValueError("a sparse L_s needs beta (the kernel basis [1, beta])")
        b = np.zeros(n, np.complex128)
    else:
        b = np.asarray(beta, np.complex128).ravel()
    why = explain_two_roots(n, sensing) if decidable(n, sensing) else None
    basis = np.column_stack([np.ones(n), b]).astype(np.complex128)
    spec, dim, size = _kernel(L_s, basis)
    sigma = (f"sigma_3(L_s) = {spec.sigma_low:.3g}, threshold max(n, 100) eps sigma_max = "
             f"{spec.threshold:.3g}")
    if why is not None:
        raise GraphError(f"{why} ({size})")
    if dim > 2:
        raise GraphError(
            f"{size}, expected 2 (span{{1, beta}}): {sigma}: the graph is 2-rooted but the "
            "formation is not resolved to working precision by these weights for this beta "
            f"(it would settle in about alpha / sigma_3^2 >= "
            f"{1.0 / max(settling_rate(1.0, spec.sigma_low), 1e-300):.3g} s); use a denser "
            "or better-conditioned sensing graph (agents that sense farther agents, fewer "
            "hops from the roots), two leaders, or perturb beta or the weights (another rng)"
        )
    if beta is not None and spec.sigma_max > 0:  # the kernel the basis claims, to 1e-8
        resid = max(float(np.linalg.norm(L_s @ x) / np.linalg.norm(x)) for x in basis.T
                    if np.any(x))
        if resid > _RESIDUAL_RTOL * spec.sigma_max:
            dim = 1
    if dim < 2:
        raise GraphError(
            f"{size}, expected 2 (span{{1, beta}}): the weights do not "
            "satisfy sum_j s_ij (beta_j - beta_i) = 0"
        )
    return spec


def _kernel(L_s: Any, basis: NDArray[np.complex128]) -> tuple[Spectrum, int, str]:
    """The spectrum of ``L_s``, the kernel's dimension (sparse: 2, or 3 for "larger") and
    its description for a message."""
    if isinstance(L_s, np.ndarray):  # one SVD: the spectrum and the kernel's dimension
        sv = np.linalg.svd(L_s, compute_uv=False)
        spec = Spectrum.of_singular_values(sv, 2)
        dim = int(np.count_nonzero(sv <= spec.threshold))
        return spec, dim, f"ker L_s has dimension {dim}"
    try:
        spec = spectrum(L_s, basis)
    except SpectrumError as e:
        raise GraphError(f"sigma_3(L_s) could not be resolved: {e}") from None
    return (spec, 2 if spec.resolved else 3,
            f"ker L_s is larger than span{{1, beta}} (sigma_3 = {spec.sigma_low:.3g})")


def alpha_bound(L: Any) -> float:
    """Stability bound ``(sqrt(1 + 4 lambda_max(L^H L)) - 1) / 2`` (paper eq. 4, docs/paper.md §3).

    ``lambda_max(L^H L) = sigma_max(L)^2``. The linear loop is stable iff alpha exceeds it
    (Routh-Hurwitz on ``lambda^3 + (1 + alpha) lambda^2 + alpha lambda + sigma^2``). A dense
    ``L``: the SVD's ``sigma_max``; a sparse one: the certified upper bound of
    :mod:`controllers.spectrum`.
    """
    if isinstance(L, np.ndarray | list):
        L = np.asarray(L)
        if L.size == 0:
            return 0.0
    return alpha_from_sigma(sigma_max_bound(L))


def alpha_from_sigma(sigma: float) -> float:
    """``(sqrt(1 + 4 sigma^2) - 1) / 2``: the alpha bound for ``sigma_max = sigma``."""
    return float((np.sqrt(1.0 + 4.0 * sigma**2) - 1.0) / 2.0)


# ---------------------------------------------------------------------------------------
# Communication graph
# ---------------------------------------------------------------------------------------


def communication_laplacian(n: int, comm: ArrayLike, a: ArrayLike) -> NDArray[np.float64]:
    """``L_c = diag(sum_j a_ij) - [a_ij]`` (dense, real): ``(L_c x)_i = sum a_ij (x_i - x_j)``."""
    edges = as_edges(n, comm, "communication")
    a = np.asarray(a, float).ravel()
    if a.size != len(edges):
        raise ValueError(f"{a.size} weights for {len(edges)} communication edges")
    if np.any(~np.isfinite(a) | (a <= 0)):
        e = int(np.flatnonzero(~np.isfinite(a) | (a <= 0))[0])
        raise ValueError(f"communication weight a[{e}] = {a[e]} must be finite and > 0")
    L = np.zeros((n, n))
    L[edges[:, 0], edges[:, 1]] = -a
    L[np.diag_indices(n)] += segment_sum(edges[:, 0], a, n)
    return L


def sparse_communication_laplacian(n: int, comm: ArrayLike, a: ArrayLike) -> csc_matrix:
    """:func:`communication_laplacian` as a sparse (CSC) matrix, the same entries."""
    edges = as_edges(n, comm, "communication")
    a = np.asarray(a, float).ravel()
    if a.size != len(edges):
        raise ValueError(f"{a.size} weights for {len(edges)} communication edges")
    return sparse_laplacian(n, edges[:, 0], edges[:, 1], a,
                            segment_sum(edges[:, 0], a, n)).real.tocsc()


def left_null_vector(L_c: Any) -> NDArray[np.float64]:
    """``c`` with ``c^T L_c = 0`` and ``c^T 1 = 1`` (velocity consensus weights, docs/paper.md §3).

    Raises
    ------
    GraphError
        If the communication graph has no spanning tree (``dim ker L_c > 1``); the message
        names the groups that hear no one outside themselves.

    Notes
    -----
    ``dim ker L_c`` equals the number of source components of the graph (read from the
    off-diagonal pattern of ``L_c``), so the test is exact. ``c`` solves ``L_c^T c = 0``
    with the last equation (a combination of the others) replaced by ``1^T c = 1``.
    """
    dense = isinstance(L_c, np.ndarray | list)
    if dense:
        L_c = np.asarray(L_c, float)
    n = L_c.shape[0]
    if L_c.shape != (n, n) or n == 0:
        raise ValueError(f"L_c must be square and non-empty, got shape {L_c.shape}")
    if dense:
        rows, cols = np.nonzero(L_c)
    else:
        coo = L_c.tocoo()
        nz = coo.data != 0
        rows, cols = coo.row[nz].astype(np.int64), coo.col[nz].astype(np.int64)
    off = rows != cols
    label, k = source_components(n, cols[off], rows[off])  # i hears j: flow j -> i
    if k > 1:
        groups = " and ".join("{" + fmt_nodes(np.flatnonzero(label == t)) + "}" for t in range(k))
        raise GraphError(
            f"communication graph has no spanning tree (ker L_c has dimension {k}): "
            f"{groups} hear no one outside their group, so v~ reaches no consensus; add a "
            "communication edge between them"
        )
    if not dense:
        return _sparse_left_null(L_c, int(np.flatnonzero(label == 0)[0]))
    rhs = np.zeros(n)
    rhs[-1] = 1.0
    A = L_c.T.copy()
    A[-1] = 1.0
    return np.linalg.solve(A, rhs)


def _grounded(L_c: Any, r: int) -> tuple[Any, NDArray[np.int64]]:
    """The sparse LU of ``L_c`` without row and column ``r`` (a node of the source
    component: then it is nonsingular) and the indices kept."""
    from scipy.sparse.linalg import splu

    keep = np.setdiff1d(np.arange(L_c.shape[0]), [r])
    return splu(L_c.tocsr()[keep][:, keep].tocsc(), permc_spec="COLAMD"), keep


def _sparse_left_null(L_c: Any, r: int) -> NDArray[np.float64]:
    """:func:`left_null_vector` of a sparse ``L_c``: ``c_r = 1`` and the other entries from
    the grounded system ``c_K^T L_KK = -L_rK``, then ``c / sum(c)``."""
    lu, keep = _grounded(L_c, r)
    c = np.ones(L_c.shape[0])
    c[keep] = lu.solve(-L_c.tocsr()[[r]][:, keep].toarray().ravel(), trans="T")
    return c / c.sum()


# ---------------------------------------------------------------------------------------
# Linear closed loop and final formation
# ---------------------------------------------------------------------------------------


def closed_loop_matrix(L_s: ArrayLike, L_c: ArrayLike, alpha: float) -> NDArray[np.complex128]:
    """The ``4n x 4n`` matrix of the linear closed loop, state ``[p, v, p~, v~]``
    (docs/paper.md §3).

    ``[[0, I, 0, 0], [0, -I, -L_s^H, I], [L_s, 0, -alpha I, 0], [0, 0, 0, -L_c]]``. The
    paper prints ``+L_c`` in the last row; that diverges (``L_c`` has eigenvalues with
    positive real part).
    """
    L_s = np.asarray(L_s, np.complex128)
    L_c = np.asarray(L_c)
    n = L_s.shape[0]
    eye, zero = np.eye(n), np.zeros((n, n))
    return np.block(
        [
            [zero, eye, zero, zero],
            [zero, -eye, -L_s.conj().T, eye],
            [L_s, zero, -alpha * eye, zero],
            [zero, zero, zero, -L_c],
        ]
    )


def predicted_formation(
    p0: ArrayLike,
    v0: ArrayLike,
    pt0: ArrayLike,
    vt0: ArrayLike,
    L_c: Any,
    beta: ArrayLike,
) -> tuple[complex, complex, complex]:
    """Final formation of the linear closed loop: ``p(t) -> w1 beta + w2 1 + vbar t 1``.

    ``vbar = c^T v~(0)``, ``q = p(0) + (v(0) - vbar 1) + (L_c + 1 c^T)^-1 (v~(0) - vbar 1)``,
    and ``(w1, w2)`` is the orthogonal projection of ``q`` onto ``span{beta, 1}``
    (docs/paper.md §3).

    Parameters
    ----------
    p0, v0, pt0, vt0 : array_like
        Initial ``p, v, p~, v~``, complex ``(n,)``.
    L_c : array_like
        Communication Laplacian (spanning tree required).
    beta : array_like
        Desired formation.

    Returns
    -------
    w1, w2, vbar : complex

    Notes
    -----
    Derivation: for ``u`` in ``ker L_s = span{1, beta}``, ``d/dt u^H (p + v) = u^H v~``
    (the ``p~`` term is ``-(L_s u)^H p~ = 0``), and ``int_0^inf (v~ - vbar 1) dt =
    (L_c + 1 c^T)^-1 (v~(0) - vbar 1)``. So ``p~(0)`` has no influence: ``pt0`` is only
    checked for shape. (Verified against the integrated 4n system in tests.)
    """
    p0, v0, pt0, vt0, beta = (
        np.asarray(x, np.complex128).ravel() for x in (p0, v0, pt0, vt0, beta)
    )
    n = beta.size
    if not all(x.size == n for x in (p0, v0, pt0, vt0)):
        raise ValueError(f"p0, v0, pt0, vt0 and beta must all have {n} entries")
    c = left_null_vector(L_c)
    vbar = complex(c @ vt0)
    ones = np.ones(n)
    if isinstance(L_c, np.ndarray | list):
        L_c = np.asarray(L_c, float)
        drift = np.linalg.solve(L_c + np.outer(ones, c), vt0 - vbar)  # int (v~ - vbar 1) dt
    else:
        drift = _sparse_drift(L_c, c, vt0 - vbar)
    q = p0 + (v0 - vbar) + drift
    w = np.linalg.lstsq(np.column_stack([beta, ones]), q, rcond=None)[0]
    return complex(w[0]), complex(w[1]), vbar


def _sparse_drift(L_c: Any, c: NDArray[np.float64],
                  r: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """``(L_c + 1 c^T)^-1 r`` for ``c^T r = 0``, without the dense rank-one term: the ``z``
    of ``L_c z = r`` with ``c^T z = 0`` (``c^T`` times the first gives ``c^T z = 0`` back).
    Grounded at a node ``g`` with ``c_g > 0``: its equation follows from the others."""
    g = int(np.argmax(c))
    lu, keep = _grounded(L_c, g)
    z = np.zeros(L_c.shape[0], np.complex128)
    z[keep] = lu.solve(r[keep].real) + 1j * lu.solve(r[keep].imag)
    return np.asarray(z - (c @ z), np.complex128)


class FormationFit:
    """:func:`fit_formation` for one ``beta``, with the pseudo-inverse of ``[beta, 1]``
    computed once (a run fits the same formation at every sample)."""

    def __init__(self, beta: ArrayLike) -> None:
        beta = np.asarray(beta, np.complex128).ravel()
        self.B = np.column_stack([beta, np.ones(beta.size)])
        self.pinv_T = np.linalg.pinv(self.B).T

    def __call__(self, p: ArrayLike) -> tuple[NDArray[np.complex128], NDArray[np.complex128],
                                              NDArray[np.float64]]:
        """``(w1, w2, rel_error)`` of positions ``p`` (see :func:`fit_formation`)."""
        p = np.asarray(p, np.complex128)
        if p.shape[-1] != self.B.shape[0]:
            raise ValueError(f"p has {p.shape[-1]} agents, beta {self.B.shape[0]}")
        w = p @ self.pinv_T  # (..., 2)
        proj = w @ self.B.T
        # p.mean and np.linalg.norm, without their Python wrappers: the same reductions
        mean = np.add.reduce(p, axis=-1, keepdims=True) / p.shape[-1]
        resid, spread, scale = _norm(p - proj), _norm(proj - mean), _norm(p - mean)
        if p.ndim == 1:  # one frame (a run's samples): float tests, not np.where on 0-d
            one = 0.0 if scale == 0 else resid / spread if spread > 1e-12 * scale else np.inf
            return w[..., 0], w[..., 1], np.asarray(one)
        shaped = spread > 1e-12 * scale
        rel = np.where(shaped, resid / np.where(shaped, spread, 1.0), np.inf)
        rel = np.where(scale == 0, 0.0, rel)
        return w[..., 0], w[..., 1], rel


def _norm(x: NDArray[np.complex128]) -> NDArray[np.float64]:
    """``np.linalg.norm(x, axis=-1)`` of complex ``x``: its formula, bit for bit."""
    return np.sqrt(np.add.reduce((x.conj() * x).real, axis=-1))


def fit_formation(
    p: ArrayLike, beta: ArrayLike
) -> tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.float64]]:
    """Least squares ``p ~ w1 beta + w2 1`` and the docs/paper.md §5 formation error.

    Parameters
    ----------
    p : array_like
        Positions, complex ``(n,)`` or batched ``(T, n)``.
    beta : array_like
        Desired formation, ``(n,)``.

    Returns
    -------
    w1, w2 : complex, shape ``()`` or ``(T,)``
    rel_error : float, shape ``()`` or ``(T,)``
        ``|p - Pi p| / |Pi p - mean(p) 1|`` (``Pi`` = orthogonal projection onto
        ``span{1, beta}``); ``inf`` when the fitted formation has collapsed to a point
        (``|w1| ~ 0``, spread below 1e-12 of ``|p - mean(p) 1|``) but ``p`` is not one;
        0 if ``p`` is a single point.
    """
    return FormationFit(beta)(p)
