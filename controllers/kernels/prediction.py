"""The prediction's bisection tests, compiled (:class:`controllers.prediction.Separation`).

:func:`~controllers.prediction.scale_needed` and :func:`~controllers.prediction.scale_limit`
test some fifty scales of a formation, each with the numpy signed distances of its close
pairs or its links: at a handful of boxes the calls' Python costs more than the arithmetic.
Here each test is one compiled loop over the same pairs (the reference's own candidates,
found by :func:`controllers.neighbours.candidate_pairs`) with the same signed distances
(:func:`controllers.kernels.distance.signed_distance_rows`, the same bits), so every test
answers as the reference's does, and the bisections end at the same scales.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable
from numpy.typing import ArrayLike

from controllers.geometry import bounding_radius
from controllers.kernels.cache import cached_njit
from controllers.kernels.distance import signed_distance_rows
from controllers.neighbours import candidate_pairs
from controllers.prediction import Separation

__all__ = ["COMPILED"]


def _closer(p: ArrayLike, phi: ArrayLike, lengths: ArrayLike, widths: ArrayLike,
            bound: float) -> bool:
    p = np.asarray(p, np.complex128).ravel()
    i, j = candidate_pairs(p, bounding_radius(lengths, widths), bound)
    return bool(_any_pair_below(p, *_floats(phi, lengths, widths), i, j, float(bound)))


def _beyond(p: ArrayLike, phi: ArrayLike, lengths: ArrayLike, widths: ArrayLike,
            links: ArrayLike, bound: float) -> bool:
    links = np.ascontiguousarray(np.asarray(links, np.int64).reshape(-1, 2))
    return bool(_any_link_at(np.asarray(p, np.complex128).ravel(),
                             *_floats(phi, lengths, widths), links, float(bound)))


def _floats(*xs: ArrayLike) -> list[np.ndarray]:
    return [np.ascontiguousarray(np.asarray(x, float).ravel()) for x in xs]


@register_jitable
def _boxes(p: np.ndarray, phi: np.ndarray, lengths: np.ndarray, widths: np.ndarray
           ) -> np.ndarray:
    """:func:`controllers.geometry.box_table` of ``p``, ``np.exp(1j phi)``, the sizes."""
    boxes = np.empty((len(p), 6))
    for a in range(len(p)):
        e = np.exp(1j * phi[a])  # numpy's: cos and sin of the angle (law.near)
        boxes[a, 0], boxes[a, 1], boxes[a, 2], boxes[a, 3] = p[a].real, p[a].imag, e.real, e.imag
        boxes[a, 4], boxes[a, 5] = lengths[a], widths[a]
    return boxes


@cached_njit
def _any_pair_below(p: np.ndarray, phi: np.ndarray, lengths: np.ndarray, widths: np.ndarray,
                    i: np.ndarray, j: np.ndarray, bound: float) -> bool:
    """Whether a pair ``(i[q], j[q])`` is at a signed distance below ``bound``."""
    boxes = _boxes(p, phi, lengths, widths)
    for q in range(len(i)):
        if signed_distance_rows(boxes, i[q], j[q])[0] < bound:
            return True
    return False


@cached_njit
def _any_link_at(p: np.ndarray, phi: np.ndarray, lengths: np.ndarray, widths: np.ndarray,
                 links: np.ndarray, bound: float) -> bool:
    """Whether a link is at a signed distance of ``bound`` or more."""
    boxes = _boxes(p, phi, lengths, widths)
    for q in range(len(links)):
        if signed_distance_rows(boxes, links[q, 0], links[q, 1])[0] >= bound:
            return True
    return False


#: The bisections' tests on the compiled signed distances.
COMPILED = Separation(_closer, _beyond)
