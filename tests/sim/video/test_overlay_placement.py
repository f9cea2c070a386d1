"""Panels never hide the action: on the first seconds of shipped runs, no panel (HUD,
legend, scale bar, minimap) covers the drawn part of an agent's or an obstacle's box, every
agent stays inside the view with the camera's margin, and the predicted final formation is
drawn in the first frames; a panel forced over the fleet is caught."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sim.pipeline.simulation import Simulation
from sim.scenario import load
from sim.video.camera import MARGIN
from sim.video.frames import Frames, scene
from sim.video.overlays import Layout
from sim.video.renderer import Renderer
from sim.video.scene import Frame
from sim.video.shapes import box_body


def _covered(renderer: Renderer, frame: Frame) -> list[str]:
    """The panels of the frame just drawn whose rectangle overlaps the part of an agent's or
    obstacle's box inside the view, the boxes worked out from the frame's own poses."""
    sc, cam = renderer.scene, renderer.camera
    ok = np.isfinite(frame.p)
    boxes = cam.world_to_screen(frame.p[ok, None] + np.exp(1j * frame.phi[ok])[:, None]
                                * box_body(sc.lengths[ok], sc.widths[ok]))
    obstacles = cam.world_to_screen(sc.obstacles_c[:, None]
                                    + np.exp(1j * sc.obstacles_phi)[:, None]
                                    * box_body(sc.obstacles_l, sc.obstacles_w))
    every = np.concatenate([boxes.reshape(-1, 4, 2), obstacles.reshape(-1, 4, 2)])
    x, y, w, h = cam.view
    lo = np.maximum(every.min(axis=1), [x, y])
    hi = np.minimum(every.max(axis=1), [x + w, y + h])
    drawn = np.all(hi > lo, axis=1)
    lo, hi = lo[drawn], hi[drawn]
    return [key for key, (x0, y0, x1, y1) in renderer.layout.placed.items()
            if np.any((lo[:, 0] < x1) & (hi[:, 0] > x0) & (lo[:, 1] < y1) & (hi[:, 1] > y0))]


def _replay(path: Path, seconds: float) -> tuple[list, list, Renderer, int]:
    """Run the scenario for ``seconds`` with its video drawn; the (t, panel) of every panel
    over a box, the times an agent was within the margin of the view's edge, the renderer,
    and the number of frames the predicted formation was drawn in."""
    setup = load(path).build()
    renderer = Renderer(scene(setup, target=True), tuple(int(v) for v in setup.video.size))
    covered: list[tuple[float, str]] = []
    outside: list[float] = []
    target = [0]
    draw = renderer.draw

    def check(frame: Frame, order: str = "rgb") -> np.ndarray:
        image = draw(frame, order)
        covered.extend((frame.t, k) for k in _covered(renderer, frame))
        cam = renderer.camera
        z = frame.p[np.isfinite(frame.p)]
        rb = 0.5 * np.hypot(renderer.scene.lengths, renderer.scene.widths)[np.isfinite(frame.p)]
        lo, hi = cam.world_to_screen(z - rb + 1j * rb), cam.world_to_screen(z + rb - 1j * rb)
        x, y, w, h = cam.view
        m = MARGIN * min(w, h) * 0.99
        if np.any((lo[:, 0] < x + m) | (hi[:, 0] > x + w - m) | (lo[:, 1] < y + m)
                  | (hi[:, 1] > y + h - m)):
            outside.append(frame.t)
        if renderer.scene.target.size and frame.t < renderer.scene.target_seconds:
            target[0] += 1
        return image

    sim = Simulation(setup)
    frames = Frames(setup)
    while not sim.done and sim.t < seconds:
        frames.advance(sim.step(), sim.recorder)
    for frame in frames.frames:
        check(frame)
    return covered, outside, renderer, target[0]


@pytest.mark.parametrize("name", ["leader_follower", "theorem1_obstacles",
                                  "robotarium_arena", "theorem1_swap_unicycle"])
def test_no_panel_covers_an_agent_or_an_obstacle_and_every_agent_is_in_view(root, name):
    covered, outside, renderer, target = _replay(root / "scenarios" / f"{name}.yaml", 3.0)
    assert covered == [] and outside == []
    assert {"hud", "scale"} <= set(renderer.layout.placed)  # drawn, not left out
    assert target > 0  # the predicted formation is drawn in the first frames


def test_a_panel_forced_over_the_fleet_is_caught(root, monkeypatch):
    # negative control: the legend placed in the middle of the view, where the hexagon of
    # theorem1_obstacles starts
    take = Layout._take

    def over_the_world(self: Layout, key: str, y: int, size: tuple[int, int]):
        if key != "legend":
            return take(self, key, y, size)
        x0, y0, w, h = self.world
        r = (x0 + w // 2 - size[0] // 2, y0 + h // 2 - size[1] // 2)
        self.placed[key] = (*r, r[0] + size[0], r[1] + size[1])
        return r

    monkeypatch.setattr(Layout, "_take", over_the_world)
    covered, _, _, _ = _replay(root / "scenarios" / "theorem1_obstacles.yaml", 0.5)
    assert {k for _, k in covered} == {"legend"}
