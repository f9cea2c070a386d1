"""Singular values that decide whether eq. (4) reaches its formation, dense or sparse
(docs/paper.md §3).

Two numbers of the sensing Laplacian ``L`` (``L_s`` leaderless, ``L_ff`` leader-follower)
decide the linear loop:

* ``sigma_max(L)``: alpha must exceed ``(sqrt(1 + 4 sigma_max^2) - 1) / 2``
  (:func:`~controllers.laplacian.alpha_bound`); here an upper bound on it, so that an
  alpha above the computed bound is above the true one;
* the least singular value that must not vanish: ``sigma_3(L_s)`` (``ker L_s`` is
  ``span{1, beta}`` iff it is non-zero) or ``sigma_min(L_ff)`` (``L_ff`` invertible). It
  also sets the slowest mode of the loop (:func:`settling_rate`).

Up to :data:`DENSE_MAX` agents both come from a dense SVD (the reference). Above it, from
sparse factorizations, without ever forming ``L^H L`` (whose small eigenvalues are the
squares of the small singular values and fall below rounding):

* ``sigma_3``: the largest singular value of the pseudo-inverse ``L_s^+``, by Lanczos on
  ``L_s^+ (L_s^+)^H``, whose every product is two solves with one sparse LU of ``L_s``
  without two columns ``a, b`` (the extreme points of beta: ``[1, beta]`` restricted to
  them is invertible, so ``x_a = x_b = 0`` picks one solution of ``L_s x = f``) and two rows
  ``c, d`` (its zero rows, the roots, when it has them; else ``a``, ``b``): the bordered
  matrix ``[[L_s, e_c, e_d], [e_a^T, e_b^T, 0]]`` with its borders eliminated. The same LU
  gives the left kernel ``Y``; each solution is then projected off ``span{1, beta}`` (or
  ``Y``). The solves are backward stable, so ``sigma_3`` carries a relative error of about
  ``eps sigma_max / sigma_3`` (times the conditioning of the pair of rows): it is
  meaningful above :func:`kernel_threshold`. A pair of rows on which the left kernel
  vanishes makes the LU singular, and ``sigma_3`` comes out 0 (refused).
* ``sigma_max``: the Ritz value ``theta`` of ``L^H L`` (a Rayleigh quotient after a few
  power steps) plus its residual norm ``r`` is an upper bound on the eigenvalue that Ritz
  pair approximates; it is certified to be above
  ``lambda_max`` by the inertia of ``[[m I, L^H], [L, m I]]`` with ``m = sqrt(theta + r)``
  (positive definite iff ``m^2 > lambda_max(L^H L)``: Sylvester's law, from the pivots of a
  sparse LU without row pivoting). Should that fail, the bound is ``||L||_1 ||L||_inf``,
  certified too but looser.

scipy is imported only on the sparse path, so that a small scenario validates without it.

Pure numpy + scipy: no simulator imports.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # pragma: no cover
    from scipy.sparse import csc_matrix

__all__ = [
    "DENSE_MAX",
    "Spectrum",
    "SpectrumError",
    "kernel_threshold",
    "settling_rate",
    "sigma_max_bound",
    "sparse_laplacian",
    "spectrum",
]

#: Up to this many agents the dense SVD (the reference) decides; above it the sparse path.
#: At 200 agents the dense SVD takes milliseconds; the sparse path agrees with it from
#: 10 agents on (tests/controllers/test_spectrum.py).
DENSE_MAX = 200

#: Relative tolerance and most steps of the Lanczos iterations for ``1 / sigma_low^2``.
_LANCZOS_TOL = 1e-10
_LANCZOS_STEPS = 300

#: Power steps for the Ritz value of ``sigma_max``: its residual enters the bound and the
#: inertia certifies it, so it needs no convergence of the vector (a tight cluster at the
#: top, as on rings, makes Lanczos slow to converge, not the value).
_POWER_STEPS = 60

_EPS = float(np.finfo(float).eps)


class SpectrumError(ArithmeticError):
    """A sparse iteration that did not converge (the bound it was for is unknown)."""


def kernel_threshold(n: int, sigma_max: float) -> float:
    """``max(n, 100) eps sigma_max``: a singular value at or below it is indistinguishable
    from 0.

    A backward-stable SVD or factorization of an n x n matrix perturbs it by up to about
    ``n eps ||L||``; below that a computed singular value says nothing about the exact one
    (an SVD returns its exact zeros at a few ``eps sigma_max``, hence the floor of 100).
    """
    return max(n, 100) * _EPS * sigma_max


@dataclass(frozen=True)
class Spectrum:
    """The singular values of ``L`` that eq. (4) depends on.

    Attributes
    ----------
    sigma_low : float
        ``sigma_3(L_s)`` (``kernel == 2``) or ``sigma_min(L_ff)`` (``kernel == 0``); 0 when
        the factorization found the matrix exactly singular there.
    sigma_max : float
        An upper bound on ``sigma_max(L)`` (dense: the SVD's value).
    kernel : int
        The kernel dimension the check expects: 2 (``L_s``) or 0 (``L_ff``).
    method : str
        ``"dense"`` or ``"sparse"``.
    size : int
        The order of ``L``.
    """

    sigma_low: float
    sigma_max: float
    kernel: int
    method: str
    size: int

    @classmethod
    def of_singular_values(cls, sv: NDArray[np.float64], kernel: int) -> Spectrum:
        """The dense reference: from all singular values ``sv`` (descending) of ``L``."""
        m = sv.size
        return cls(float(sv[m - 1 - kernel]) if m > kernel else 0.0,
                   float(sv[0]) if m else 0.0, kernel, "dense", m)

    @property
    def threshold(self) -> float:
        """:func:`kernel_threshold` of this matrix."""
        return kernel_threshold(self.size, self.sigma_max)

    @property
    def resolved(self) -> bool:
        """``sigma_low`` above :attr:`threshold`: the kernel is what the check expects."""
        return self.sigma_low > self.threshold


def sparse_laplacian(n: int, rows: NDArray[np.int64], cols: NDArray[np.int64],
                     off: ArrayLike, diag: ArrayLike) -> csc_matrix:
    """``diag(diag) - sparse(rows, cols, off)`` as a complex CSC matrix (edges unique)."""
    from scipy.sparse import coo_matrix

    k = np.arange(n)
    data = np.concatenate([-np.asarray(off, np.complex128), np.asarray(diag, np.complex128)])
    return coo_matrix((data, (np.concatenate([rows, k]), np.concatenate([cols, k]))),
                      shape=(n, n)).tocsc()


def spectrum(L: Any, kernel_basis: ArrayLike | None = None) -> Spectrum:
    """``sigma_3`` (with ``kernel_basis``, the known kernel ``span{1, beta}``) or
    ``sigma_min`` (without), and an upper bound on ``sigma_max``.

    Parameters
    ----------
    L : ndarray or scipy sparse matrix, (m, m)
        The Laplacian (dense: the reference SVD; sparse: the factorizations of the module
        docstring).
    kernel_basis : array_like of complex, (m, 2), optional
        Vectors the kernel must be spanned by (``[1, beta]``), given for ``L_s``.

    Returns
    -------
    Spectrum
    """
    m = L.shape[0]
    kernel = 0 if kernel_basis is None else 2
    if isinstance(L, np.ndarray):
        return Spectrum.of_singular_values(
            np.linalg.svd(L, compute_uv=False) if m else np.zeros(0), kernel)
    L = L.tocsc()
    top = _sigma_max_bound(L)
    if kernel_basis is None:
        low = _sigma_min(L)
    else:
        low = _sigma_3(L, np.asarray(kernel_basis, np.complex128))
    return Spectrum(low, top, kernel, "sparse", m)


def sigma_max_bound(L: Any) -> float:
    """``sigma_max(L)``: dense, the SVD's; sparse, the certified upper bound of the module
    docstring (0 for an empty matrix)."""
    if isinstance(L, np.ndarray):
        return float(np.linalg.svd(L, compute_uv=False)[0]) if L.size else 0.0
    return _sigma_max_bound(L.tocsc()) if L.shape[0] else 0.0


def _start(m: int) -> NDArray[np.complex128]:
    """A fixed generic start vector (deterministic Lanczos)."""
    rng = np.random.default_rng(20240611)
    return rng.standard_normal(m) + 1j * rng.standard_normal(m)


def _largest_eig(matvec: Any, m: int) -> float:
    """Largest eigenvalue of a Hermitian positive semi-definite operator of order ``m``.

    Lanczos with full reorthogonalization from a fixed start (deterministic), in plain
    numpy passes (no BLAS-threaded thin products, see :func:`_off`); it stops once the Ritz
    value's residual is below :data:`_LANCZOS_TOL` of it, or once the value has settled to
    that tolerance over 10 steps (a cluster at the top: the value converges before the
    vector). At most :data:`_LANCZOS_STEPS` steps.
    """
    q = _start(m)
    q /= np.sqrt((q.conj() * q).real.sum())
    basis = [q]
    alphas: list[float] = []
    betas: list[float] = []
    history: list[float] = []
    for k in range(min(m, _LANCZOS_STEPS)):
        w = matvec(basis[-1])
        alphas.append(float((basis[-1].conj() * w).real.sum()))
        for v in basis:  # full reorthogonalization, twice is enough
            w = w - v * (v.conj() * w).sum()
        for v in basis:
            w = w - v * (v.conj() * w).sum()
        beta = float(np.sqrt((w.conj() * w).real.sum()))
        T = np.diag(alphas) + np.diag(betas, 1) + np.diag(betas, -1)
        vals, vecs = np.linalg.eigh(T)
        theta = float(vals[-1])
        history.append(theta)
        if beta * abs(vecs[-1, -1]) <= _LANCZOS_TOL * abs(theta) or beta == 0.0 or k + 1 == m:
            return theta
        if len(history) > 10 and abs(history[-1] - history[-11]) <= _LANCZOS_TOL * abs(theta):
            return theta
        betas.append(beta)
        basis.append(w / beta)
    raise SpectrumError(f"Lanczos did not converge in {_LANCZOS_STEPS} steps on an operator of "
                        f"order {m}")


def _sigma_max_bound(L: csc_matrix) -> float:
    """A certified upper bound on ``sigma_max(L)`` (module docstring)."""
    from scipy.sparse import bmat, identity
    from scipy.sparse.linalg import splu

    m = L.shape[0]
    absL = abs(L)
    hoelder = float(np.sqrt(absL.sum(axis=0).max() * absL.sum(axis=1).max()))
    if hoelder == 0.0:
        return 0.0
    LH = L.conj().T.tocsc()
    theta, resid = _ritz_top(L, LH)
    # the bound, with a margin for the rounding of the inertia test itself
    mu = np.sqrt(max(theta, 0.0) + resid) * (1.0 + 64 * m * _EPS) + 64 * m * _EPS * hoelder
    if mu >= hoelder:
        return hoelder
    eye = identity(m, np.complex128, format="csc")
    K = bmat([[mu * eye, LH], [L, mu * eye]], format="csc")
    try:
        lu = splu(K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
    except RuntimeError:  # a zero pivot: not positive definite
        return hoelder
    pivots = lu.U.diagonal()
    no_pivoting = np.array_equal(lu.perm_r, lu.perm_c)
    if no_pivoting and np.all(pivots.real > 0):
        return float(mu)
    return hoelder


def _ritz_top(L: csc_matrix, LH: csc_matrix) -> tuple[float, float]:
    """The Rayleigh quotient ``theta`` of ``L^H L`` after :data:`_POWER_STEPS` power steps
    from a fixed start, and its residual norm ``|L^H L x - theta x|`` (``|x| = 1``)."""
    x = _start(L.shape[0])
    x /= np.linalg.norm(x)
    for _ in range(_POWER_STEPS):
        y = LH @ (L @ x)
        x = y / np.linalg.norm(y)
    y = LH @ (L @ x)
    theta = float(np.vdot(x, y).real)
    return theta, float(np.linalg.norm(y - theta * x))


def _factor(A: Any) -> Any:
    """Sparse LU of ``A``; None when it is exactly singular."""
    from scipy.sparse.linalg import splu

    try:
        return splu(A.tocsc(), permc_spec="COLAMD")
    except RuntimeError:  # "Factor is exactly singular"
        return None


def _sigma_min(L: csc_matrix) -> float:
    """``sigma_min(L)`` as ``1 / sigma_max(L^-1)``, by Lanczos on ``L^-1 L^-H``."""
    lu = _factor(L)
    if lu is None:
        return 0.0
    m = L.shape[0]
    lam = _largest_eig(lambda v: lu.solve(lu.solve(v, trans="H")), m)
    return float(1.0 / np.sqrt(lam)) if lam > 0 else float("inf")


def _sigma_3(L: csc_matrix, basis: NDArray[np.complex128]) -> float:
    """``sigma_3(L)`` for ``ker L`` spanned by ``basis`` (module docstring)."""
    m = L.shape[0]
    V = np.linalg.qr(basis)[0]  # orthonormal basis of span{1, beta}
    a, b = int(np.argmin(basis[:, 1].real)), int(np.argmax(basis[:, 1].real))
    if a == b:
        a, b = int(np.argmin(basis[:, 1].imag)), int(np.argmax(basis[:, 1].imag))
    Lr = L.tocsr()
    zero_rows = np.flatnonzero(np.asarray(abs(Lr).sum(axis=1)).ravel() == 0)
    if zero_rows.size > 2:  # each is a left null vector: ker L has dimension > 2
        return 0.0
    c, d = [*zero_rows.tolist(), *(x for x in (a, b) if x not in zero_rows)][:2]
    cols = np.setdiff1d(np.arange(m), [a, b])
    rows = np.setdiff1d(np.arange(m), [c, d])
    lu = _factor(Lr[rows][:, cols])
    if lu is None:
        return 0.0
    # left kernel: L^H y = 0 with (y_c, y_d) = e_k, from the columns kept
    border = Lr[[c, d]][:, cols].conj().T.toarray()
    Y = np.zeros((m, 2), np.complex128)
    Y[[c, d], [0, 1]] = 1.0
    Y[rows] = -lu.solve(border, trans="H")
    if not np.all(np.isfinite(Y)):
        return 0.0
    Y = np.linalg.qr(Y)[0]

    def pinv(f: NDArray[np.complex128]) -> NDArray[np.complex128]:
        """``L^+ f``: ``L x = f - Y Y^H f`` solved with ``x_a = x_b = 0``, then projected
        off ``span{1, beta}``."""
        x = np.zeros(m, np.complex128)
        x[cols] = lu.solve(_off(Y, f)[rows])
        return _off(V, x)

    def pinv_h(g: NDArray[np.complex128]) -> NDArray[np.complex128]:
        """``(L^+)^H g``: ``L^H y = g - V V^H g`` solved with ``y_c = y_d = 0``, then
        projected off ``Y``."""
        y = np.zeros(m, np.complex128)
        y[rows] = lu.solve(_off(V, g)[cols], trans="H")
        return _off(Y, y)

    lam = _largest_eig(lambda v: pinv(pinv_h(v)), m)
    return float(1.0 / np.sqrt(lam)) if lam > 0 else float("inf")


def _off(Q: NDArray[np.complex128], x: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """``x - Q Q^H x`` for orthonormal columns ``Q``, by elementwise sums: BLAS products of
    these thin shapes are slower, and on a loaded machine much slower, than one pass."""
    for q in Q.T:
        x = x - q * (q.conj() * x).sum()
    return x


def settling_rate(alpha: float, sigma: float) -> float:
    """Decay rate of the slowest mode of the linear loop at singular value ``sigma``.

    Each singular value ``sigma`` of ``L`` gives the modes ``lambda^3 + (1 + alpha) lambda^2
    + alpha lambda + sigma^2 = 0`` (docs/paper.md §3); the rate is ``-max Re lambda``,
    about ``sigma^2 / alpha`` for small ``sigma``.
    """
    roots = np.roots([1.0, 1.0 + alpha, alpha, sigma * sigma])
    return float(-np.max(roots.real))
