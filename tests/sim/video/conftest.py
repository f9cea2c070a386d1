"""Scenes and frames the video tests draw: a few boxes moving together, sensing each other.

The builders are plain functions (a child process imports this file to draw the same
frames) and fixtures of the same names hand them to the tests.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from sim.video.colours import agent_colours
from sim.video.scene import Frame, Scene


def make_scene(camera: str = "fit", n: int = 3, obstacles: bool = True, links: bool = True,
               name: str = "test scene") -> tuple[Scene, np.ndarray]:
    """A scene of n <= 5 boxes where every agent senses every other, and its formation."""
    beta = np.array([0.0, 3.0, 1.5 + 2.5j, -2.0 + 2.0j, 4.0 + 3.0j])[:n]
    sensing = np.array([(i, j) for i in range(n) for j in range(n) if i != j], np.int64)
    m = 1 if obstacles else 0
    return Scene(
        name=name, lengths=np.full(n, 1.2), widths=np.full(n, 0.7),
        colours=agent_colours(n),
        obstacles_c=np.array([6.0 + 1.0j])[:m], obstacles_phi=np.array([0.4])[:m],
        obstacles_l=np.array([1.5])[:m], obstacles_w=np.array([1.0])[:m],
        sensing=sensing, links=sensing[sensing[:, 0] < sensing[:, 1]] if links else None,
        r_a=0.1, R_a=0.6, r_m=3.0, R_m=4.0, bounds=(-4.0, -3.0, 10.0, 6.0), camera=camera,
    ), beta


def make_frame(scene: Scene, beta: np.ndarray, t: float, contacts: Any = None,
               speed: complex = 0.3) -> Frame:
    """The formation translated by speed * t, turned by 0.2 t, every avoidance term on."""
    p = beta + speed * t
    li = scene.links
    d = np.abs(p[li[:, 0]] - p[li[:, 1]]) - 1.0 if li.size else None
    return Frame(t=t, p=p, phi=np.full(beta.size, 0.2 * t), link_d=d,
                 avoid_active=np.ones(beta.size, bool), contacts=contacts,
                 hud={"formation error": "0.012", "contacts": "0"})


def frames(scene: Scene, beta: np.ndarray, k: int, dt: float = 1 / 30,
           speed: complex = 0.3) -> list[Frame]:
    """k frames dt apart, with one contact halfway."""
    return [make_frame(scene, beta, i * dt, contacts=np.array([beta[0] + 0.6])
                       if i == k // 2 else None, speed=speed) for i in range(k)]


def sparse_trails() -> tuple[Scene, list[Frame]]:
    """A scene and 24 frames 0.75 s apart: 2 points per trail bucket, steep trails."""
    scene, beta = make_scene(n=5)
    return scene, frames(scene, beta, 24, dt=0.75, speed=0.4 + 1.5j)


@pytest.fixture(name="make_scene")
def _make_scene() -> Callable[..., tuple[Scene, np.ndarray]]:
    return make_scene


@pytest.fixture(name="make_frame")
def _make_frame() -> Callable[..., Frame]:
    return make_frame


@pytest.fixture(name="frames")
def _frames() -> Callable[..., list[Frame]]:
    return frames


@pytest.fixture(name="sparse_trails")
def _sparse_trails() -> Callable[[], tuple[Scene, list[Frame]]]:
    return sparse_trails
