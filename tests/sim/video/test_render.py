"""sim.render (pygame-ce headless, MP4 through imageio) and sim.plots (issue 4)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sim.render import (
    BACKGROUND,
    Frame,
    Renderer,
    Scene,
    VideoWriter,
    agent_colours,
    link_colour,
    rounded_box,
)

ROOT = Path(__file__).resolve().parents[3]


def make_scene(camera="fit", n=3, obstacles=True, links=True, name="test scene"):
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


def make_frame(scene, beta, t, contacts=None, speed=0.3):
    p = beta + speed * t
    li = scene.links
    d = np.abs(p[li[:, 0]] - p[li[:, 1]]) - 1.0 if li.size else None
    return Frame(t=t, p=p, phi=np.full(beta.size, 0.2 * t), link_d=d,
                 avoid_active=np.ones(beta.size, bool), contacts=contacts,
                 hud={"formation error": "0.012", "contacts": "0"})


def frames(scene, beta, k, dt=1 / 30, speed=0.3):
    return [make_frame(scene, beta, i * dt, contacts=np.array([beta[0] + 0.6])
                       if i == k // 2 else None, speed=speed) for i in range(k)]


# --- video -------------------------------------------------------------------------------


def test_mp4_decodes_with_frame_count_and_size(tmp_path):
    import imageio.v2 as imageio

    scene, beta = make_scene()
    r = Renderer(scene, (320, 240))
    out = tmp_path / "v" / "run.mp4"
    with VideoWriter(out, fps=30, size=(320, 240)) as vw:
        for f in frames(scene, beta, 17):
            vw.append(r.draw(f))
    assert vw.frames == 17
    rd = imageio.get_reader(out)
    try:
        assert rd.count_frames() == 17
        assert tuple(rd.get_meta_data()["size"]) == (320, 240)
        assert rd.get_data(0).shape == (240, 320, 3)
    finally:
        rd.close()
    assert sorted(os.listdir(out.parent)) == ["run.mp4"]  # no temporary left behind


@pytest.mark.parametrize("exc", [RuntimeError, KeyboardInterrupt])
def test_exception_inside_with_leaves_no_mp4(tmp_path, exc):
    scene, beta = make_scene()
    r = Renderer(scene, (320, 240))
    out = tmp_path / "run.mp4"
    with pytest.raises(exc), VideoWriter(out, fps=30, size=(320, 240)) as vw:
        for i, f in enumerate(frames(scene, beta, 10)):
            vw.append(r.draw(f))
            if i == 5:
                raise exc("interrupted mid-run")
    assert not out.exists()
    assert os.listdir(tmp_path) == []


def test_encoder_failure_propagates_and_leaves_no_mp4(tmp_path):
    out = tmp_path / "run.mp4"
    img = np.zeros((240, 320, 3), np.uint8)

    def boom(_frame):
        raise OSError("disk full (simulated)")

    with pytest.raises(RuntimeError, match="disk full"), \
            VideoWriter(out, fps=30, size=(320, 240)) as vw:
        vw._writer.append_data = boom
        for _ in range(50):
            vw.append(img)
    assert os.listdir(tmp_path) == []


def test_no_frames_is_an_error_not_an_empty_file(tmp_path):
    out = tmp_path / "run.mp4"
    with pytest.raises(ValueError, match="no frames"), VideoWriter(out, size=(320, 240)):
        pass
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("size", [(650, 490), (1280, 721), (0, 480)])
def test_size_not_multiple_of_16_is_refused(tmp_path, size):
    with pytest.raises(ValueError, match=f"{size[0]}x{size[1]}.*multiple of 16"):
        VideoWriter(tmp_path / "x.mp4", size=size)
    assert os.listdir(tmp_path) == []


def test_wrong_frame_shape_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"\(240, 320, 3\) uint8"), \
            VideoWriter(tmp_path / "x.mp4", size=(320, 240)) as vw:
        vw.append(np.zeros((480, 640, 3), np.uint8))
    assert os.listdir(tmp_path) == []


def test_unthreaded_writer(tmp_path):
    import imageio.v2 as imageio

    out = tmp_path / "u.mp4"
    with VideoWriter(out, fps=10, size=(160, 128), threaded=False) as vw:
        for k in range(5):
            vw.append(np.full((128, 160, 3), 40 * k, np.uint8))
    rd = imageio.get_reader(out)
    assert rd.count_frames() == 5
    rd.close()


@pytest.mark.parametrize("channels", ["rgb", "bgr"])
def test_decoded_video_has_the_drawn_colours(tmp_path, channels):
    import imageio.v2 as imageio

    scene, beta = make_scene()
    r = Renderer(scene, (320, 240))
    out = tmp_path / "c.mp4"
    fr = frames(scene, beta, 8)
    with VideoWriter(out, fps=30, size=(320, 240), channels=channels) as vw:
        for f in fr:
            vw.append(r.draw(f, order=channels))
    ref = Renderer(scene, (320, 240))
    for f in fr:
        want = ref.draw(f)
    got = imageio.get_reader(out).get_data(7)
    # H.264 4:2:0 is lossy at edges; the colour of agents and ground must survive
    for i, z in enumerate(beta[:3] + 0.3 * fr[-1].t):
        x, y = np.rint(ref.world_to_screen(z)).astype(int)
        assert np.abs(got[y, x].astype(int) - want[y, x]).max() <= 12, (i, got[y, x])
    assert np.abs(got.astype(int) - want).mean() < 3
    with pytest.raises(ValueError, match="channels"):
        VideoWriter(tmp_path / "x.mp4", channels="yuv")
    with pytest.raises(ValueError, match="order"):
        r.draw(fr[0], order="yuv")


# --- drawing -----------------------------------------------------------------------------


@pytest.mark.parametrize("size", [(1280, 720), (640, 480)])
@pytest.mark.parametrize("camera", ["fit", "follow"])
def test_agent_colour_at_centre_and_background_far_away(size, camera):
    scene, beta = make_scene(camera=camera)
    r = Renderer(scene, size)
    fs = frames(scene, beta, 20)
    for f in fs:
        img = r.draw(f)
    last = fs[-1]
    assert img.shape == (size[1], size[0], 3) and img.dtype == np.uint8
    assert img.flags.c_contiguous
    assert r.show_legend  # readable sizes keep the legend (a 320x240 thumbnail drops it)
    for i in range(scene.n):
        x, y = np.round(r.world_to_screen(last.p[i])).astype(int)
        assert 0 <= x < size[0] and 0 <= y < size[1]
        assert tuple(img[y, x]) == tuple(scene.colours[i]), f"agent {i} at ({x}, {y})"
    # grid-cell centres in the right half (clear of HUD, legend, scale bar and minimap)
    # far from every pose the renderer has seen (boxes, avoidance regions, trails) and obstacles
    step = r.grid_step
    seen = np.concatenate([f.p for f in fs])
    bound = float(np.max(0.5 * np.hypot(scene.lengths, scene.widths))) + scene.R_a
    checked = 0
    for sx in np.linspace(0.55, 0.95, 9) * size[0]:
        for sy in np.linspace(0.3, 0.7, 5) * size[1]:
            q = r.screen_to_world(np.array([sx, sy]))
            q = complex((np.floor(q.real / step) + 0.5) * step,
                        (np.floor(q.imag / step) + 0.5) * step)
            if np.min(np.abs(seen - q)) < bound + 0.5 or np.any(
                    np.abs(scene.obstacles_c - q) < np.hypot(scene.obstacles_l,
                                                              scene.obstacles_w) / 2 + 0.5):
                continue
            x, y = np.round(r.world_to_screen(q)).astype(int)
            assert tuple(img[y, x]) == BACKGROUND, (x, y)
            checked += 1
    assert checked >= 3


def test_draw_is_deterministic_and_keeps_trails():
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


def sparse_trails():
    """A scene and 24 frames 0.75 s apart: 2 points per trail bucket, steep trails."""
    scene, beta = make_scene(n=5)
    return scene, frames(scene, beta, 24, dt=0.75, speed=0.4 + 1.5j)


_SPARSE_TRAILS = """
import hashlib, sys
sys.path.insert(0, {tests!r})
from test_render import Renderer, sparse_trails
scene, fs = sparse_trails()
r = Renderer(scene, (640, 480))
h = hashlib.sha1()
for f in fs:
    h.update(r.draw(f).tobytes())
print(h.hexdigest())
"""


def test_frames_are_the_same_in_separate_processes():
    # pygame-ce 2.5.8 draws an open 2-point aalines with edge pixels that depend on the
    # process's memory layout; the renderer must not use it, so that a video made twice
    # is the same file.
    code = _SPARSE_TRAILS.format(tests=str(ROOT / "tests"))
    procs = [subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL, text=True) for _ in range(4)]
    digests = {p.communicate(timeout=120)[0].split()[-1] for p in procs}
    assert all(p.returncode == 0 for p in procs)
    assert len(digests) == 1, digests


def test_no_open_two_point_aalines(monkeypatch):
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


def test_bgr_frames_are_the_rgb_frames_with_channels_swapped():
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


@pytest.mark.parametrize("camera", ["fit", "follow", "auto"])
def test_time_going_backwards_resets_state(camera):
    scene, beta = make_scene(camera=camera)
    fs = frames(scene, beta, 10, dt=0.2, speed=2.0)
    r = Renderer(scene, (320, 240))
    for f in fs:
        r.draw(f)
    again = r.draw(fs[0])
    assert np.array_equal(again, Renderer(scene, (320, 240)).draw(fs[0]))


def test_world_screen_roundtrip_and_y_up():
    scene, _ = make_scene()
    r = Renderer(scene, (640, 480))
    z = np.array([0.0, 1 + 2j, -3.5 + 0.25j])
    assert np.allclose(r.screen_to_world(r.world_to_screen(z)), z)
    a, b = r.world_to_screen(np.array([0.0, 1j]))
    assert b[1] < a[1] and np.isclose(a[0], b[0])  # world +y is screen up
    # fit: the whole bounds box is on screen
    x0, y0, x1, y1 = scene.bounds
    corners = r.world_to_screen(np.array([x0 + 1j * y0, x1 + 1j * y1]))
    assert np.all(corners >= 0) and np.all(corners[:, 0] <= 640) and np.all(corners[:, 1] <= 480)


def test_auto_camera_follows_when_bounds_dwarf_the_formation():
    scene, beta = make_scene(camera="auto")
    r = Renderer(scene, (640, 480))
    r.draw(make_frame(scene, beta, 0.0))
    assert r.mode == "fit"
    big = Scene(**{**scene.__dict__, "bounds": (-5.0, -50.0, 300.0, 50.0)})
    r2 = Renderer(big, (640, 480))
    r2.draw(make_frame(big, beta, 0.0))
    assert r2.mode == "follow"


def test_scene_without_obstacles_links_or_sensing_draws():
    scene, beta = make_scene(obstacles=False, links=False)
    bare = Scene(**{**scene.__dict__, "sensing": None})
    r = Renderer(bare, (320, 240))
    img = r.draw(Frame(t=0.0, p=beta, phi=np.zeros(3)))
    assert img.shape == (240, 320, 3)


def test_scene_validation_messages():
    scene, _ = make_scene()
    with pytest.raises(ValueError, match="camera"):
        Scene(**{**scene.__dict__, "camera": "orbit"})
    with pytest.raises(ValueError, match="colours"):
        Scene(**{**scene.__dict__, "colours": agent_colours(2)})
    with pytest.raises(ValueError, match="bounds"):
        Scene(**{**scene.__dict__, "bounds": (0, 0, 0, 1)})


def test_helpers():
    assert link_colour(1.0, 3.0, 4.0) == (44, 160, 70)
    assert link_colour(4.0, 3.0, 4.0) == link_colour(9.0, 3.0, 4.0) == (215, 35, 40)
    assert len(set(map(tuple, agent_colours(30)))) == 30
    # the avoidance outline is at distance R_a from the box everywhere
    z = rounded_box(1.2, 0.7, 0.6)
    dx = np.maximum(np.abs(z.real) - 0.6, 0)
    dy = np.maximum(np.abs(z.imag) - 0.35, 0)
    assert np.allclose(np.hypot(dx, dy), 0.6)


# --- headless / lazy imports -------------------------------------------------------------


def _run(code: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items()
           if k not in ("SDL_VIDEODRIVER", "SDL_AUDIODRIVER", "DISPLAY", "WAYLAND_DISPLAY")}
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=60)


def test_import_does_not_import_pygame_or_matplotlib():
    res = _run("import sys, sim, sim.render, sim.plots\n"
               "bad = [m for m in ('pygame', 'matplotlib', 'imageio') if m in sys.modules]\n"
               "assert not bad, bad\n")
    assert res.returncode == 0, res.stderr


def test_renderer_sets_dummy_drivers_itself():
    res = _run("import os, numpy as np\n"
               "from sim.render import Renderer, Scene, Frame\n"
               "s = Scene(name='x', lengths=[1.0], widths=[0.5], colours=[[200, 10, 10]],\n"
               "          obstacles_c=[], obstacles_phi=[], obstacles_l=[], obstacles_w=[],\n"
               "          sensing=None, links=None, r_a=0.1, R_a=0.6, r_m=3, R_m=4,\n"
               "          bounds=(-2, -2, 2, 2))\n"
               "img = Renderer(s, (160, 128)).draw(Frame(t=0, p=[0j], phi=[0.0]))\n"
               "assert os.environ['SDL_VIDEODRIVER'] == 'dummy'\n"
               "assert os.environ['SDL_AUDIODRIVER'] == 'dummy'\n"
               "assert tuple(img[64, 80]) == (200, 10, 10)\n")
    assert res.returncode == 0, res.stderr


# --- plots -------------------------------------------------------------------------------


def _traj(n, T=60, S=200, contacts=True):
    t = np.linspace(0, 6, T)
    beta = np.arange(n) * 2.0 + 0.5j * np.arange(n)
    p = beta[None] + (0.5 * t)[:, None] * (1 + 0.2j)
    tc = np.linspace(0, 6, S)
    out = dict(t=t, p=p, phi=np.zeros((T, n)) + 0.1 * t[:, None], tc=tc,
               min_clear_agents=0.4 + 0.3 * np.exp(-tc), min_clear_obstacles=np.full(S, np.nan),
               max_link_d=1.5 + 0 * tc, formation_error=0.3 * np.exp(-t))
    if contacts:
        out.update(contact_t=np.array([1.0, 2.5]), contact_kind=np.array([0, 1]))
    else:
        out.update(contact_t=np.zeros(0), contact_kind=np.zeros(0, int))
    return out


@pytest.mark.parametrize("variant", ["full", "bare"])
def test_plot_run_writes_png(tmp_path, variant):
    from sim.plots import plot_run

    full = variant == "full"
    scene, _ = make_scene(obstacles=full, links=full)
    out = tmp_path / "plots" / "run.png"
    plot_run(out, scene, _traj(scene.n, contacts=full))
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert sorted(os.listdir(out.parent)) == ["run.png"]


@pytest.mark.parametrize("camera", ["fit", "follow"])
def test_non_finite_or_huge_poses_do_not_crash(camera):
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
    x, y = np.round(r.world_to_screen(p[1])).astype(int)
    if 0 <= x < 320 and 0 <= y < 240:
        assert tuple(img[y, x]) == tuple(scene.colours[1])
