"""numba's start-up leaves ``scipy.linalg`` unimported where only rectform's kernels run,
and numba code that uses the BLAS keeps it.

The negative control is numba on its own: its first compiled call imports
``scipy.linalg`` (0.15-0.2 s of a run's start-up).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]

FIRST_CALL = """\
import json, sys
{imports}
import numba
one = numba.njit(lambda x: x + 1.0)
value = one(1.0)
print(json.dumps([value, "scipy.linalg" in sys.modules]))
"""

BLAS_AFTER = """\
import json, sys
import numpy as np
import numba
import controllers.kernels.cache
import numba.np.linalg
from sim.world.cpbody import read_state  # a kernel of rectform's, loaded first
read_state(np.zeros(0, np.uint64))
before = "scipy.linalg" in sys.modules
restored = numba.np.linalg.ensure_blas.__name__
dot = numba.njit(lambda a, b: np.dot(a, b))
rng = np.random.default_rng(3)
a, b = rng.standard_normal((5, 4)), rng.standard_normal((4, 3))
u, v = rng.standard_normal(7), rng.standard_normal(7)
print(json.dumps([before, restored, bool(np.allclose(dot(a, b), a @ b)),
                  bool(np.isclose(dot(u, v), u @ v)), "scipy.linalg" in sys.modules]))
"""


def _run(script: str) -> list[object]:
    out = subprocess.run([sys.executable, "-c", script], cwd=ROOT, check=True,
                         capture_output=True, text=True, timeout=300).stdout
    return list(json.loads(out))


def test_numba_on_its_own_imports_scipy_linalg_at_its_first_call():
    assert _run(FIRST_CALL.format(imports="")) == [2.0, True]


def test_with_rectforms_kernels_imported_the_first_call_leaves_scipy_linalg_alone():
    imports = "import controllers.kernels.cache"
    assert _run(FIRST_CALL.format(imports=imports)) == [2.0, False]


def test_numba_code_that_uses_the_blas_still_compiles_and_matches_numpy():
    before, restored, matrix, vector, after = _run(BLAS_AFTER)
    assert before is False
    assert restored == "ensure_blas"  # numba's own check answers every later question
    assert matrix and vector
    assert after is True  # numba imported scipy's BLAS when a kernel needed it
