"""Compiled (numba) kernels of the composite law, held to the numpy reference.

The numpy modules of ``controllers/`` are the readable law, one equation per home; these
kernels are its scalar, per-agent form for speed: :class:`CompiledController` computes the
same accelerations and diagnostics as :class:`~controllers.composite.CompositeController`
(``tests/controllers/kernels/test_law.py`` holds them together). The JIT cache lives beside the
sources (``__pycache__``) or, where that is read-only, in numba's user cache directory
(``NUMBA_CACHE_DIR`` overrides both).
"""

from __future__ import annotations

from controllers.kernels.controller import CompiledController, CompiledProximity

__all__ = ["CompiledController", "CompiledProximity"]
