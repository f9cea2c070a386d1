"""One set of numbers on every x86-64 CPU: numpy's loops and the compiled kernels built for
a baseline CPU, not for the one they run on.

numba compiles for the host CPU by default (AVX2, FMA, AVX-512 where present) and numpy
picks SIMD loops for some ufuncs (``tan``, ``power``, ``exp``, ...) at run time by CPU
feature; either can change the last bit of a result between two machines, and the paper's
switched law (sgn, the barriers' steep derivatives) lets a last bit grow into a different
trajectory. So :func:`apply` asks both for their baseline before they are imported:

- ``NUMBA_CPU_NAME=generic`` (numba then also leaves ``NUMBA_CPU_FEATURES`` empty);
- ``NPY_DISABLE_CPU_FEATURES`` set to numpy's dispatch targets above its x86-64-v2 baseline;
- ``OPENBLAS_NUM_THREADS=1``: OpenBLAS (numpy's and scipy's BLAS) splits a long product's
  sums across as many threads as the machine has cores, so from about 10,000 agents the
  formation fit's ``p @ pinv`` can have other last bits on a machine with another core
  count (docs/reproducibility.md).

A variable the user has set is kept, and ``RECTFORM_CPU_DISPATCH=free`` leaves both
libraries at their defaults (the host CPU: the fastest code, and numbers that may differ from
another machine's in the last bits). Where numpy was imported before rectform, its dispatch
is already fixed: :func:`state` reports what is in force, and summary.json records it.
"""

from __future__ import annotations

import importlib
import os
import sys

#: numba's target for the compiled kernels.
NUMBA_CPU = "generic"
#: numpy 2.4's run-time dispatch targets above its x86-64-v2 baseline (``__cpu_dispatch__``).
NUMPY_DISPATCH_OFF = "X86_V3,X86_V4,AVX512_ICL,AVX512_SPR"


#: OpenBLAS threads: one, so that every sum has one order whatever the core count.
BLAS_THREADS = "1"

#: The variable that opts out: ``free`` leaves numpy's dispatch, numba's target and the BLAS
#: threads alone.
OPT_OUT = "RECTFORM_CPU_DISPATCH"

#: The BLAS threads OpenBLAS started with when numpy (which loads it) was imported before
#: :func:`apply` set the variable (a Dask worker imports numpy first): "default", and the
#: variable, set too late for this process, no longer tells. None: the variable tells.
_blas_at_load: str | None = None


def apply() -> None:
    """Set the three variables unless the user set them or opted out (call before numpy or
    numba loads)."""
    global _blas_at_load
    if os.environ.get(OPT_OUT, "").lower() == "free":
        return
    if "numpy" in sys.modules and "OPENBLAS_NUM_THREADS" not in os.environ:
        _blas_at_load = "default"
    os.environ.setdefault("NUMBA_CPU_NAME", NUMBA_CPU)
    os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", NUMPY_DISPATCH_OFF)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", BLAS_THREADS)


def numpy_fuses() -> bool:
    """True when numpy's complex loops fuse multiply-adds (FMA) in this process: a dispatch
    target above its x86-64-v2 baseline is active (each has FMA3). The compiled kernels
    round as numpy does (``kernels/arith.py``), so they follow this."""
    return bool(_umath_active())


def _umath_active() -> list[str]:
    try:
        umath = importlib.import_module("numpy._core._multiarray_umath")
    except ImportError:  # numpy 1.x
        umath = importlib.import_module("numpy.core._multiarray_umath")
    return [f for f in umath.__cpu_dispatch__ if umath.__cpu_features__.get(f)]


def state() -> dict[str, object]:
    """What is in force in this process: numba's target, numpy's active dispatch and the
    BLAS threads.

    ``numpy_dispatch`` lists the dispatch targets above the baseline that numpy uses here
    (empty: baseline loops only); ``blas_threads`` is ``OPENBLAS_NUM_THREADS`` ("default":
    unset, or set only after numpy loaded OpenBLAS: one per core); ``limited`` is True when
    all three are at their baseline. A process that imported numpy before rectform keeps
    the dispatch and the BLAS threads it started with, and is reported so.
    """
    active = _umath_active()
    cpu = os.environ.get("NUMBA_CPU_NAME") or "host"
    if "numba" in sys.modules:  # what numba read when it was imported
        cpu = getattr(importlib.import_module("numba.core.config"), "CPU_NAME", None) or "host"
    blas = _blas_at_load or os.environ.get("OPENBLAS_NUM_THREADS") or "default"
    return {"numba_cpu": cpu, "numpy_dispatch": active, "blas_threads": blas,
            "limited": cpu == NUMBA_CPU and not active and blas == BLAS_THREADS}
