"""The PNG of plots beside each MP4."""

from __future__ import annotations

import os

import numpy as np
import pytest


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
def test_plot_run_writes_png(tmp_path, variant, make_scene):
    from sim.video.plots import plot_run

    full = variant == "full"
    scene, _ = make_scene(obstacles=full, links=full)
    out = tmp_path / "plots" / "run.png"
    plot_run(out, scene, _traj(scene.n, contacts=full))
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert sorted(os.listdir(out.parent)) == ["run.png"]


def test_wheel_speeds_are_the_faster_wheel_from_forward_speed_and_turn_rate():
    from sim.video.plots import wheel_speeds

    # heading pi/2, moving along it at 0.2 m/s, turning at 1 rad/s; and one reversing
    traj = {"v": np.array([[0.2j, -0.1 + 0j]]), "phi": np.array([[np.pi / 2, 0.0]]),
            "omega": np.array([[1.0, -2.0]])}
    wheels = {"wheel_radius": np.array([0.02, 0.05]), "wheel_base": np.array([0.1, 0.2])}
    got = wheel_speeds(traj, wheels)
    assert got == pytest.approx(np.array([[(0.2 + 0.05) / 0.02, (0.1 + 0.2) / 0.05]]))


def test_a_differential_drive_run_adds_the_wheel_and_heading_axes(tmp_path, make_scene):
    import imageio.v3 as iio

    from sim.video.plots import plot_run

    scene, _ = make_scene()
    traj = _traj(scene.n)
    T = traj["t"].size
    traj["v"] = np.full((T, scene.n), 0.5 + 0.1j)
    traj["omega"] = np.full((T, scene.n), 0.1)
    wheels = {"wheel_radius": np.full(scene.n, 0.05), "wheel_base": np.full(scene.n, 0.3),
              "max_wheel_speed": np.full(scene.n, 12.0)}
    plot_run(tmp_path / "plain.png", scene, traj)
    plot_run(tmp_path / "drive.png", scene, traj, wheels=wheels)
    plain, drive = iio.imread(tmp_path / "plain.png"), iio.imread(tmp_path / "drive.png")
    assert drive.shape[0] > plain.shape[0] * 1.4  # two more rows of time axes
