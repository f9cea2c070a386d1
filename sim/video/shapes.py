"""Outlines of what is drawn, as complex polygons: boxes, avoidance regions, obstacles."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from sim.video.scene import Scene

__all__ = ["Shapes", "box_body", "rounded_box"]


def rounded_box(length: float, w: float, r: float, per_corner: int = 6) -> np.ndarray:
    """Body-frame outline (complex, CCW) of the box (length, w) grown by a disc of radius r.

    This is the boundary of {q : d(q, box) <= r}, the avoidance region for r = R_a.
    """
    h = length / 2
    corners = [(h, w / 2, 0.0), (-h, w / 2, 0.5 * np.pi),
               (-h, -w / 2, np.pi), (h, -w / 2, 1.5 * np.pi)]
    a = np.linspace(0.0, 0.5 * np.pi, per_corner)
    return np.concatenate([complex(x, y) + r * np.exp(1j * (a0 + a)) for x, y, a0 in corners])


def box_body(length: ArrayLike, w: ArrayLike) -> np.ndarray:
    """(..., 4) complex CCW body-frame vertices of boxes (length, w)."""
    ln, wd = np.asarray(length, float)[..., None], np.asarray(w, float)[..., None]
    return np.array([0.5, -0.5, -0.5, 0.5]) * ln + 1j * (np.array([0.5, 0.5, -0.5, -0.5]) * wd)


@dataclass(frozen=True, eq=False)
class Shapes:
    """A scene's outlines, worked out once: agents' boxes and avoidance regions in their
    body frames, obstacles in the world."""

    box: np.ndarray  # (n, 4) complex, body frame
    avoid: list[np.ndarray]  # per agent: the region d <= R_a, body frame
    obstacles: np.ndarray  # (m, 4) complex, world

    @classmethod
    def of(cls, scene: Scene) -> Shapes:
        """The outlines of ``scene``."""
        return cls(
            box=box_body(scene.lengths, scene.widths),
            avoid=[rounded_box(lv, wv, scene.R_a)
                   for lv, wv in zip(scene.lengths, scene.widths, strict=True)],
            obstacles=(scene.obstacles_c[:, None]
                       + np.exp(1j * scene.obstacles_phi)[:, None]
                       * box_body(scene.obstacles_l, scene.obstacles_w)),
        )
