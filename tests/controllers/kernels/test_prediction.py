"""The prediction's compiled scale tests answer as the numpy reference's: every test, and so
every bisection, ends at the same scale bit for bit."""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pytest

from controllers.kernels.prediction import COMPILED
from controllers.prediction import NUMPY, pairs_within
from sim.diagnose.prediction import predict
from sim.scenario import load

SCENARIOS = sorted((Path(__file__).resolve().parents[3] / "scenarios").glob("*.yaml"))


def _boxes(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    side = np.sqrt(n)
    p = side * (rng.random(n) + 1j * rng.random(n))
    return (p, rng.uniform(-np.pi, np.pi, n), rng.uniform(0.2, 1.0, n),
            rng.uniform(0.1, 0.5, n))


@pytest.mark.parametrize("n", [2, 7, 40])
@pytest.mark.parametrize("seed", range(3))
def test_the_tests_answer_as_numpy_at_every_distance_they_meet(n: int, seed: int) -> None:
    # At bounds equal to the pairs' own distances, "<" and ">=" decide: the compiled test
    # must see the very bits of each distance.
    p, phi, lengths, widths = _boxes(n, seed)
    links = np.array([(a, b) for a in range(n) for b in range(a + 1, min(a + 3, n))])
    _, _, sd = pairs_within(p, phi, lengths, widths, np.inf)
    bounds = [*sd[:20], *np.nextafter(sd[:20], np.inf), *np.nextafter(sd[:20], -np.inf),
              0.0, 0.3, 1e9]
    for bound in bounds:
        args = (p, phi, lengths, widths)
        assert COMPILED.closer(*args, bound) == NUMPY.closer(*args, bound), bound
        assert (COMPILED.beyond(*args, links, bound)
                == NUMPY.beyond(*args, links, bound)), bound
    # both answers occur: the bounds straddle the distances (the negative control)
    least = float(sd.min())
    assert not COMPILED.closer(p, phi, lengths, widths, least)
    assert COMPILED.closer(p, phi, lengths, widths, float(np.nextafter(least, np.inf)))


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_a_scenarios_prediction_is_the_references_bit_for_bit(path: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup = load(path).build()
    fast, ref = predict(setup, COMPILED), predict(setup, NUMPY)
    for field in dataclasses.fields(ref):
        a, b = getattr(fast, field.name), getattr(ref, field.name)
        if isinstance(b, np.ndarray):
            assert a.tobytes() == b.tobytes(), field.name
        else:
            assert a == b or (a != a and b != b), field.name
