"""A run's video frames: exact times m / fps, poses interpolated between control steps, and
the HUD's figures so far, the step recorder's."""

from __future__ import annotations

import dataclasses

import numpy as np

from sim.pipeline.simulation import Simulation
from sim.scenario import load
from sim.video.frames import Frames


def test_frames_at_exact_times_interpolated_between_steps(data_dir):
    # 4 s at dt = 0.01, video at 30 frames/s; the swapped agents move from the start and
    # come within the audit radius
    sim = Simulation(dataclasses.replace(load(data_dir / "hexagon.yaml").build(), duration=4.0))
    setup = sim.setup
    frames = Frames(setup)
    steps, infos = [], []
    while not sim.done:
        info = sim.step()
        steps.append((info.t, info.p, info.phi))
        infos.append(info)
        frames.advance(info, sim.recorder)
    drawn = frames.frames

    fps = setup.video.fps
    count = int(np.floor(setup.duration * fps + 1e-9))
    assert count == 120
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
        # the figures so far, counted here from the steps up to the frame's
        upto = infos[: k + 1]
        least = min(min(np.min(i.clearance.d, initial=np.inf),
                        np.min(i.clearance.od, initial=np.inf)) for i in upto)
        assert f.hud["min clearance"] == (f"{least:.3f} m" if np.isfinite(least)
                                          else f"> {setup.clearance_radius:g} m")
        peak = max(float(np.max(np.abs(i.v))) for i in upto)
        assert f.hud["peak speed"] == f"{peak:.2f} m/s"
        assert f.hud["contacts"] == str(sum(len(i.contacts) for i in upto))
        lost = np.any([i.near.link_d >= setup.gains.R_m for i in upto], axis=0)
        assert f.hud["links lost"] == str(int(lost.sum()))
    assert between >= count // 2 and moving >= count // 2
    assert len({f.hud["peak speed"] for f in drawn}) > 1  # figures that move
    assert len({f.hud["min clearance"] for f in drawn}) > 1
    summary = sim.result().summary
    assert drawn[-1].hud["mu3 needed / set"].endswith(f" / {summary['entry_speed']['mu3']:g}")
    record = frames.record()
    assert record.frames == drawn and record.count == count == len(drawn)
    assert record.poster_index == 2 * count // 3 and record.fps == fps


def test_a_differential_drive_run_counts_wheel_saturation_in_the_hud(root, tmp_path):
    # theorem1_swap_unicycle with wheels a third as fast: they saturate from the start
    from sim.pipeline.runner import simulate

    text = (root / "scenarios" / "theorem1_swap_unicycle.yaml").read_text()
    path = tmp_path / "slow_wheels.yaml"
    path.write_text(text.replace("max_wheel_speed: 12.0", "max_wheel_speed: 4.0"))
    setup = load(path).build()
    setup = dataclasses.replace(setup, duration=0.5,
                                video=setup.video.model_copy(update={"size": (320, 192)}))
    result, record = simulate(setup, frames=True)
    assert record is not None
    count = result.summary["dynamics"]["wheel_saturated"]["agent_substeps"]
    assert count > 0
    shown = [int(f.hud["wheels saturated"].split()[0]) for f in record.frames]
    assert shown == sorted(shown) and 0 < shown[-1] <= count  # so far, up to the last frame
    # (a double-integrator run has no such line: the HUD keys of the test above)
