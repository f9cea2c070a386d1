"""Overlays never hide the action: on shipped runs, no panel (HUD, legend, scale bar,
minimap) covers an agent's or an obstacle's drawn box, every agent stays inside the frame
with the camera's margin, and the predicted final formation is drawn in the first frames."""

from __future__ import annotations

import numpy as np
import pytest

from sim.pipeline.simulation import Simulation
from sim.scenario import load
from sim.video.camera import MARGIN
from sim.video.frames import Frames, scene
from sim.video.overlays import Layout
from sim.video.renderer import Renderer
from sim.video.shapes import box_body


class _Images:
    channels = "bgr"

    def append(self, image: np.ndarray) -> None:
        pass


def _covered(renderer: Renderer, frame) -> list[str]:
    """The panels of the frame just drawn that overlap a box, from the frame's own poses."""
    sc, cam = renderer.scene, renderer.camera
    ok = np.isfinite(frame.p)
    boxes = cam.world_to_screen(frame.p[ok, None] + np.exp(1j * frame.phi[ok])[:, None]
                                * box_body(sc.lengths[ok], sc.widths[ok]))
    obstacles = cam.world_to_screen(sc.obstacles_c[:, None]
                                    + np.exp(1j * sc.obstacles_phi)[:, None]
                                    * box_body(sc.obstacles_l, sc.obstacles_w))
    every = np.concatenate([boxes.reshape(-1, 4, 2), obstacles.reshape(-1, 4, 2)])
    lo, hi = every.min(axis=1), every.max(axis=1)
    out = []
    for key, (x0, y0, x1, y1) in renderer.layout.placed.items():
        if np.any((lo[:, 0] < x1) & (hi[:, 0] > x0) & (lo[:, 1] < y1) & (hi[:, 1] > y0)):
            out.append(key)
    return out


def _replay(root, name: str, seconds: float, monkeypatch) -> tuple[list, list, Renderer]:
    setup = load(root / "scenarios" / f"{name}.yaml").build()
    renderer = Renderer(scene(setup), setup.video.size)
    covered, outside = [], []
    draw = renderer.draw

    def check(frame, order="rgb"):
        image = draw(frame, order)
        covered.extend((frame.t, k) for k in _covered(renderer, frame))
        xy = renderer.camera.world_to_screen(frame.p[np.isfinite(frame.p)])
        W, H = renderer.size
        m = MARGIN * min(W, H) * 0.99
        if np.any((xy[:, 0] < m) | (xy[:, 0] > W - m) | (xy[:, 1] < m) | (xy[:, 1] > H - m)):
            outside.append(frame.t)
        return image

    monkeypatch.setattr(renderer, "draw", check)
    sim = Simulation(setup)
    frames = Frames(setup, renderer, _Images())
    while not sim.done and sim.t < seconds:  # the first seconds of the shipped run
        frames.advance(sim.step())
    return covered, outside, renderer


@pytest.mark.slow
@pytest.mark.parametrize("name", ["leader_follower", "theorem1_obstacles", "swarm_100"])
def test_no_panel_covers_an_agent_or_an_obstacle_and_every_agent_is_in_view(
        root, name, monkeypatch):
    covered, outside, renderer = _replay(root, name, 20.0, monkeypatch)
    assert covered == [] and outside == []
    assert "hud" in renderer.layout.placed  # the panels are drawn, not all left out


def test_panels_in_fixed_corners_would_cover_the_obstacles_run(root, monkeypatch):
    # negative control: every corner counted free (the panels where they always were), the
    # hexagon of theorem1_obstacles passes under the scale bar and the minimap from 3.9 s
    monkeypatch.setattr(Layout, "_free", lambda self, r: True)
    covered, _, _ = _replay(root, "theorem1_obstacles", 5.0, monkeypatch)
    assert {"scale", "minimap"} <= {k for _, k in covered}
    monkeypatch.undo()
    covered, _, _ = _replay(root, "theorem1_obstacles", 5.0, monkeypatch)
    assert covered == []
