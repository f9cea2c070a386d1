"""Tests of controllers.misalignment: the predicted limit against direct eigenvalues."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.formation import FormationLaw
from controllers.misalignment import misalignment_growth, misalignment_limit


def ring_law(n: int = 7, seed: int = 3) -> FormationLaw:
    rng = np.random.default_rng(seed)
    beta = np.exp(2j * np.pi * np.arange(n) / n) * (1 + 0.2 * rng.standard_normal(n))
    sensing = [(i, (i + o) % n) for i in range(n) for o in (1, 2)]
    return FormationLaw.build(beta, sensing)


def direct_growth(law: FormationLaw, theta: np.ndarray | float) -> float:
    """Rightmost eigenvalue of the 3n x 3n loop [p, v, p~] with the rotated sensing,
    without the two at 0 (the free modes)."""
    n, L = law.n, np.asarray(law.L_s)
    E = np.diag(np.exp(-1j * np.broadcast_to(theta, (n,))))
    Z, eye = np.zeros((n, n)), np.eye(n)
    A = np.block([[Z, eye, Z], [Z, -eye, -L.conj().T], [E @ L, Z, -law.alpha * eye]])
    ev = np.linalg.eigvals(A)
    return float(ev[np.argsort(np.abs(ev))[2:]].real.max())


def test_growth_matches_the_full_loop():
    law = ring_law()
    rng = np.random.default_rng(1)
    for theta in (0.0, 0.2, -0.4, rng.normal(0, 0.3, law.n), rng.normal(0, 1.0, law.n)):
        assert misalignment_growth(law, theta) == pytest.approx(direct_growth(law, theta),
                                                                abs=1e-9)


def test_aligned_law_is_stable_and_the_common_limit_brackets_the_change_of_sign():
    law = ring_law()
    assert misalignment_growth(law, 0.0) < 0
    for sign in (1.0, -1.0):
        s = misalignment_limit(law, sign)
        assert 0 < s < math.pi
        assert direct_growth(law, 0.999 * s * sign) < 0 < direct_growth(law, 1.001 * s * sign)


def test_random_offsets_limit_brackets_the_change_of_sign():
    law = ring_law()
    xi = np.random.default_rng(5).standard_normal(law.n)
    s = misalignment_limit(law, xi)
    assert 0 < s < math.inf
    assert direct_growth(law, 0.999 * s * xi) < 0 < direct_growth(law, 1.001 * s * xi)
    # the common-bias fast path and the general one agree on a common pattern
    slightly = np.ones(law.n)
    slightly[0] = 1 + 1e-12
    assert misalignment_limit(law, slightly) == pytest.approx(misalignment_limit(law, 1.0),
                                                              rel=1e-9)


def test_a_larger_alpha_tolerates_a_larger_common_bias():
    law = ring_law()
    bigger = FormationLaw.build(law.beta, law.sensing, alpha=3 * law.alpha_bound)
    assert misalignment_limit(bigger) > misalignment_limit(law)


def test_bad_offsets_are_refused():
    law = ring_law()
    with pytest.raises(ValueError, match="theta"):
        misalignment_growth(law, math.nan)
    with pytest.raises(ValueError, match="direction"):
        misalignment_limit(law, 0.0)
