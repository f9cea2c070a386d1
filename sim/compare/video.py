"""``compare.mp4``: one pane per controller, side by side, on one camera and one clock.

Drawn after the runs, from each controller's run 0 trajectory (sampled at the scenario's
``timing.sample_hz``): video frame ``m`` is at ``m / fps`` as in :mod:`sim.video.frames`,
poses interpolated linearly between the samples around it. Every pane is a
:class:`~sim.video.renderer.Renderer` of the same :class:`~sim.video.scene.Scene` (its
title the controller), on bounds covering every run, and every renderer looks through one
:class:`~sim.video.movie.SharedCamera`, moved once per frame on all the runs' agents
together (fit or follow as the scenario's ``video.camera`` says): the same world window in
every pane at every instant. :func:`sim.video.movie.write_mp4` draws them, as it draws a
single run's video, each renderer on its own part of one wide frame, keeping its own trails
and contact flashes.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from controllers.laplacian import fit_formation
from controllers.sensing import Proximity
from sim.scenario import Setup
from sim.video.frames import scene
from sim.video.movie import SharedCamera, poster_path, write_mp4
from sim.video.renderer import Renderer
from sim.video.scene import Frame, Scene

__all__ = ["PANE", "Pane", "describe", "write_video"]

#: Default pane size (w, h) in pixels: 16:9 rounded to H.264's multiples of 16.
PANE = (640, 368)


def _bounds(base: Scene, trajectories: Sequence[Mapping[str, np.ndarray]]
            ) -> tuple[float, float, float, float]:
    """The scene's bounds grown to hold every run's sampled positions (plus a box)."""
    x0, y0, x1, y1 = base.bounds
    r = float(np.max(np.hypot(base.lengths, base.widths), initial=0.0))
    for traj in trajectories:
        p = np.asarray(traj["p"]).ravel()
        p = p[np.isfinite(p) & (np.abs(p) < 1e6)]  # a diverged run's last poses aside
        if p.size:
            x0, y0 = min(x0, p.real.min() - r), min(y0, p.imag.min() - r)
            x1, y1 = max(x1, p.real.max() + r), max(y1, p.imag.max() + r)
    return float(x0), float(y0), float(x1), float(y1)


@dataclass
class Pane:
    """One controller's pane: its renderer, its run's trajectory and what it has shown."""

    renderer: Renderer
    traj: Mapping[str, np.ndarray]
    proximity: Proximity
    beta: np.ndarray
    shown_contacts: int = 0

    def frame(self, tf: float, end: float) -> Frame:
        """The frame at video time ``tf`` (the run's last pose once it has ended; ``end``
        is the scenario's duration)."""
        d = self.traj
        t = np.asarray(d["t"])
        k = max(int(np.searchsorted(t, tf, side="right")) - 1, 0)
        if k + 1 < len(t):
            w = (tf - t[k]) / (t[k + 1] - t[k])
            p = d["p"][k] + w * (d["p"][k + 1] - d["p"][k])
            phi = d["phi"][k] + w * (d["phi"][k + 1] - d["phi"][k])
        else:
            p, phi = d["p"][k], d["phi"][k]
        near = self.proximity(p, phi)
        ct = np.asarray(d["contact_t"])
        seen = int(np.searchsorted(ct, tf, side="right"))
        new = np.asarray(d["contact_point"])[self.shown_contacts:seen]
        self.shown_contacts = seen
        stopped = tf > t[-1] + 1e-9 and t[-1] < end - 1e-9  # a run that diverged
        return Frame(t=tf, p=p, phi=phi, link_d=near.link_d, contacts=new,
                     hud=self._hud(tf, p, k, seen),
                     alert=f"run stopped at t = {t[-1]:.2f} s" if stopped else None)

    def _hud(self, tf: float, p: np.ndarray, k: int, contacts: int) -> dict[str, str]:
        d = self.traj
        tc = np.asarray(d["tc"])
        upto = int(np.searchsorted(tc, tf, side="right"))
        clr = np.fmin(d["pm_clear_agents"][:upto], d["pm_clear_obstacles"][:upto])
        clr = clr[np.isfinite(clr)]
        u = np.abs(np.asarray(d["u"])[k]) if len(d["u"]) else np.zeros(1)
        return {
            "formation error": f"{float(fit_formation(p, self.beta)[2]):.3g}",
            "min clearance": f"{clr.min():.3f} m" if clr.size else "not measured yet",
            "contacts": str(contacts),
            "largest |u|": f"{float(u.max(initial=0.0)):.2f} m/s^2",
        }


def _panes(setup: Setup, titles: Sequence[str],
           trajectories: Sequence[Mapping[str, np.ndarray]], size: tuple[int, int],
           camera_mode: str | None = None) -> tuple[SharedCamera, list[Pane]]:
    """The shared camera (``camera_mode``, default the scenario's) and one pane per run, each
    renderer looking through the camera."""
    base = scene(setup)
    shared = replace(base, bounds=_bounds(base, trajectories),
                     camera=camera_mode or base.camera)
    k = len(titles)
    camera = SharedCamera(shared.bounds, size, shared.camera, np.tile(shared.lengths, k),
                          np.tile(shared.widths, k))
    panes = []
    for title, traj in zip(titles, trajectories, strict=True):
        renderer = Renderer(replace(shared, name=title), size=size, legend=False)
        renderer.camera = camera
        panes.append(Pane(renderer, traj, Proximity(setup.lengths, setup.widths,
                                                    setup.obstacles, setup.links,
                                                    setup.gains.R_a), setup.law.beta))
    return camera, panes


def write_video(path: str | Path, setup: Setup, titles: Sequence[str],
                trajectories: Sequence[Mapping[str, np.ndarray]],
                pane: tuple[int, int] = PANE, camera: str | None = None) -> Path:
    """Write the side-by-side MP4 and its poster (``.poster.png``, two thirds in).

    Parameters
    ----------
    path : path
        The MP4 (written atomically, as is the poster).
    setup : Setup
        The scenario of run 0 (every controller's run 0 starts from it).
    titles : sequence of str
        Each pane's title, left to right.
    trajectories : sequence of Mapping
        Each controller's run 0 trajectory (:data:`sim.compare.runs.VIDEO_KEYS`).
    pane : (int, int)
        Pane size in pixels; multiples of 16.
    camera : str, optional
        "auto", "fit" or "follow" (default the scenario's ``video.camera``).

    Returns
    -------
    pathlib.Path
        The poster's path.
    """
    fps = setup.video.fps
    count = int(np.floor(setup.duration * fps + 1e-9))
    shared, panes = _panes(setup, titles, trajectories, pane, camera)

    def frames() -> Iterator[list[Frame]]:
        for m in range(count):
            yield [p.frame(m / fps, setup.duration) for p in panes]

    try:
        write_mp4(path, [p.renderer for p in panes], frames(), fps=fps,
                  quality=setup.video.quality, poster_index=(2 * count) // 3, camera=shared)
    finally:
        for p in panes:
            p.renderer.close()
    return poster_path(path)


def describe(titles: Sequence[str], pane: tuple[int, int]) -> dict[str, Any]:
    """How compare.json records the video's layout: panes left to right and their size."""
    return {"panes": list(titles), "pane_size": list(pane)}
