"""numba's on-disk cache, checked against every source file a kernel is compiled from.

numba checks a cached kernel against its own source file only. A helper it calls from
another file (``arith.py``, ``distance.py``, ``search.py``) is compiled into it, but an edit
there goes unnoticed, and the old machine code keeps running: numba's documentation lists
this as a limit of its cache. :func:`cached_njit` is ``numba.njit(cache=True)`` with the
kernel's cache entries also keyed on a SHA-256 of the source files of every module of this
project that the kernel's module takes functions from, directly or through those modules.
An edit in any of them compiles the kernel again. The kernels compiled to round as numpy's
fused loops do (a process that imported numpy before rectform, ``arith.FUSED``) keep cache
files of their own beside the others.
"""

from __future__ import annotations

import hashlib
import os
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from numba import njit

from controllers.determinism import numpy_fuses
from controllers.kernels.startup import defer_blas_check

__all__ = ["cached_njit", "source_modules"]

#: The top-level packages whose modules count as the kernels' sources.
_PROJECT = ("controllers", "sim")

defer_blas_check()  # before any kernel's first call, which loads numba's registries


def _home(obj: object) -> str | None:
    """The project module ``obj`` is, or that defines it (a function, class or dispatcher)."""
    name: object = None
    if isinstance(obj, ModuleType):
        name = obj.__name__
    elif callable(obj):
        name = getattr(getattr(obj, "py_func", obj), "__module__", None)
    return name if isinstance(name, str) and name.split(".")[0] in _PROJECT else None


def source_modules(module: str) -> list[str]:
    """``module`` and every project module it takes functions, classes or modules from, at
    its top level, and so on through those (sorted names)."""
    seen: set[str] = set()
    todo = [module]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        for obj in list(vars(sys.modules[name]).values()):
            home = _home(obj)
            if home is not None and home in sys.modules:
                todo.append(home)
    return sorted(seen)


def _digest(modules: list[str]) -> str:
    h = hashlib.sha256()
    # the kernels round as numpy's loops do here (arith.FUSED): that too keys the cache
    h.update(b"numpy-fused" if numpy_fuses() else b"numpy-baseline")
    for name in modules:
        path = sys.modules[name].__file__
        if path is None:
            raise RuntimeError(f"{name} has no source file to key the kernels' cache on")
        h.update(name.encode())
        h.update(Path(path).read_bytes())
    return h.hexdigest()


def cached_njit(func: Callable[..., Any]) -> Any:
    """``numba.njit(cache=True)(func)``, whose cache entries hold only while the source files
    of :func:`source_modules` of ``func``'s module are unchanged.

    Apply it where ``@njit(cache=True)`` would go, after the module's imports (the modules
    it takes helpers from are found through them).
    """
    dispatcher: Any = njit(cache=True)(func)
    if not hasattr(dispatcher, "_cache"):  # NUMBA_DISABLE_JIT: the plain function, no cache
        return dispatcher
    index = dispatcher._cache._cache_file  # numba's index of this kernel's cache entries
    # numba rejects an index whose stamp differs from this one, and compiles anew
    index._source_stamp = (index._source_stamp, _digest(source_modules(func.__module__)))
    if numpy_fuses():
        # the kernels' other rounding keeps files of its own: one index for both would hold
        # one stamp, and a process of each kind would compile again after the other
        base = index._index_name.removesuffix(".nbi") + ".fused"
        index._index_name = f"{base}.nbi"
        index._index_path = os.path.join(index._cache_path, index._index_name)
        index._data_name_pattern = f"{base}.{{number:d}}.nbc"
    return dispatcher
