"""The sign function of eqs. (5) and (7) and its boundary-layer variant (docs/paper.md §4).

The paper's switched terms ``u_ic = (|u_if| + mu3) sgn(G_i)`` (eq. 5) and
``u_ia = (|u_if| + mu4) sgn(zeta_i)`` (eq. 7) share one form, :func:`switched_term`.
For a complex number ``sgn z = z / |z|`` (a unit vector in the plane) and ``sgn 0 = 0``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["sgn_eps", "switched_term"]


def sgn_eps(z: ArrayLike, eps: float = 0.0) -> np.ndarray:
    """Complex sign with an optional boundary layer.

    Parameters
    ----------
    z : array_like of complex
        Vectors in the plane, as complex numbers ``x + 1j*y``.
    eps : float, default 0.0
        Boundary-layer width. ``eps = 0`` is the paper's ``sgn``: ``z / |z|``, with
        ``sgn(0) = 0``. ``eps > 0`` gives ``z / max(|z|, eps)``: a unit vector for
        ``|z| >= eps`` and a linear ramp ``z / eps`` inside the layer (removes chattering).

    Returns
    -------
    numpy.ndarray of complex
        Same shape as ``z``; every entry has modulus ``<= 1``.

    Raises
    ------
    ValueError
        If ``eps`` is negative or not finite.

    Examples
    --------
    >>> complex(sgn_eps(3 + 4j))
    (0.6+0.8j)
    >>> complex(sgn_eps(0.1j, 0.2))
    0.5j
    """
    if not np.isfinite(eps) or eps < 0:
        raise ValueError(f"sgn_eps: eps must be a finite number >= 0, got {eps!r}")
    z = np.asarray(z, dtype=complex)
    mag = np.abs(z)
    if eps > 0:
        mag = np.maximum(mag, eps)
    out = np.zeros_like(z)
    # sgn(0) = 0: divide only where |z| > 0 (no 0/0 RuntimeWarning).
    np.divide(z, mag, out=out, where=mag > 0)
    return out


def switched_term(u_f: ArrayLike, mu: float, z: ArrayLike, eps: float = 0.0) -> np.ndarray:
    """The switched term shared by eqs. (5) and (7): ``(|u_f| + mu) sgn_eps(z, eps)``.

    Parameters
    ----------
    u_f : array_like of complex
        Formation control ``u_if`` of eq. (4), one per agent.
    mu : float
        Gain ``mu3`` (eq. 5) or ``mu4`` (eq. 7), ``>= 0``: the acceleration margin beyond
        cancelling ``u_if``.
    z : array_like of complex
        Switching direction: ``G_i`` (eq. 5) or ``zeta_i`` (eq. 7), same shape as ``u_f``.
    eps : float, default 0.0
        Boundary layer of :func:`sgn_eps` (0 = the paper).

    Returns
    -------
    numpy.ndarray of complex
        ``(|u_f| + mu) * sgn_eps(z, eps)``; zero where ``z == 0``.

    Raises
    ------
    ValueError
        If ``mu`` is negative or not finite, or ``eps`` is invalid.
    """
    if not np.isfinite(mu) or mu < 0:
        raise ValueError(f"switched_term: gain mu must be a finite number >= 0, got {mu!r}")
    u_f = np.asarray(u_f, dtype=complex)
    return (np.abs(u_f) + mu) * sgn_eps(z, eps)
