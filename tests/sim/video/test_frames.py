"""A run's video frames: exact times m / fps, poses interpolated between control steps, the
HUD, and the poster two thirds in."""

from __future__ import annotations

import dataclasses

import numpy as np

from sim.pipeline.simulation import Simulation
from sim.scenario import load
from sim.video.frames import Frames, scene
from sim.video.renderer import Renderer


class _Images:
    """Takes the frames a VideoWriter would encode (BGR, as the run's writer)."""

    channels = "bgr"

    def __init__(self) -> None:
        self.images: list[np.ndarray] = []

    def append(self, image: np.ndarray) -> None:
        self.images.append(image)


def test_frames_at_exact_times_interpolated_between_steps(data_dir, monkeypatch):
    # 1 s at dt = 0.01, video at 30 frames/s; the swapped agents move from the start
    sim = Simulation(dataclasses.replace(load(data_dir / "hexagon.yaml").build(), duration=1.0))
    setup = sim.setup
    renderer = Renderer(scene(setup), (160, 128))
    drawn = []
    draw = renderer.draw

    def spy(frame, order="rgb"):
        drawn.append(frame)
        return draw(frame, order)

    monkeypatch.setattr(renderer, "draw", spy)
    writer = _Images()
    frames = Frames(setup, renderer, writer)
    steps = []
    while not sim.done:
        info = sim.step()
        steps.append((info.t, info.p, info.phi))
        frames.advance(info, max(sim.recorder.worst_entry, sim.recorder.worst_entry_obstacle))

    fps = setup.video.fps
    count = int(np.floor(setup.duration * fps + 1e-9))
    assert count == 30
    assert [f.t for f in drawn] == [m / fps for m in range(count)]
    ts = np.array([s[0] for s in steps])
    between = moving = 0  # frames strictly between two control steps; with agents moving
    for f in drawn:
        k = int(np.searchsorted(ts, f.t - 1e-9))  # the first step at or after the frame
        t1, p1, phi1 = steps[k]
        if k == 0:
            assert np.array_equal(f.p, p1) and np.array_equal(f.phi, phi1)
        else:
            t0, p0, phi0 = steps[k - 1]
            w = (f.t - t0) / (t1 - t0)
            assert 0 < w <= 1 + 1e-6
            between += w < 1 - 1e-6
            moving += np.abs(p1 - p0).max() > 1e-6  # there interpolation shows
            assert np.allclose(f.p, p0 + w * (p1 - p0), rtol=0, atol=1e-12)
            assert np.allclose(f.phi, phi0 + w * (phi1 - phi0), rtol=0, atol=1e-12)
        assert list(f.hud) == ["formation error", "min clearance", "contacts", "links lost",
                               "peak speed", "mu3 needed / set"]
    assert between >= count // 2 and moving >= count // 2
    # the HUD's speed figures, so far, end as the run's summary's
    summary = sim.result().summary
    entry = summary["entry_speed"]
    assert frames.peak_speed == summary["peak_speed"]["value"] > 0
    assert frames.worst_entry == max(entry["worst_agents"], entry["worst_obstacles"])
    assert drawn[-1].hud["mu3 needed / set"].endswith(f" / {entry['mu3']:g}")
    assert len(writer.images) == count
    assert all(im.shape == (128, 160, 3) for im in writer.images)
    # the poster is frame 2 count // 3, in RGB
    assert frames.poster is not None
    assert np.array_equal(frames.poster, writer.images[2 * count // 3][:, :, ::-1])
    assert not np.array_equal(frames.poster, writer.images[2 * count // 3])


def test_a_differential_drive_run_counts_wheel_saturation_in_the_hud(root, tmp_path,
                                                                     monkeypatch):
    # theorem1_swap_unicycle with wheels a third as fast: they saturate from the start
    from sim.pipeline.runner import run

    text = (root / "scenarios" / "theorem1_swap_unicycle.yaml").read_text()
    path = tmp_path / "slow_wheels.yaml"
    path.write_text(text.replace("max_wheel_speed: 12.0", "max_wheel_speed: 4.0"))
    setup = load(path).build()
    setup = dataclasses.replace(setup, duration=0.5,
                                video=setup.video.model_copy(update={"size": (320, 192)}))
    huds: list[dict[str, str]] = []
    draw = Renderer.draw

    def spy(self, frame, order="rgb"):
        huds.append(dict(frame.hud))
        return draw(self, frame, order)

    monkeypatch.setattr(Renderer, "draw", spy)
    result = run(setup, video=tmp_path / "v.mp4")
    count = result.summary["dynamics"]["wheel_saturated"]["agent_substeps"]
    assert count > 0
    shown = [int(h["wheels saturated"].split()[0]) for h in huds]
    assert shown == sorted(shown) and 0 < shown[-1] <= count  # so far, up to the last frame
    # (a double-integrator run has no such line: the HUD keys of the test above)
