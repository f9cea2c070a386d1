"""The camera: world <-> screen, fit and follow, and its state across frames."""

from __future__ import annotations

import numpy as np
import pytest

from sim.video.renderer import Renderer
from sim.video.scene import Scene


@pytest.mark.parametrize("camera", ["fit", "follow", "auto"])
def test_time_going_backwards_resets_state(camera, make_scene, frames):
    scene, beta = make_scene(camera=camera)
    fs = frames(scene, beta, 10, dt=0.2, speed=2.0)
    r = Renderer(scene, (320, 240))
    for f in fs:
        r.draw(f)
    again = r.draw(fs[0])
    assert np.array_equal(again, Renderer(scene, (320, 240)).draw(fs[0]))


def test_world_screen_roundtrip_and_y_up(make_scene):
    scene, _ = make_scene()
    r = Renderer(scene, (640, 480))
    z = np.array([0.0, 1 + 2j, -3.5 + 0.25j])
    assert np.allclose(r.camera.screen_to_world(r.camera.world_to_screen(z)), z)
    a, b = r.camera.world_to_screen(np.array([0.0, 1j]))
    assert b[1] < a[1] and np.isclose(a[0], b[0])  # world +y is screen up
    # fit: the whole bounds box is on screen
    x0, y0, x1, y1 = scene.bounds
    corners = r.camera.world_to_screen(np.array([x0 + 1j * y0, x1 + 1j * y1]))
    assert np.all(corners >= 0) and np.all(corners[:, 0] <= 640) and np.all(corners[:, 1] <= 480)


def test_auto_camera_follows_when_bounds_dwarf_the_formation(make_scene, make_frame):
    scene, beta = make_scene(camera="auto")
    r = Renderer(scene, (640, 480))
    r.draw(make_frame(scene, beta, 0.0))
    assert r.camera.mode == "fit"
    big = Scene(**{**scene.__dict__, "bounds": (-5.0, -50.0, 300.0, 50.0)})
    r2 = Renderer(big, (640, 480))
    r2.draw(make_frame(big, beta, 0.0))
    assert r2.camera.mode == "follow"


def _inside(cam, p, rb) -> bool:
    """Every agent's bounding disc MARGIN of the view's shorter side inside the view."""
    from sim.video.camera import MARGIN

    x, y, w, h = cam.view
    m = MARGIN * min(w, h) * 0.99
    lo = cam.world_to_screen(p - rb + 1j * rb)
    hi = cam.world_to_screen(p + rb - 1j * rb)
    return bool(np.all((lo[:, 0] >= x + m) & (hi[:, 0] <= x + w - m) & (lo[:, 1] >= y + m)
                       & (hi[:, 1] <= y + h - m)))


@pytest.mark.parametrize("camera", ["fit", "follow"])
def test_every_agent_stays_in_view_with_the_margin(camera, make_scene, make_frame, monkeypatch):
    """Agents pushed out of the bounds (fit) or racing ahead of the smoothed follow stay
    MARGIN inside the view; the same frames without the correction leave one outside."""
    from sim.video.camera import Camera

    scene, beta = make_scene(camera=camera)
    rb = 0.5 * np.hypot(scene.lengths, scene.widths)
    fs = [make_frame(scene, beta, 0.1 * k, speed=6.0 + 1.0j) for k in range(40)]

    def run() -> list[bool]:
        r = Renderer(scene, (640, 480))
        out = []
        for f in fs:
            r.draw(f)
            out.append(_inside(r.camera, f.p, rb))
        return out

    assert all(run())
    monkeypatch.setattr(Camera, "_keep_in_view", lambda self, p: None)
    assert not all(run())  # negative control


def test_auto_camera_follows_a_fleet_that_travels(make_scene, make_frame):
    """A compact fleet whose bounds are mostly its path (a convoy down a 30 m aisle: its
    diameter 40 % of the bounds' geometric-mean side, which alone would fit, its boxes'
    bounding box 5 % of their area) is followed; the same fleet in bounds it fills is
    fitted."""
    scene, beta = make_scene(camera="auto", n=2)  # two boxes 3 m apart along x
    long = Scene(**{**scene.__dict__, "bounds": (-2.0, -2.0, 28.0, 2.0)})
    r = Renderer(long, (640, 480))
    r.draw(make_frame(long, beta, 0.0))
    assert r.camera.mode == "follow"
    tight = Scene(**{**scene.__dict__, "bounds": (-2.0, -2.0, 6.0, 2.0)})
    r2 = Renderer(tight, (640, 480))
    r2.draw(make_frame(tight, beta, 0.0))
    assert r2.camera.mode == "fit"
