"""numba's start-up without ``scipy.linalg``, which no kernel here calls.

numba's first compiled call in a process (a cache load too) loads its numpy registries,
and with them ``numba.np.arraymath``, which asks once whether ``np.dot`` can call a BLAS
(``_check_blas``) by importing ``scipy.linalg.cython_blas``: ``scipy.linalg`` and what it
imports (scipy's array-API layer, ``numpy.testing``), 0.15-0.2 s of a run's start-up
(docs/performance.md, "Start-up against IR-SIM"). :func:`defer_blas_check` answers that one
question from the files scipy installed, without importing them. numba's own check runs,
importing ``scipy.linalg``, wherever a kernel uses the BLAS (``np.dot``, ``@``,
``np.linalg``) and is compiled: the answer is the same, so is every kernel's machine code,
and other numba code in the process keeps its linear algebra.
"""

from __future__ import annotations

import importlib.util
import sys
from importlib.machinery import PathFinder

__all__ = ["defer_blas_check"]


def _blas_installed() -> bool:
    """Whether scipy provides ``scipy.linalg.cython_blas``, found without importing scipy."""
    scipy = importlib.util.find_spec("scipy")
    if scipy is None or not scipy.submodule_search_locations:
        return False
    folders = [f"{folder}/linalg" for folder in scipy.submodule_search_locations]
    return PathFinder.find_spec("scipy.linalg.cython_blas", folders) is not None


def defer_blas_check() -> None:
    """Have numba's start-up check for a BLAS answered without importing ``scipy.linalg``.

    numba asks through ``numba.np.linalg.ensure_blas`` (raises ImportError: no BLAS). Its
    first call, from ``numba.np.arraymath`` as numba loads its registries, is answered by
    :func:`_blas_installed` and puts numba's own function back for every later call. Does
    nothing once numba has loaded its registries (the question is answered then).
    """
    if "numba.np.arraymath" in sys.modules:
        return
    import numba.np.linalg as linalg

    numba_check = linalg.ensure_blas

    def first_check() -> None:
        linalg.ensure_blas = numba_check
        if not _blas_installed():
            numba_check()  # raises numba's own ImportError

    linalg.ensure_blas = first_check
