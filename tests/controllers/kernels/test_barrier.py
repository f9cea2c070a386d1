"""The compiled barrier derivatives return the reference's bits (eqs. 5 and 7)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.avoidance import dtheta_dd
from controllers.connectivity import dlambda_dd
from controllers.kernels import barrier
from sim.pipeline.bench import GAINS

G = GAINS
AVOID = (G.r_a, G.R_a, G.mu1, G.delta)
MAINTAIN = (G.r_m, G.R_m, G.mu2, G.delta)


def _distances(seed: int) -> np.ndarray:
    """Distances across both bands, with their clamps and edges exactly hit."""
    rng = np.random.default_rng(seed)
    d = rng.uniform(-0.3, 7.0, int(rng.integers(1, 80)))
    edges = [G.r_a, G.r_a + G.delta, G.R_a, G.r_m, G.R_m - G.delta, G.R_m, 0.0]
    d[rng.integers(len(d), size=3)] = rng.choice(edges, 3)
    return np.concatenate([d, rng.uniform(G.r_a, G.R_a, 1), rng.uniform(G.r_m, G.R_m, 1)])


def _bits(x: object) -> np.ndarray:
    return np.asarray(x, np.float64).view(np.int64)


@pytest.fixture(params=[True, False], ids=["compiled libm", "numpy's calls"])
def libm(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> bool:
    """Both paths: tan and the powers compiled (numpy at its baseline, as here by default)
    and numpy's own calls between the compiled parts (numpy's dispatch free)."""
    if request.param and not barrier.LIBM:
        pytest.skip("numpy's dispatch is free here: its loops need not be libm's")
    monkeypatch.setattr(barrier, "LIBM", request.param)
    return bool(request.param)


@pytest.mark.parametrize("seed", range(40))
def test_same_bits_as_the_reference(seed: int, libm: bool) -> None:
    d = _distances(seed)
    th, lam = barrier.dtheta(d, *AVOID), barrier.dlambda(d, *MAINTAIN)
    assert th is not None and lam is not None  # both bands hold some d here
    np.testing.assert_array_equal(_bits(th), _bits(dtheta_dd(d, *AVOID)))
    np.testing.assert_array_equal(_bits(lam), _bits(dlambda_dd(d, *MAINTAIN)))


def test_none_where_the_reference_is_not_called(libm: bool) -> None:
    # CompiledController passes d itself on where no pair is in a band, or some d is NaN
    # (d.min() < R_a is then False, as in the reference's test)
    outside = np.array([1.0, 2.0, 3.0])
    assert barrier.dtheta(outside, *AVOID) is None
    assert barrier.dlambda(outside, *MAINTAIN) is None
    assert barrier.dtheta(np.zeros(0), *AVOID) is None
    with_nan = np.array([0.3, np.nan, 5.0])
    assert barrier.dtheta(with_nan, *AVOID) is None
    assert barrier.dlambda(with_nan, *MAINTAIN) is None


def test_a_one_ulp_difference_is_seen() -> None:
    # Negative control: the bit comparison above fails for a result one ulp off.
    d = _distances(0)
    ref = np.asarray(dtheta_dd(d, *AVOID))
    moved = ref.copy()
    q = int(np.flatnonzero(ref)[0])
    moved[q] = np.nextafter(moved[q], 0.0)
    assert not np.array_equal(_bits(moved), _bits(ref))
