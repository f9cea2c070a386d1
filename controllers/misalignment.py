"""Compass misalignment of eq. (4): the growth rate and the stability limit
(docs/robustness.md, "Compass misalignment").

Agent ``i`` senses its neighbours in a frame rotated by a fixed ``theta_i``: it reads
``exp(-i theta_i) (p_j - p_i)``, so the sensing Laplacian of ``dp~`` becomes
``E^H L_s``, ``E = diag(exp(i theta))``; its own velocity, its commands and the messages
are unchanged. The linear loop then has the characteristic matrix::

    (lam^2 + lam)(lam + alpha) I + L_s^H E^H L_s                              (eq. 4)

``E^H L_s`` keeps the kernel ``span{1, beta}`` (the double root at 0 stays, removed by the
same reduction as :func:`controllers.delay.reduced_basis`), but ``L_s^H E^H L_s`` is no
longer Hermitian: each eigenvalue ``nu`` of ``R^H L_s^H E^H L_s R`` gives the cubic
``lam^3 + (1 + alpha) lam^2 + alpha lam + nu``, stable iff ``nu`` lies inside the loop
``{-a(i omega)}``; for ``theta = 0`` the ``nu`` are ``sigma_k^2 < alpha (1 + alpha)``.

Pure numpy.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controllers.delay import reduced_basis
from controllers.formation import FormationLaw

__all__ = ["misalignment_growth", "misalignment_limit"]

#: Scan steps of the scale before the bisection (over ``|theta| <= pi``).
SCAN_STEPS = 64
_BISECTIONS = 48


def _growth(alpha: float, nu: NDArray[np.complex128]) -> float:
    """Largest real part of the roots of ``lam^3 + (1 + alpha) lam^2 + alpha lam + nu``."""
    comp = np.zeros((nu.size, 3, 3), np.complex128)
    comp[:, 0, 0] = -(1.0 + alpha)
    comp[:, 0, 1] = -alpha
    comp[:, 0, 2] = -nu
    comp[:, 1, 0] = comp[:, 2, 1] = 1.0
    return float(np.linalg.eigvals(comp).real.max(initial=-math.inf))


def _reduced_gram(law: FormationLaw) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """``(L_s R, R^H L_s^H)``: the factors of ``R^H L_s^H E^H L_s R``."""
    R = reduced_basis(law)
    LR = np.asarray(law.L_s) @ R
    return LR, LR.conj().T


def misalignment_growth(law: FormationLaw, theta: ArrayLike) -> float:
    """Growth rate (1/s) of the linear loop off its free modes with compass offsets ``theta``.

    Parameters
    ----------
    law : FormationLaw
        The law.
    theta : array_like of float, (n,) or scalar
        Each agent's frame rotation (rad); a scalar rotates every agent alike.

    Returns
    -------
    float
        The largest real part of the reduced characteristic roots: < 0 stable.
    """
    th = np.broadcast_to(np.asarray(theta, float), (law.n,))
    if not np.all(np.isfinite(th)):
        raise ValueError("theta must be finite angles (rad)")
    LR, RhLh = _reduced_gram(law)
    nu = np.linalg.eigvals(RhLh @ (np.exp(-1j * th)[:, None] * LR))
    return _growth(law.alpha, nu)


def misalignment_limit(law: FormationLaw, direction: ArrayLike = 1.0) -> float:
    """Least scale ``s > 0`` at which offsets ``theta = s direction`` destabilise the loop.

    Parameters
    ----------
    law : FormationLaw
        The law.
    direction : array_like of float, (n,) or scalar
        The pattern of the offsets: 1 (a common bias, rad), or a draw of ``N(0, 1)`` per
        agent (then ``s`` is the critical standard deviation of that draw).

    Returns
    -------
    float
        The critical scale, to ``1e-12`` relative; ``inf`` when stable up to
        ``max |theta| = pi``.
    """
    d = np.broadcast_to(np.asarray(direction, float), (law.n,))
    if not np.all(np.isfinite(d)) or not np.any(d):
        raise ValueError("direction must be finite and not all 0")
    if np.all(d == d[0]):
        # a common rotation: nu = exp(-i s d) sigma_k^2 from one Hermitian eigenproblem
        LR, RhLh = _reduced_gram(law)
        sig2 = np.linalg.eigvalsh(RhLh @ LR).astype(np.complex128)

        def growth(s: float) -> float:
            return _growth(law.alpha, np.exp(-1j * s * d[0]) * sig2)
    else:
        def growth(s: float) -> float:
            return misalignment_growth(law, s * d)

    top = math.pi / float(np.abs(d).max())
    lo = 0.0
    for k in range(1, SCAN_STEPS + 1):
        hi = top * k / SCAN_STEPS
        if growth(hi) >= 0:
            break
        lo = hi
    else:
        return math.inf
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if hi - lo <= 1e-12 * hi:
            break
        lo, hi = (mid, hi) if growth(mid) < 0 else (lo, mid)
    return hi
