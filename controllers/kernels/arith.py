"""Scalar arithmetic that rounds the way numpy's array loops do.

The compiled kernels reproduce the numpy reference bit for bit, so every operation whose
numpy loop rounds differently from the obvious scalar formula has its twin here:

* complex multiply: numpy's SIMD loop computes ``re = muladd(ar, br, -(ai bi))`` and
  ``im = muladd(ar, bi, ai br)``;
* complex absolute value: ``larger * sqrt(muladd(ratio, ratio, 1))`` with
  ``ratio = smaller / larger`` (numpy's SIMD ``absolute``), not libm's ``hypot``;
* complex divided by a real ``r`` (promoted to ``r + 0j``): Smith's algorithm, i.e. a
  product with ``1 / r``, not a division.

``muladd`` is what numpy's loops do in this process: a fused multiply-add (one rounding)
where its dispatch runs the AVX2/FMA loops, a product and a sum (two roundings) at its
baseline, which rectform holds it to (``controllers/determinism.py``). :data:`FUSED` is
fixed at import, compiled into the kernels as a constant, and part of their cache key.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, cast

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, register_jitable

from controllers.determinism import numpy_fuses

__all__ = ["FUSED", "cabs", "cdiv_real", "cmul", "fma", "muladd"]

#: Whether numpy's loops fuse multiply-adds here (:func:`muladd` follows them).
FUSED = numpy_fuses()


@intrinsic
def _llvm_fma(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        d = ir.DoubleType()
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(d, [d, d, d]),
                                            "llvm.fma.f64")
        return builder.call(fn, args)

    return sig, codegen


#: ``a * b + c`` with one rounding (LLVM's ``llvm.fma.f64``), inside compiled code.
fma = cast(Callable[[float, float, float], float], _llvm_fma)


@register_jitable
def muladd(a: float, b: float, c: float) -> float:
    """``a * b + c`` rounded as numpy's loops round it here: once where they fuse, else
    twice."""
    if FUSED:
        return fma(a, b, c)
    return a * b + c


@register_jitable
def cmul(ar: float, ai: float, br: float, bi: float) -> tuple[float, float]:
    """``(ar + i ai) (br + i bi)`` as numpy's complex multiply rounds it."""
    return muladd(ar, br, -(ai * bi)), muladd(ar, bi, ai * br)


@register_jitable
def cabs(re: float, im: float) -> float:
    """``|re + i im|`` as numpy's complex ``absolute`` rounds it."""
    re, im = abs(re), abs(im)
    if re == math.inf or im == math.inf:
        return math.inf
    if re != re or im != im:
        return math.nan
    larger = re if re > im else im
    smaller = im if im < re else re
    if larger == 0.0:
        return larger
    ratio = smaller / larger
    return math.sqrt(muladd(ratio, ratio, 1.0)) * larger


@register_jitable
def cdiv_real(zr: float, zi: float, r: float) -> tuple[float, float]:
    """``(zr + i zi) / r`` for real ``r != 0`` as numpy divides by ``r + 0j`` (Smith)."""
    rat = 0.0 / r
    scl = 1.0 / (r + 0.0 * rat)
    return (zr + zi * rat) * scl, (zi - zr * rat) * scl
