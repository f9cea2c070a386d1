"""One set of numbers on every x86-64 CPU with AVX2 and FMA: numpy's loops, the compiled
kernels and the BLAS built for one CPU, not for the one they run on.

numba compiles for the host CPU by default (AVX2, FMA, AVX-512 where present) and numpy
picks SIMD loops for some ufuncs (``tan``, ``power``, ``exp``, ...) at run time by CPU
feature; either can change the last bit of a result between two machines, and the paper's
switched law (sgn, the barriers' steep derivatives) lets a last bit grow into a different
trajectory. So :func:`apply` asks them for one target before they are imported:

- ``NUMBA_CPU_NAME=generic`` (numba then also leaves ``NUMBA_CPU_FEATURES`` empty);
- ``NPY_DISABLE_CPU_FEATURES`` set to numpy's dispatch targets above its x86-64-v2 baseline;
- ``OPENBLAS_NUM_THREADS=1``: OpenBLAS (numpy's and scipy's BLAS) splits a long product's
  sums across as many threads as the machine has cores, so from about 10,000 agents the
  formation fit's ``p @ pinv`` can have other last bits on a machine with another core
  count (docs/reproducibility.md);
- ``OPENBLAS_CORETYPE=Haswell``: OpenBLAS also picks its kernels by CPU (AVX-512 ones on an
  AVX-512 CPU, AVX2 ones on an AVX2 CPU), and they sum in another order, so the same run has
  other bits on the two. The Haswell kernels need AVX2 and FMA; on a CPU without them (or
  where the CPU's flags cannot be read) the variable is left unset and :func:`state` says
  so.

A variable the user has set is kept, and ``RECTFORM_CPU_DISPATCH=free`` leaves all four
at their defaults (the host CPU: the fastest code, and numbers that may differ from
another machine's in the last bits). Where numpy was imported before rectform, its dispatch
is already fixed: :func:`state` reports what is in force, and summary.json records it. Where
numba was, :func:`apply` has it read its target again, which holds from its first compile
on (numba builds its code generator then).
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

#: OpenBLAS's kernels: the AVX2 ones, the widest that nearly every x86-64 CPU in service
#: runs, and those the committed records were made with.
BLAS_CORE = "Haswell"
#: The CPU flags (``/proc/cpuinfo``) the :data:`BLAS_CORE` kernels need.
BLAS_CORE_NEEDS = ("avx2", "fma")

#: The variable that opts out: ``free`` leaves numpy's dispatch, numba's target and the BLAS
#: threads and kernels alone.
OPT_OUT = "RECTFORM_CPU_DISPATCH"
#: Every variable :func:`apply` sets or reads.
VARIABLES = ("NUMBA_CPU_NAME", "NPY_DISABLE_CPU_FEATURES", "OPENBLAS_NUM_THREADS",
             "OPENBLAS_CORETYPE", OPT_OUT)

#: The OpenBLAS variables that were unset when numpy (which loads OpenBLAS) was imported
#: before :func:`apply` set them (a Dask worker imports numpy first): this process runs
#: OpenBLAS's defaults, and the variables, set too late for it, no longer tell.
_blas_unset_at_load: frozenset[str] = frozenset()


def cpu_flags(path: str = "/proc/cpuinfo") -> frozenset[str]:
    """The CPU's feature flags as Linux lists them (empty where they cannot be read)."""
    try:
        with open(path, encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("flags"):
                    return frozenset(line.partition(":")[2].split())
    except OSError:
        pass
    return frozenset()


def apply() -> None:
    """Set the four variables unless the user set them or opted out (call before numpy or
    numba loads)."""
    global _blas_unset_at_load
    if os.environ.get(OPT_OUT, "").lower() == "free":
        return
    if "numpy" in sys.modules:
        _blas_unset_at_load = frozenset(
            k for k in ("OPENBLAS_NUM_THREADS", "OPENBLAS_CORETYPE") if k not in os.environ)
    os.environ.setdefault("NUMBA_CPU_NAME", NUMBA_CPU)
    os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", NUMPY_DISPATCH_OFF)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", BLAS_THREADS)
    if set(BLAS_CORE_NEEDS) <= cpu_flags():
        os.environ.setdefault("OPENBLAS_CORETYPE", BLAS_CORE)
    config = sys.modules.get("numba.core.config")
    if config is not None:
        # numba read its target when it was imported; its compiler reads it again before
        # each compile, but its cache looks the first kernel up before that: read it now,
        # or that kernel misses the cache in every process that imports numba first.
        config.reload_config()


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


def _blas(variable: str, default: str) -> str:
    """An OpenBLAS variable as this process's OpenBLAS read it (``default``: unset, or set
    only after numpy loaded OpenBLAS)."""
    if variable in _blas_unset_at_load:
        return default
    return os.environ.get(variable) or default


def state() -> dict[str, object]:
    """What is in force in this process: numba's target, numpy's active dispatch, the BLAS
    threads and kernels.

    ``numpy_dispatch`` lists the dispatch targets above the baseline that numpy uses here
    (empty: baseline loops only); ``blas_threads`` is ``OPENBLAS_NUM_THREADS`` ("default":
    one per core); ``blas_core`` is ``OPENBLAS_CORETYPE`` ("host": the kernels OpenBLAS
    picks for this CPU); ``limited`` is True when all four are at their baseline. A process
    that imported numpy before rectform keeps the dispatch and the BLAS it started with, and
    is reported so.
    """
    active = _umath_active()
    cpu = os.environ.get("NUMBA_CPU_NAME") or "host"
    if "numba" in sys.modules:  # what numba read (at its import, or again in apply)
        cpu = getattr(importlib.import_module("numba.core.config"), "CPU_NAME", None) or "host"
    blas = _blas("OPENBLAS_NUM_THREADS", "default")
    core = _blas("OPENBLAS_CORETYPE", "host")
    return {"numba_cpu": cpu, "numpy_dispatch": active, "blas_threads": blas,
            "blas_core": core,
            "limited": (cpu == NUMBA_CPU and not active and blas == BLAS_THREADS
                        and core.lower() == BLAS_CORE.lower())}
