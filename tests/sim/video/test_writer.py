"""The MP4 writer: streamed, atomic (nothing under the final name unless the run completes),
errors surfaced, and the decoded video showing what was drawn."""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
import pytest

from sim.video.renderer import Renderer
from sim.video.writer import VideoWriter


def test_mp4_decodes_with_frame_count_and_size(tmp_path, make_scene, frames):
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
def test_exception_inside_with_leaves_no_mp4(tmp_path, exc, make_scene, frames):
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
def test_decoded_video_has_the_drawn_colours(tmp_path, channels, make_scene, frames):
    import imageio.v2 as imageio

    scene, beta = make_scene()
    r = Renderer(scene, (480, 352))
    out = tmp_path / "c.mp4"
    # no contact: at 320 px its ring covers much of a box
    fr = [replace(f, contacts=None) for f in frames(scene, beta, 8)]
    with VideoWriter(out, fps=30, size=(480, 352), channels=channels) as vw:
        for f in fr:
            vw.append(r.draw(f, order=channels))
    ref = Renderer(scene, (480, 352))
    for f in fr:
        want = ref.draw(f)
    got = imageio.get_reader(out).get_data(7)
    # H.264 4:2:0 is lossy at edges; the colour of agents and ground must survive
    for i, z in enumerate(beta[:3] + 0.3 * fr[-1].t):
        x, y = np.rint(ref.camera.world_to_screen(z)).astype(int)
        assert np.abs(got[y, x].astype(int) - want[y, x]).max() <= 12, (i, got[y, x])
    assert np.abs(got.astype(int) - want).mean() < 3
    with pytest.raises(ValueError, match="channels"):
        VideoWriter(tmp_path / "x.mp4", channels="yuv")
    with pytest.raises(ValueError, match="order"):
        r.draw(fr[0], order="yuv")
