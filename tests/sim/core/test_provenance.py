"""Every package that can change a number is named, with the platform and the CPU target in
force; rectform holds numpy's and numba's CPU dispatch to the baseline unless told not to."""

from __future__ import annotations

import os
import subprocess
import sys

from sim.core.provenance import MEDIA_PACKAGES, RESULT_PACKAGES, provenance, versions

_PROBE = ("import sim.cli, numpy; from controllers.determinism import state; "
          "import json; print(json.dumps(state()))")


def _state(env: dict[str, str]) -> dict:
    import json
    clean = {k: v for k, v in os.environ.items()
             if k not in ("NUMBA_CPU_NAME", "NPY_DISABLE_CPU_FEATURES", "RECTFORM_CPU_DISPATCH",
                          "OPENBLAS_NUM_THREADS")}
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


def test_rectform_holds_the_cpu_target_to_the_baseline_by_default():
    s = _state({})
    assert s == {"numba_cpu": "generic", "numpy_dispatch": [], "blas_threads": "1",
                 "limited": True}


def test_a_user_can_free_the_dispatch_and_the_summary_says_so():
    s = _state({"RECTFORM_CPU_DISPATCH": "free"})
    assert s["numba_cpu"] == "host" and s["blas_threads"] == "default"
    assert s["limited"] is False
    s = _state({"OPENBLAS_NUM_THREADS": "2"})  # threads alone free the sums' order
    assert s["numba_cpu"] == "generic" and s["limited"] is False
    s = _state({"NPY_DISABLE_CPU_FEATURES": ""})  # one variable of the user's is kept
    assert s["numba_cpu"] == "generic"


def test_a_process_that_imported_numpy_first_is_not_limited():
    # what a plain Dask worker is: numpy (and OpenBLAS) loaded before rectform set the
    # variables, which then come too late for this process
    import json
    clean = {k: v for k, v in os.environ.items()
             if k not in ("NUMBA_CPU_NAME", "NPY_DISABLE_CPU_FEATURES", "RECTFORM_CPU_DISPATCH",
                          "OPENBLAS_NUM_THREADS")}
    probe = ("import numpy, sim.cli; from controllers.determinism import state; "
             "import json, os; print(json.dumps([state(), os.environ['OPENBLAS_NUM_THREADS']]))")
    out = subprocess.run([sys.executable, "-c", probe], env=clean, check=True,
                         capture_output=True, text=True, timeout=120).stdout
    s, variable = json.loads(out)
    assert variable == "1"  # set for the processes it starts, which it does limit
    assert s["blas_threads"] == "default" and s["limited"] is False


def test_rectform_version_prints_every_result_package():
    out = subprocess.run([sys.executable, "-m", "sim.cli", "--version"], check=True,
                         capture_output=True, text=True, timeout=60).stdout
    for pkg in RESULT_PACKAGES[1:]:
        assert f"  {pkg} " in out
    assert "target    numba" in out
