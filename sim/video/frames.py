"""Video frames of a run: exact times m / fps, interpolated between control steps.

:func:`open_video` makes the renderer and the MP4 writer of a run; the run loop hands every
control step to :meth:`Frames.advance`, which draws and writes the frames that fall due.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np

from controllers.avoidance import mu3_bound
from controllers.laplacian import FormationFit
from sim.core.info import StepInfo
from sim.core.io import atomic_path
from sim.diagnose.prediction import final_formation, predict
from sim.scenario import Setup
from sim.scenario.dynamics import limits
from sim.video.renderer import Renderer
from sim.video.scene import Frame, Scene
from sim.video.writer import VideoWriter

__all__ = ["Frames", "open_video", "scene", "stall_alert", "write_png"]


def stall_alert(since: float) -> str:
    """The video's alert while a stall is open (:mod:`sim.diagnose.stall`): agents held at
    a barrier and an error that falls slower than the linear law's slowest mode, or not
    at all (it may still be falling)."""
    return f"STALL since {since:.1f} s: held at a barrier, error falls slower than predicted"


def scene(setup: Setup, target: bool = False) -> Scene:
    """The static picture of a scenario, for the renderer and the plots; ``target``: with
    the predicted final formation (the run's video draws it; it costs a prediction, 2 s
    at 10,000 agents)."""
    s, g, o = setup, setup.gains, setup.obstacles
    return Scene(name=s.name, lengths=s.lengths, widths=s.widths, colours=s.colours,
                 obstacles_c=o.c, obstacles_phi=o.phi, obstacles_l=o.l, obstacles_w=o.w,
                 sensing=s.law.sensing, links=s.links, r_a=g.r_a, R_a=g.R_a, r_m=g.r_m,
                 R_m=g.R_m, bounds=_bounds(s), camera=s.video.camera,
                 trail_seconds=s.video.trail, deviation_scale=_deviation_scale(s),
                 projection=limits(s.dynamics).get("projection", np.zeros(0)),
                 target=_target(s) if target else np.zeros(0, complex))


def _target(s: Setup) -> np.ndarray:
    """Where the prediction puts each agent at the end of the run (a leaderless formation
    after its drift); none where it predicts nothing (an agent leaves the law)."""
    pred = predict(s)
    if pred.leave_law or not pred.p.size or not np.isfinite(pred.p).all():
        return np.zeros(0, complex)
    centroid, _, _ = final_formation(pred, s.duration)
    return pred.p - pred.p.mean() + centroid


def _deviation_scale(s: Setup) -> float:
    """The top of the swarm view's deviation colours: the start's 99th percentile distance to
    the fitted formation, to two digits (R_a if the start is the formation)."""
    w1, w2, _ = FormationFit(s.law.beta)(s.p0)
    d = float(np.percentile(np.abs(s.p0 - (w1 * s.law.beta + w2)), 99))
    return float(f"{d:.2g}") if d > 0 else s.gains.R_a


def _bounds(s: Setup) -> tuple[float, float, float, float]:
    """World box the run is expected to cover: starts, obstacles (their corners: a disc of a
    long rack's diagonal would pad every side by its length), leader paths, drift."""
    o = s.obstacles
    corners = (o.c[:, None] + np.exp(1j * o.phi)[:, None]
               * (np.array([0.5, -0.5, -0.5, 0.5]) * o.l[:, None]
                  + 1j * np.array([0.5, 0.5, -0.5, -0.5]) * o.w[:, None]))
    pts = [s.p0, corners]
    ts = np.linspace(0.0, s.duration, 50)
    for _, traj in s.leaders:
        pts.append(np.array([traj.reference(t)[0] for t in ts], complex))
    if not len(s.law.leaders):
        with contextlib.suppress(Exception):
            c = s.law.consensus_weights
            vbar = complex(c @ s.v_tilde0)
            pts.append(s.p0 + vbar * s.duration)
    z = np.concatenate([np.ravel(x) for x in pts])
    r = float(np.max(np.hypot(s.lengths, s.widths), initial=0.0))
    return (float(z.real.min() - r), float(z.imag.min() - r),
            float(z.real.max() + r), float(z.imag.max() + r))


class Frames:
    """Video frames at exact times m / fps, interpolated between control steps.

    ``poster`` is the RGB frame two thirds into the run (the README's picture), once drawn.
    """

    def __init__(self, setup: Setup, renderer: Renderer, writer: VideoWriter) -> None:
        self.setup = setup
        self.renderer = renderer
        self.writer = writer
        self.fps = setup.video.fps
        self.count = int(np.floor(setup.duration * self.fps + 1e-9))
        self.m = 0
        self.prev: tuple[float, np.ndarray, np.ndarray] | None = None
        self.contacts = 0  # pymunk's, so far
        self.min_clear = np.inf  # pymunk's, agents and obstacles, so far
        self.lost = np.zeros(len(setup.links), bool)  # links that reached R_m, so far
        self._pending: list[complex] = []  # contact points not yet shown
        self.events: dict[str, float] = {}  # saturated agent-steps, messages lost, so far
        self.failed = np.zeros(0, bool)
        self.peak_speed = 0.0  # the largest |v| of any agent, so far
        self.worst_entry = 0.0  # the largest closing speed into R_a, so far
        self.poster_index = (2 * self.count) // 3  # README picture: well into the run
        self.poster: np.ndarray | None = None
        self._fit = FormationFit(setup.law.beta)

    def advance(self, info: StepInfo, worst_entry: float = 0.0,
                wheel_saturated: int | None = None) -> None:
        """The control step ``info``: draw and write every frame due by its time,
        interpolating from the previous step. ``worst_entry`` is the largest closing speed
        into R_a so far (m/s, the step recorder's), for the HUD's mu3 needed;
        ``wheel_saturated`` the agent-substeps so far in which differential-drive wheels
        were scaled to their limit (summary.json's ``dynamics.wheel_saturated``; None: not
        a differential-drive run)."""
        if wheel_saturated is not None:
            self.events["wheel_saturated"] = float(wheel_saturated)
        t, p, phi = info.t, info.p, info.phi
        self.peak_speed = max(self.peak_speed, float(np.max(np.abs(info.v), initial=0.0)))
        self.worst_entry = max(self.worst_entry, worst_entry)
        clr = info.clearance
        self.min_clear = min(self.min_clear, np.min(clr.d, initial=np.inf),
                             np.min(clr.od, initial=np.inf))
        self.contacts += len(info.contacts)
        self.lost |= info.near.link_d >= self.setup.gains.R_m
        for key in ("saturated", "messages_lost"):
            if key in info.events:
                self.events[key] = self.events.get(key, 0.0) + info.events[key]
        self.failed = info.failed
        self._pending.extend(c.point for c in info.contacts)
        while self.m < self.count and self.m / self.fps <= t + 1e-9:
            tf = self.m / self.fps
            if self.prev is None or t == self.prev[0]:
                pf, phif = p, phi
            else:
                t0, p0, phi0 = self.prev
                w = (tf - t0) / (t - t0)
                pf, phif = p0 + w * (p - p0), phi0 + w * (phi - phi0)
            w1, w2, err = self._fit(pf)
            frame = Frame(t=tf, p=pf, phi=phif, link_d=info.observation.near.link_d,
                          avoid_active=info.report.active,
                          contacts=np.array(self._pending, complex), hud=self._hud(err),
                          alert=None if info.stalled_since is None
                          else stall_alert(info.stalled_since),
                          failed=info.failed,
                          deviation=np.abs(pf - (w1 * self.setup.law.beta + w2)))
            self._pending = []  # a contact flashes once, in the first frame after it
            self._write(self.renderer.draw(frame, order=self.writer.channels))
        self.prev = (t, p, phi)

    def _hud(self, error: np.ndarray) -> dict[str, str]:
        """The HUD lines of a frame with formation error ``error``: the figures of the run's
        table so far (peak speed; the mu3 the worst entry into R_a needed, v^2 / (4 (R_a -
        r_a)), beside the one set)."""
        g = self.setup.gains
        return {
            "formation error": f"{float(error):.3g}",
            "min clearance": (f"{self.min_clear:.3f} m" if np.isfinite(self.min_clear)
                              else f"> {self.setup.clearance_radius:g} m"),
            "contacts": str(self.contacts),
            "links lost": str(int(self.lost.sum())),
            "peak speed": f"{self.peak_speed:.2f} m/s",
            "mu3 needed / set": f"{mu3_bound(self.worst_entry, g.r_a, g.R_a):.3g} / {g.mu3:g}",
            **self._disturbed(),
        }

    def _disturbed(self) -> dict[str, str]:
        """HUD lines of the disturbances and limits that act: saturated agent-steps, wheels
        saturated (agent-substeps) and messages lost so far, the failed agents."""
        out = {}
        if "saturated" in self.events:
            out["saturated"] = f"{int(self.events['saturated'])} agent-steps"
        if "messages_lost" in self.events:
            out["messages lost"] = str(int(self.events["messages_lost"]))
        if "wheel_saturated" in self.events:
            out["wheels saturated"] = f"{int(self.events['wheel_saturated'])} agent-substeps"
        if self.failed.any():
            names = [self.setup.names[i] for i in np.flatnonzero(self.failed)]
            out["failed"] = ", ".join(names[:4]) + (" ..." if len(names) > 4 else "")
        return out

    def _write(self, image: np.ndarray) -> None:
        self.writer.append(image)
        if self.m == self.poster_index:
            self.poster = (image if self.writer.channels == "rgb"
                           else np.ascontiguousarray(image[:, :, ::-1]))
        self.m += 1


def write_png(path: str | Path, image: np.ndarray) -> None:
    """Write an (h, w, 3) uint8 RGB image as a PNG, atomically."""
    import imageio.v3 as iio
    with atomic_path(path) as tmp:
        iio.imwrite(tmp, image, extension=".png")


def open_video(stack: contextlib.ExitStack[bool | None], setup: Setup,
               path: str | Path) -> Frames:
    """The frames of ``setup``'s video into the MP4 ``path``; the renderer and the writer
    are closed by ``stack`` (the MP4 appears when it closes without an exception)."""
    w, h = setup.video.size
    size = (int(w), int(h))
    renderer = Renderer(scene(setup, target=True), size=size)
    stack.callback(renderer.close)
    writer = stack.enter_context(VideoWriter(path, fps=setup.video.fps, size=size,
                                             quality=setup.video.quality, channels="bgr"))
    return Frames(setup, renderer, writer)
