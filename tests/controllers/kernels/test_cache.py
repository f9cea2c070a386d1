"""The kernels' on-disk cache follows every source file they are compiled from.

numba's own check sees only the kernel's file: after an edit in a helper's file the old
machine code keeps running. The end-to-end test shows that on a plain ``njit(cache=True)``
kernel (the negative control) beside one under :func:`cached_njit`, in a copy of
``controllers/`` with its own numba cache.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import controllers.kernels.law
import controllers.kernels.neighbours
import sim.record.tally
import sim.world.records
from controllers.kernels.cache import source_modules

ROOT = Path(__file__).resolve().parents[3]

PROBE = """\
from numba import njit

from controllers.kernels.arith import cabs
from controllers.kernels.cache import cached_njit


@njit(cache=True)
def plain(x):
    return cabs(x, 0.0)


@cached_njit
def stamped(x):
    return cabs(x, 0.0)
"""

CALL = """\
from controllers.kernels.probe import plain, stamped
print(plain(-3.0), stamped(-3.0), sum(plain.stats.cache_hits.values()),
      sum(stamped.stats.cache_hits.values()))
"""


def _probe_tree(tmp_path: Path, unset: tuple[str, ...] = ()) -> dict[str, str]:
    """A copy of ``controllers/`` with the probe kernels in ``tmp_path``; the environment of
    a process that imports it, with a numba cache of its own and ``unset`` left out."""
    shutil.copytree(ROOT / "controllers", tmp_path / "controllers",
                    ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "controllers" / "kernels" / "probe.py").write_text(PROBE)
    env = {k: v for k, v in os.environ.items() if k not in unset}
    return env | {"PYTHONPATH": str(tmp_path), "NUMBA_CACHE_DIR": str(tmp_path / "cache")}


def _call(env: dict[str, str], cwd: Path, first: str = "") -> list[str]:
    """The probe's output in a fresh process that runs ``first`` before it."""
    return subprocess.run([sys.executable, "-c", first + CALL], env=env, cwd=cwd, check=True,
                          capture_output=True, text=True).stdout.split()


def test_each_kernel_is_keyed_on_the_helper_modules_it_compiles():
    law = set(source_modules(controllers.kernels.law.__name__))
    assert {"controllers.kernels.arith", "controllers.kernels.barrier",
            "controllers.kernels.distance", "controllers.kernels.search",
            "controllers.kernels.law"} <= law
    assert {"controllers.kernels.arith", "controllers.kernels.search",
            "sim.record.tally"} <= set(source_modules(sim.record.tally.__name__))
    assert {"controllers.kernels.arith", "controllers.kernels.search",
            "controllers.kernels.neighbours"} <= set(
        source_modules(controllers.kernels.neighbours.__name__))
    assert "sim.world.records" in source_modules(sim.world.records.__name__)
    # only what the kernels compile, and determinism.py, which decides how they round (its
    # state is in the key too): not the numpy reference or the world around them
    assert {m for m in law if not m.startswith("controllers.kernels.")} == {
        "controllers.determinism"}


def test_an_edit_in_a_helper_file_compiles_the_kernel_again(tmp_path):
    env = _probe_tree(tmp_path)

    def call() -> list[str]:
        return _call(env, tmp_path)

    assert call() == ["3.0", "3.0", "0", "0"]  # compiled
    assert call() == ["3.0", "3.0", "1", "1"]  # both from the cache
    arith = tmp_path / "controllers" / "kernels" / "arith.py"
    text = arith.read_text()
    line = "    re, im = abs(re), abs(im)\n"
    assert line in text
    arith.write_text(text.replace(line, line + "    re = 2.0 * re\n", 1))
    # numba's own check misses the edit: the plain kernel runs its old code from the cache;
    # the stamped one sees it and compiles the new code
    assert call() == ["3.0", "6.0", "1", "0"]
    assert call() == ["3.0", "6.0", "1", "1"]


def test_a_process_that_imports_numba_first_still_loads_its_first_kernel_from_the_cache(
        tmp_path):
    # numba reads its target from the environment when it is imported; determinism.py sets
    # it later there, so the first call would look its kernel up under the host CPU and
    # save it under the baseline's, missing the cache in every such process.
    env = _probe_tree(tmp_path, ("RECTFORM_CPU_DISPATCH", "NUMBA_CPU_NAME",
                                 "NUMBA_CPU_FEATURES"))

    def call() -> list[str]:
        return _call(env, tmp_path, "import numba\n")

    assert call() == ["3.0", "3.0", "0", "0"]  # compiled
    assert call() == ["3.0", "3.0", "1", "1"]  # both from the cache, the first call too


def test_the_simulator_still_imports_with_numbas_jit_disabled():
    # NUMBA_DISABLE_JIT=1 (numba's debugging switch) makes njit return the plain function,
    # which has no cache to stamp
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    subprocess.run([sys.executable, "-c", "import sim.pipeline.simulation"], env=env, cwd=ROOT,
                   check=True)


def test_the_kernels_round_as_numpy_does_in_either_dispatch():
    # numpy's complex multiply fuses its multiply-adds only where its AVX2/FMA loops run;
    # the kernels follow it both ways, and their cache keeps the two apart.
    probe = ("import controllers, numpy as np, controllers.kernels.arith as a, json;"
             "from numba import njit;"
             "f = njit(lambda x, y, z, w: a.cmul(x, y, z, w));"
             "r = np.random.default_rng(1); x = r.standard_normal((4, 2000));"
             "m = (x[0] + 1j * x[1]) * (x[2] + 1j * x[3]);"
             "k = [f(*x[:, i]) for i in range(2000)];"
             "print(json.dumps([a.FUSED, all(complex(*c) == z for c, z in zip(k, m))]))")
    clean = {k: v for k, v in os.environ.items()
             if k not in ("RECTFORM_CPU_DISPATCH", "NPY_DISABLE_CPU_FEATURES", "NUMBA_CPU_NAME")}
    for free in (False, True):
        env = clean | ({"RECTFORM_CPU_DISPATCH": "free"} if free else {})
        out = subprocess.run([sys.executable, "-c", probe], env=env, check=True,
                             capture_output=True, text=True, timeout=120).stdout
        fused, same = json.loads(out)
        assert same, (free, fused)
        assert fused == (free and _host_has_fma())


def _host_has_fma() -> bool:
    cpuinfo = Path("/proc/cpuinfo")
    return cpuinfo.exists() and " fma " in cpuinfo.read_text()


@pytest.mark.skipif(not _host_has_fma(), reason="numpy's loops fuse only on an FMA CPU")
def test_processes_that_round_either_way_keep_each_others_cache_entries(tmp_path):
    # a process that imports numpy before rectform runs numpy's fused loops, and its
    # kernels round so too (another compile): alternating with a plain process, each
    # loads its own kernels from the cache once they are compiled
    env = _probe_tree(tmp_path, ("RECTFORM_CPU_DISPATCH", "NPY_DISABLE_CPU_FEATURES",
                                 "NUMBA_CPU_NAME"))
    fused = "import numpy\nimport controllers.kernels.arith as a\nassert a.FUSED\n"
    assert _call(env, tmp_path)[3] == "0"  # compiled
    assert _call(env, tmp_path, fused)[3] == "0"  # compiled to fuse
    assert _call(env, tmp_path)[3] == "1"  # both from the cache
    assert _call(env, tmp_path, fused)[3] == "1"
