"""The compiled neighbour list stores exactly the reference's pairs, built in the same steps.

Random clouds (uniform, clustered, on a lattice whose spacing is the reach, coincident
centres), boxes of mixed sizes, the fall-backs (non-finite or hugely spread centres), and a
moving fleet whose list both versions rebuild step by step.
"""

from __future__ import annotations

import numpy as np
import pytest

from controllers.geometry import bounding_radius
from controllers.kernels import neighbours as compiled
from controllers.neighbours import NeighbourList, candidate_pairs


def _reference(c: np.ndarray, r: np.ndarray, cutoff: float) -> tuple[np.ndarray, np.ndarray]:
    return candidate_pairs(c, r, cutoff)


def _compiled(c: np.ndarray, r: np.ndarray, cutoff: float
              ) -> tuple[np.ndarray, np.ndarray, bool]:
    return compiled.candidate_pairs(np.asarray(c, complex), np.asarray(r, float), cutoff)


def _cloud(kind: str, n: int, rng: np.random.Generator) -> np.ndarray:
    if kind == "uniform":
        return rng.uniform(-15, 15, n) + 1j * rng.uniform(-15, 15, n)
    if kind == "clusters":
        hubs = rng.uniform(-30, 30, 5) + 1j * rng.uniform(-30, 30, 5)
        return hubs[rng.integers(0, 5, n)] + 0.4 * (rng.standard_normal(n)
                                                    + 1j * rng.standard_normal(n))
    if kind == "lattice":  # centres exactly a reach apart: the cells' edges
        side = int(np.ceil(np.sqrt(n)))
        k = np.arange(n)
        return 1.5 * ((k % side) + 1j * (k // side))
    return np.repeat(rng.uniform(-1, 1, n // 4) + 1j * rng.uniform(-1, 1, n // 4), 4)


@pytest.mark.parametrize("kind", ["uniform", "clusters", "lattice", "coincident"])
@pytest.mark.parametrize("seed", range(3))
def test_the_grid_finds_the_reference_pairs_in_its_order(kind: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 400
    c = _cloud(kind, n, rng)
    r = bounding_radius(rng.uniform(0.1, 0.9, n), rng.uniform(0.05, 0.4, n))
    cutoff = 0.6
    if kind == "lattice":  # equal boxes: every lattice neighbour exactly at the reach
        r, cutoff = np.full(n, 0.3), 0.9
    i, j, held = _compiled(c, r, cutoff)
    ri, rj = _reference(c, r, cutoff)
    assert held and len(ri) > n // 4
    np.testing.assert_array_equal(i, ri)
    np.testing.assert_array_equal(j, rj)
    # The negative control: a smaller cutoff loses pairs, which the comparison sees.
    i2, _, _ = _compiled(c, r, 0.5 * cutoff)
    assert len(i2) < len(ri)


def test_small_empty_and_negative_reach_cases_match() -> None:
    r = np.full(3, 0.2)
    for c, cutoff in ((np.zeros(0, complex), 0.5), (np.array([1j]), 0.5),
                      (np.array([0j, 0.3, 5.0]), 0.5), (np.array([0j, 0.3, 5.0]), -1.0)):
        i, j, held = _compiled(c, r[:len(c)], cutoff)
        ri, rj = _reference(c, r[:len(c)], cutoff)
        assert held
        np.testing.assert_array_equal(i, ri)
        np.testing.assert_array_equal(j, rj)


@pytest.mark.parametrize("bad", [np.nan, np.inf, 1e300])
def test_non_finite_or_hugely_spread_centres_fall_back_to_the_reference(bad: float) -> None:
    c = np.array([0j, 0.3, 5.0, bad], complex)
    r = np.full(4, 0.2)
    assert not _compiled(c, r, 0.5)[2]
    nl = compiled.CompiledNeighbourList(r, 0.5, skin=0.25)
    ref = NeighbourList(r, 0.5, skin=0.25)
    for x, y in zip(nl.superset(c), ref.superset(c), strict=True):
        np.testing.assert_array_equal(x, y)


def test_the_displacement_is_numpys_nan_included() -> None:
    rng = np.random.default_rng(4)
    c0 = rng.standard_normal(50) + 1j * rng.standard_normal(50)
    c = c0 + 1e-3 * (rng.standard_normal(50) + 1j * rng.standard_normal(50))
    assert compiled.max_displacement(c, c0) == np.abs(c - c0).max(initial=0.0)
    assert compiled.max_displacement(c[:0], c0[:0]) == 0.0
    c[17] = np.nan
    assert np.isnan(compiled.max_displacement(c, c0))


def test_a_moving_fleet_gets_the_same_lists_and_builds() -> None:
    rng = np.random.default_rng(8)
    n = 300
    c = rng.uniform(0, 20, n) + 1j * rng.uniform(0, 20, n)
    r = bounding_radius(rng.uniform(0.2, 1.0, n), rng.uniform(0.1, 0.5, n))
    nl, ref = compiled.CompiledNeighbourList(r, 0.6, skin=0.3), NeighbourList(r, 0.6, skin=0.3)
    for _ in range(120):
        c = c + 0.01 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
        for x, y in zip(nl(c), ref(c), strict=True):
            np.testing.assert_array_equal(x, y)
        assert nl.builds == ref.builds
    assert 2 <= ref.builds < 60
