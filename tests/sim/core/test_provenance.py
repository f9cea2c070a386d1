"""Every package that can change a number is named, with the platform and the CPU target in
force; rectform holds numpy's and numba's CPU dispatch to the baseline unless told not to."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from controllers.determinism import BLAS_CORE, BLAS_CORE_NEEDS, VARIABLES, cpu_flags
from sim.core.provenance import MEDIA_PACKAGES, RESULT_PACKAGES, provenance, versions

_PROBE = ("import sim.cli, numpy; from controllers.determinism import state; "
          "import json; print(json.dumps(state()))")


def _state(env: dict[str, str]) -> dict:
    import json
    clean = {k: v for k, v in os.environ.items() if k not in VARIABLES}
    out = subprocess.run([sys.executable, "-c", _PROBE], env=clean | env, check=True,
                         capture_output=True, text=True, timeout=120).stdout
    return json.loads(out)


def test_the_versions_name_the_law_the_qp_and_the_physics():
    v = versions()
    for pkg in ("numba", "llvmlite", "numpy", "scipy", "pymunk", "daqp", *MEDIA_PACKAGES):
        assert pkg in v
    assert set(RESULT_PACKAGES) <= set(v)
    p = provenance()["platform"]
    assert {"system", "machine", "cpu", "determinism"} <= set(p)


#: Whether this machine can run OpenBLAS's AVX2 kernels, which rectform then asks for.
_AVX2 = set(BLAS_CORE_NEEDS) <= cpu_flags()


@pytest.mark.skipif(not _AVX2, reason="a CPU without AVX2 and FMA runs OpenBLAS's own choice")
def test_rectform_holds_the_cpu_target_to_the_baseline_by_default():
    s = _state({})
    assert s == {"numba_cpu": "generic", "numpy_dispatch": [], "blas_threads": "1",
                 "blas_core": BLAS_CORE, "limited": True}


def test_the_blas_kernels_are_asked_for_only_where_the_cpu_runs_them(tmp_path):
    # the flags of a CPU with AVX2 and FMA, and of one without (an x86-64-v2 CPU)
    v3 = tmp_path / "v3"
    v3.write_text("processor\t: 0\nflags\t\t: fpu sse4_2 avx avx2 fma bmi2\n")
    v2 = tmp_path / "v2"
    v2.write_text("processor\t: 0\nflags\t\t: fpu sse4_2 popcnt\n")
    assert set(BLAS_CORE_NEEDS) <= cpu_flags(str(v3))
    assert not set(BLAS_CORE_NEEDS) <= cpu_flags(str(v2))
    assert cpu_flags(str(tmp_path / "absent")) == frozenset()
    # a kernel choice of the user's is kept, and is not the baseline
    s = _state({"OPENBLAS_CORETYPE": "SkylakeX"})
    assert s["blas_core"] == "SkylakeX" and s["limited"] is False


def test_a_user_can_free_the_dispatch_and_the_summary_says_so():
    s = _state({"RECTFORM_CPU_DISPATCH": "free"})
    assert s["numba_cpu"] == "host" and s["blas_threads"] == "default"
    assert s["blas_core"] == "host"
    assert s["limited"] is False
    s = _state({"OPENBLAS_NUM_THREADS": "2"})  # threads alone free the sums' order
    assert s["numba_cpu"] == "generic" and s["limited"] is False
    s = _state({"NPY_DISABLE_CPU_FEATURES": ""})  # one variable of the user's is kept
    assert s["numba_cpu"] == "generic"


def test_a_process_that_imported_numpy_first_is_not_limited():
    # what a plain Dask worker is: numpy (and OpenBLAS) loaded before rectform set the
    # variables, which then come too late for this process
    import json
    clean = {k: v for k, v in os.environ.items() if k not in VARIABLES}
    probe = ("import numpy, sim.cli; from controllers.determinism import state; "
             "import json, os; print(json.dumps([state(), os.environ['OPENBLAS_NUM_THREADS']]))")
    out = subprocess.run([sys.executable, "-c", probe], env=clean, check=True,
                         capture_output=True, text=True, timeout=120).stdout
    s, variable = json.loads(out)
    assert variable == "1"  # set for the processes it starts, which it does limit
    assert s["blas_threads"] == "default" and s["blas_core"] == "host"
    assert s["limited"] is False


def test_rectform_version_prints_every_result_package():
    out = subprocess.run([sys.executable, "-m", "sim.cli", "--version"], check=True,
                         capture_output=True, text=True, timeout=60).stdout
    for pkg in RESULT_PACKAGES[1:]:
        assert f"  {pkg} " in out
    assert "target    numba" in out
