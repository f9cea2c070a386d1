"""Drawn frames: every layer where it belongs, reproducible bits (also across processes),
bad poses survived, and pygame imported lazily and headless."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sim.video.camera import grid_step
from sim.video.colours import BACKGROUND
from sim.video.renderer import Renderer
from sim.video.scene import Frame, Scene


@pytest.mark.parametrize("size", [(1280, 720), (640, 480)])
@pytest.mark.parametrize("camera", ["fit", "follow"])
def test_agent_colour_at_centre_and_background_far_away(size, camera, make_scene, frames):
    scene, beta = make_scene(camera=camera)
    r = Renderer(scene, size)
    # without the contact: its ring (at least CONTACT_MIN_PX) covers agent 0's centre at 640 px
    fs = [replace(f, contacts=None) for f in frames(scene, beta, 20)]
    for f in fs:
        img = r.draw(f)
    last = fs[-1]
    assert img.shape == (size[1], size[0], 3) and img.dtype == np.uint8
    assert img.flags.c_contiguous
    assert all(r.legend.show.values())  # readable sizes keep it (a 320x240 thumbnail drops it)
    for i in range(scene.n):
        x, y = np.round(r.camera.world_to_screen(last.p[i])).astype(int)
        assert 0 <= x < size[0] and 0 <= y < size[1]
        assert tuple(img[y, x]) == tuple(scene.colours[i]), f"agent {i} at ({x}, {y})"
    # grid-cell centres in the right half (clear of HUD, legend, scale bar and minimap)
    # far from every pose the renderer has seen (boxes, avoidance regions, trails) and obstacles
    step = grid_step(r.camera.scale, r.u)
    seen = np.concatenate([f.p for f in fs])
    bound = float(np.max(0.5 * np.hypot(scene.lengths, scene.widths))) + scene.R_a
    checked = 0
    for sx in np.linspace(0.55, 0.95, 9) * size[0]:
        for sy in np.linspace(0.3, 0.7, 5) * size[1]:
            q = r.camera.screen_to_world(np.array([sx, sy]))
            q = complex((np.floor(q.real / step) + 0.5) * step,
                        (np.floor(q.imag / step) + 0.5) * step)
            if np.min(np.abs(seen - q)) < bound + 0.5 or np.any(
                    np.abs(scene.obstacles_c - q) < np.hypot(scene.obstacles_l,
                                                              scene.obstacles_w) / 2 + 0.5):
                continue
            x, y = np.round(r.camera.world_to_screen(q)).astype(int)
            assert tuple(img[y, x]) == BACKGROUND, (x, y)
            checked += 1
    assert checked >= 3


def test_draw_is_deterministic_and_keeps_trails(make_scene, frames):
    scene, beta = make_scene()
    fs = frames(scene, beta, 40, dt=0.075, speed=1.0)
    a, b = Renderer(scene, (640, 480)), Renderer(scene, (640, 480))
    out_a = [a.draw(f) for f in fs]
    out_b = [b.draw(f) for f in fs]
    assert all(np.array_equal(x, y) for x, y in zip(out_a, out_b, strict=True))
    # a fresh renderer that sees only the last frame has no trail: images differ
    c = Renderer(scene, (640, 480))
    assert not np.array_equal(c.draw(fs[-1]), out_a[-1])
    a.close()


# the child imports this folder's conftest for the same frames
_SPARSE_TRAILS = """
import hashlib, sys
sys.path.insert(0, {here!r})
from conftest import sparse_trails
from sim.video.renderer import Renderer
scene, fs = sparse_trails()
r = Renderer(scene, (640, 480))
h = hashlib.sha1()
for f in fs:
    h.update(r.draw(f).tobytes())
print(h.hexdigest())
"""


def test_frames_are_the_same_in_separate_processes(root):
    # pygame-ce 2.5.8 draws an open 2-point aalines with edge pixels that depend on the
    # process's memory layout; the renderer must not use it, so that a video made twice
    # is the same file.
    code = _SPARSE_TRAILS.format(here=str(Path(__file__).parent))
    procs = [subprocess.Popen([sys.executable, "-c", code], cwd=root, stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL, text=True) for _ in range(4)]
    digests = {p.communicate(timeout=120)[0].split()[-1] for p in procs}
    assert all(p.returncode == 0 for p in procs)
    assert len(digests) == 1, digests


def test_no_open_two_point_aalines(monkeypatch, sparse_trails):
    import pygame

    calls = []
    aalines = pygame.draw.aalines

    def spy(surf, colour, closed, points, *a):
        calls.append((bool(closed), len(points)))
        return aalines(surf, colour, closed, points, *a)

    monkeypatch.setattr(pygame.draw, "aalines", spy)
    scene, fs = sparse_trails()
    r = Renderer(scene, (640, 480))
    for f in fs:
        r.draw(f)
    assert calls and (False, 2) not in calls


def test_bgr_frames_are_the_rgb_frames_with_channels_swapped(make_scene, frames):
    # Each order is drawn on its own 24-bit surface; anti-aliasing, alpha panels and text
    # must come out the same in both.
    scene, beta = make_scene(camera="follow")
    fs = frames(scene, beta, 12, dt=0.1, speed=1.0)
    a, b = Renderer(scene, (640, 480)), Renderer(scene, (640, 480))
    for f in fs:
        rgb, bgr = a.draw(f), b.draw(f, order="bgr")
        assert bgr.flags.c_contiguous and bgr.shape == (480, 640, 3)
        assert np.array_equal(rgb, bgr[:, :, ::-1])
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 50  # anti-aliased, not flat


def test_scene_without_obstacles_links_or_sensing_draws(make_scene):
    scene, beta = make_scene(obstacles=False, links=False)
    bare = Scene(**{**scene.__dict__, "sensing": None})
    r = Renderer(bare, (320, 240))
    img = r.draw(Frame(t=0.0, p=beta, phi=np.zeros(3)))
    assert img.shape == (240, 320, 3)


@pytest.mark.parametrize("camera", ["fit", "follow"])
def test_non_finite_or_huge_poses_do_not_crash(camera, make_scene, make_frame):
    scene, beta = make_scene(camera=camera)
    r = Renderer(scene, (320, 240))
    r.draw(make_frame(scene, beta, 0.0))
    for k, bad in enumerate([np.nan, np.inf, 1e300, 1e12]):
        p = beta.astype(complex).copy()
        p[0] = bad
        img = r.draw(Frame(t=0.1 * (k + 1), p=p, phi=np.zeros(3),
                           link_d=np.array([np.nan, 1.0, 1e300]),
                           avoid_active=np.ones(3, bool), contacts=np.array([np.inf + 0j])))
        assert img.shape == (240, 320, 3)
    x, y = np.round(r.camera.world_to_screen(p[1])).astype(int)
    if 0 <= x < 320 and 0 <= y < 240:
        assert tuple(img[y, x]) == tuple(scene.colours[1])


# --- headless / lazy imports -------------------------------------------------------------


def _run(code: str, root: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items()
           if k not in ("SDL_VIDEODRIVER", "SDL_AUDIODRIVER", "DISPLAY", "WAYLAND_DISPLAY")}
    return subprocess.run([sys.executable, "-c", code], cwd=root, env=env,
                          capture_output=True, text=True, timeout=60)


def test_import_does_not_import_pygame_or_matplotlib(root):
    res = _run("import sys, sim, sim.video.frames, sim.video.plots\n"
               "bad = [m for m in ('pygame', 'matplotlib', 'imageio') if m in sys.modules]\n"
               "assert not bad, bad\n", root)
    assert res.returncode == 0, res.stderr


def test_renderer_sets_dummy_drivers_itself(root):
    res = _run("import os, numpy as np\n"
               "from sim.video.renderer import Renderer\n"
               "from sim.video.scene import Scene, Frame\n"
               "s = Scene(name='x', lengths=[1.0], widths=[0.5], colours=[[200, 10, 10]],\n"
               "          obstacles_c=[], obstacles_phi=[], obstacles_l=[], obstacles_w=[],\n"
               "          sensing=None, links=None, r_a=0.1, R_a=0.6, r_m=3, R_m=4,\n"
               "          bounds=(-2, -2, 2, 2))\n"
               "r = Renderer(s, (160, 128))\n"
               "img = r.draw(Frame(t=0, p=[0j], phi=[0.0]))\n"
               "assert os.environ['SDL_VIDEODRIVER'] == 'dummy'\n"
               "assert os.environ['SDL_AUDIODRIVER'] == 'dummy'\n"
               "x, y = np.rint(r.camera.world_to_screen(0j)).astype(int)\n"
               "assert tuple(img[y, x]) == (200, 10, 10)\n", root)
    assert res.returncode == 0, res.stderr


def test_level_of_detail_by_zoom(monkeypatch, make_scene):
    """Boxes under DETAIL_PX on screen: filled only, so sensing arrows, links and outlines add
    no anti-aliased line; a camera close enough for the same boxes draws them (the negative
    control)."""
    import pygame

    from sim.video.layers import DETAIL_PX

    calls: list[str] = []
    for name in ("aalines", "aaline"):
        real = getattr(pygame.draw, name)

        def spy(*a, _real=real, _name=name, **k):
            calls.append(_name)
            return _real(*a, **k)

        monkeypatch.setattr(pygame.draw, name, spy)
    scene, beta = make_scene(n=5, obstacles=False)
    frame = Frame(t=0.0, p=beta, phi=np.zeros(5))
    bare = {**scene.__dict__, "sensing": None, "links": None}

    def lines(bounds: tuple[float, float, float, float] | None, detail: bool) -> int:
        fields = {**(scene.__dict__ if detail else bare)}
        if bounds is not None:
            fields["bounds"] = bounds
        r = Renderer(Scene(**fields), (640, 480))
        calls.clear()  # the lines of one frame (the legend's panels are drawn beforehand)
        r.draw(frame)
        assert (0.7 * r.camera.scale >= DETAIL_PX) == (bounds is None)
        return len(calls)

    far = (-3000.0, -3000.0, 3000.0, 3000.0)
    # far: the graphs add no line, not even to the legend (it lists only what is drawn)
    assert lines(far, True) == lines(far, False)
    # near: 20 sensing arrows and 10 links
    assert lines(None, True) - lines(None, False) >= 30


def test_a_swarm_is_coloured_by_distance_to_its_place_and_its_legend_lists_what_is_drawn(
        make_scene):
    """Below DETAIL_PX each box is filled with the colour of its distance to the fitted
    formation (log scale up to the scene's deviation_scale); the legend then lists that scale
    and none of the marks the swarm view leaves out. Negative controls: without a deviation
    in the frame, or close enough for the details, boxes keep their own colours."""
    from sim.video.colours import deviation_colours
    from sim.video.overlays import _legend_items

    scene, beta = make_scene(n=5, obstacles=False)
    swarm = Scene(**{**scene.__dict__, "bounds": (-80.0, -60.0, 85.0, 60.0),
                     "deviation_scale": 1.0})
    d = np.array([0.001, 1.0, 5.0, 0.1, np.nan])
    expected = deviation_colours(d, 1.0)
    assert tuple(expected[0]) == (253, 231, 37) and tuple(expected[1]) == (68, 1, 84)
    assert tuple(expected[2]) == tuple(expected[4]) == (68, 1, 84)  # beyond, and unknown

    def centres(sc: Scene, deviation: np.ndarray | None) -> list[tuple[int, ...]]:
        r = Renderer(sc, (640, 480))
        img = r.draw(Frame(t=0.0, p=beta, phi=np.zeros(5), deviation=deviation))
        xy = np.round(r.camera.world_to_screen(beta)).astype(int)
        return [tuple(img[y, x]) for x, y in xy]

    assert centres(swarm, d) == [tuple(c) for c in expected]
    own = [tuple(c) for c in scene.colours]
    assert centres(swarm, None) == own
    assert centres(Scene(**{**scene.__dict__, "deviation_scale": 1.0}), d) == own

    kinds = [k for k, _ in _legend_items(swarm, detailed=False)]
    assert kinds == ["deviation", "avoid", "contact"]
    assert _legend_items(swarm, detailed=False)[0][1].endswith("by 1 cm to 1 m (log)")
    assert {"trail", "arrow", "link_ok"} <= {k for k, _ in _legend_items(swarm, detailed=True)}
    assert _legend_items(scene, detailed=False)[0][0] == "box"  # no heading mark


def test_the_frame_shows_the_legend_of_its_level_of_detail(make_scene):
    """Near, the detailed panel is blitted; far (boxes under DETAIL_PX), the other one."""
    import pygame

    scene, beta = make_scene(n=5)
    frame = Frame(t=0.0, p=beta, phi=np.zeros(5))
    for bounds, shown in ((None, (250, 0, 0)), ((-3000.0, -3000.0, 3000.0, 3000.0), (0, 0, 250))):
        fields = {**scene.__dict__} if bounds is None else {**scene.__dict__, "bounds": bounds}
        r = Renderer(Scene(**fields), (640, 480))
        assert all(r.legend.show.values())
        for detailed, colour in ((True, (250, 0, 0)), (False, (0, 0, 250))):
            mark = pygame.Surface((12, 12))
            mark.fill(colour)
            r.legend.surfaces[detailed] = mark
        img = r.draw(frame)
        x0, y0, _, _ = r.layout.placed["legend"]
        assert tuple(img[y0 + 6, x0 + 6]) == shown


def test_layers_run_with_the_cyclic_gc_paused(make_scene):
    """Every layer runs with the cyclic collector off, and draw leaves it as it found it
    (also when a layer raises)."""
    import gc

    scene, beta = make_scene()
    r = Renderer(scene, (320, 240))
    seen: list[bool] = []
    r.overlays.append(lambda v: seen.append(gc.isenabled()))
    frame = Frame(t=0.0, p=beta, phi=np.zeros(beta.size))
    assert gc.isenabled()
    r.draw(frame)
    assert seen == [False] and gc.isenabled()
    gc.disable()
    try:
        r.draw(frame)
        assert not gc.isenabled()  # off before: still off
    finally:
        gc.enable()

    def fail(v):
        raise RuntimeError("layer")

    r.overlays.append(fail)
    with pytest.raises(RuntimeError, match="layer"):
        r.draw(frame)
    assert gc.isenabled()


def test_the_predicted_formation_is_drawn_faintly_in_the_first_seconds(make_scene):
    """Scene.target's outlines show at t = 0, fainter later, gone after target_seconds;
    a scene without a target draws nothing there."""
    scene, beta = make_scene(obstacles=False, links=False)
    target = beta + 4.0 + 2.0j  # clear of the boxes
    with_target = Scene(**{**scene.__dict__, "target": target, "camera": "fit"})
    r = Renderer(with_target, (640, 480))
    plain = Renderer(scene, (640, 480))

    def ink(renderer: Renderer, t: float) -> int:
        img = renderer.draw(Frame(t=t, p=beta, phi=np.zeros(beta.size))).astype(int)
        # the box around the targets' boxes (world y up: its top is the larger y)
        lo = complex(target.real.min() - 1, target.imag.min() - 1)
        hi = complex(target.real.max() + 1, target.imag.max() + 1)
        x0, y1 = np.clip(renderer.camera.world_to_screen(lo).astype(int), 0, None)
        x1, y0 = np.clip(renderer.camera.world_to_screen(hi).astype(int), 0, None)
        patch = img[y0:y1, x0:x1]
        return int(np.abs(patch - np.array(BACKGROUND)).sum(axis=2).clip(0, 60).sum())

    grid_only = ink(plain, 0.0)
    early, late = ink(r, 0.0), ink(r, 3.0)
    assert early > late > grid_only
    r.reset()
    assert ink(r, with_target.target_seconds + 0.1) == grid_only
    with pytest.raises(ValueError, match=r"Scene\.target"):
        Scene(**{**scene.__dict__, "target": target[:2]})
