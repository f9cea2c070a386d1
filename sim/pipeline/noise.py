"""Gaussian noise on complex values (positions, accelerations), as the sensing and the
actuation disturbances add it: ``z + std (x + i y)`` with ``x``, ``y`` standard normal draws
per world axis.

:func:`added` is one compiled loop with numpy's operations in numpy's order (``1j * y``,
the sum, the product by ``std``, then ``z +``), so the same bits as the numpy expression
(:mod:`controllers.kernels.arith`), in one call where numpy makes four arrays.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from controllers.kernels.arith import cmul
from controllers.kernels.cache import cached_njit

__all__ = ["added"]


def added(z: NDArray[np.complex128], std: float, x: NDArray[np.float64],
          y: NDArray[np.float64]) -> NDArray[np.complex128]:
    """``z + std * (x + 1j * y)``, as numpy rounds it."""
    return _added(z, float(std), x, y)


@cached_njit
def _added(z: np.ndarray, std: float, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    out = np.empty(len(z), np.complex128)
    for q in range(len(z)):
        jr, ji = cmul(0.0, 1.0, y[q], 0.0)  # 1j * y
        nr, ni = cmul(std, 0.0, x[q] + jr, 0.0 + ji)  # std * (x + 1j y)
        out[q] = complex(z[q].real + nr, z[q].imag + ni)
    return out
