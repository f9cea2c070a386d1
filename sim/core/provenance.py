"""What can change a number: the versions of every package that computes a result, the
platform, and the CPU target that numpy and numba were held to.

summary.json, sweep.json and compare.json carry :func:`provenance`; ``rectform --version``
prints it. Two runs whose ``versions`` and ``platform.determinism`` agree give the same
numbers bit for bit (docs/reproducibility.md).
"""

from __future__ import annotations

import platform
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

#: Packages whose code computes a run's numbers: the law, the QP, the physics, the input.
RESULT_PACKAGES = ("rectform", "numpy", "scipy", "numba", "llvmlite", "pymunk", "daqp",
                   "pydantic", "pyyaml")
#: Packages that draw and encode the outputs (videos, plots), not the numbers.
MEDIA_PACKAGES = ("pygame-ce", "imageio", "imageio-ffmpeg", "matplotlib", "pillow")


def _version(pkg: str) -> str:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return "not installed"


def _cpu_model() -> str:
    """The CPU's model name (Linux: /proc/cpuinfo), else what ``platform`` knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


@cache  # importlib.metadata reads the installed files: once a process
def versions() -> dict[str, str]:
    """Python and every package of :data:`RESULT_PACKAGES` and :data:`MEDIA_PACKAGES`."""
    out = {"python": platform.python_version()}
    out.update((pkg, _version(pkg)) for pkg in RESULT_PACKAGES + MEDIA_PACKAGES)
    return out


@cache
def machine() -> dict[str, Any]:
    """The platform, the CPU, and the CPU target in force (``determinism``)."""
    from controllers.determinism import state

    return {"system": platform.system(), "machine": platform.machine(),
            "implementation": platform.python_implementation(), "cpu": _cpu_model(),
            "determinism": state()}


def provenance() -> dict[str, Any]:
    """``{"versions": ..., "platform": ...}``, as the JSON outputs carry them."""
    return {"versions": dict(versions()), "platform": dict(machine())}


def describe() -> str:
    """The text of ``rectform --version``: one ``name version`` line each, then the platform."""
    v, m = versions(), machine()
    width = max(map(len, v))
    lines = [f"rectform {v['rectform']}", ""]
    lines += [f"  {k.ljust(width)}  {x}" for k, x in v.items() if k != "rectform"]
    d = m["determinism"]
    lines += ["", f"  platform  {m['system']} {m['machine']} ({m['implementation']})",
              f"  cpu       {m['cpu']}",
              f"  target    numba {d['numba_cpu']}, numpy dispatch "
              f"{', '.join(d['numpy_dispatch']) or 'baseline only'}, BLAS threads "
              f"{d['blas_threads']}, BLAS kernels {d.get('blas_core', 'host')} "
              + ("(limited: identical on any x86-64 CPU with AVX2 and FMA)" if d["limited"]
                 else "(free)")]
    return "\n".join(lines)
