"""Video frames of a run: exact times m / fps, interpolated between control steps.

The run loop hands every control step to :meth:`Frames.advance`, which makes the
:class:`~sim.video.scene.Frame` s that fall due; :meth:`Frames.record` is the run's
:class:`~sim.video.record.FrameRecord`, which :func:`sim.video.movie.draw_record` draws.
"""

from __future__ import annotations

import contextlib
from typing import TYPE_CHECKING

import numpy as np

from controllers.avoidance import mu3_bound
from controllers.laplacian import FormationFit
from sim.core.info import StepInfo
from sim.diagnose.prediction import final_formation, predict
from sim.scenario import Setup
from sim.scenario.dynamics import limits
from sim.video.record import FrameRecord
from sim.video.scene import Frame, Scene

if TYPE_CHECKING:
    from sim.record.metrics import StepRecorder

__all__ = ["Frames", "scene", "stall_alert"]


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

    The HUD's figures so far (clearance, links lost, peak speed, worst entry, disturbance
    events) are the step recorder's (:class:`~sim.record.metrics.StepRecorder`), read at
    the frames' times; ``frames`` are those made so far.
    """

    def __init__(self, setup: Setup) -> None:
        self.setup = setup
        self.scene = scene(setup, target=True)
        self.fps = setup.video.fps
        self.count = int(np.floor(setup.duration * self.fps + 1e-9))
        self.frames: list[Frame] = []
        self.prev: tuple[float, np.ndarray, np.ndarray] | None = None
        self.contacts = 0  # pymunk's, so far
        self.min_clear = np.inf  # pymunk's, agents and obstacles, so far
        self._pending: list[complex] = []  # contact points not yet shown
        self._fit = FormationFit(setup.law.beta)
        self.wheel_saturated: int | None = None

    def advance(self, info: StepInfo, recorder: StepRecorder,
                wheel_saturated: int | None = None) -> None:
        """The control step ``info``, once ``recorder`` has recorded it: make every frame
        due by its time, interpolating from the previous step. ``wheel_saturated`` is the
        agent-substeps so far in which differential-drive wheels were scaled to their limit
        (summary.json's ``dynamics.wheel_saturated``; None: not a differential-drive run)."""
        self.wheel_saturated = wheel_saturated
        t, p, phi = info.t, info.p, info.phi
        k = recorder.k - 1  # this step's column of the recorder's series
        self.min_clear = min(self.min_clear, recorder.data["pm_clear_agents"][k],
                             recorder.data["pm_clear_obstacles"][k])
        self.contacts += len(info.contacts)
        self._pending.extend(c.point for c in info.contacts)
        while len(self.frames) < self.count and len(self.frames) / self.fps <= t + 1e-9:
            tf = len(self.frames) / self.fps
            if self.prev is None or t == self.prev[0]:
                pf, phif = p, phi
            else:
                t0, p0, phi0 = self.prev
                w = (tf - t0) / (t - t0)
                pf, phif = p0 + w * (p - p0), phi0 + w * (phi - phi0)
            w1, w2, err = self._fit(pf)
            self.frames.append(Frame(
                t=tf, p=pf, phi=phif, link_d=info.observation.near.link_d,
                avoid_active=info.report.active, contacts=np.array(self._pending, complex),
                hud=self._hud(err, recorder, info.failed),
                alert=None if info.stalled_since is None else stall_alert(info.stalled_since),
                failed=info.failed, deviation=np.abs(pf - (w1 * self.setup.law.beta + w2))))
            self._pending = []  # a contact flashes once, in the first frame after it
        self.prev = (t, p, phi)

    def record(self) -> FrameRecord:
        """The frames made so far with the scene and the scenario's video settings."""
        v = self.setup.video
        w, h = v.size
        return FrameRecord(scene=self.scene, frames=self.frames, fps=self.fps,
                           size=(int(w), int(h)), quality=v.quality, count=self.count)

    def _hud(self, error: np.ndarray, recorder: StepRecorder,
             failed: np.ndarray) -> dict[str, str]:
        """The HUD lines of a frame with formation error ``error``: the figures of the run's
        table so far (peak speed; the mu3 the worst entry into R_a needed, v^2 / (4 (R_a -
        r_a)), beside the one set)."""
        g = self.setup.gains
        entry = max(recorder.worst_entry, recorder.worst_entry_obstacle)
        return {
            "formation error": f"{float(error):.3g}",
            "min clearance": (f"{self.min_clear:.3f} m" if np.isfinite(self.min_clear)
                              else f"> {self.setup.clearance_radius:g} m"),
            "contacts": str(self.contacts),
            "links lost": str(int(recorder.lost.sum())),
            "peak speed": f"{recorder.peak_speed['value']:.2f} m/s",
            "mu3 needed / set": f"{mu3_bound(entry, g.r_a, g.R_a):.3g} / {g.mu3:g}",
            **self._disturbed(recorder, failed),
        }

    def _disturbed(self, recorder: StepRecorder, failed: np.ndarray) -> dict[str, str]:
        """HUD lines of the disturbances and limits that act: saturated agent-steps, wheels
        saturated (agent-substeps) and messages lost so far (the recorder's per-step series,
        summed), the failed agents."""
        out = {}
        events = {key: int(series[: recorder.k].sum())
                  for key, series in recorder.events.items()}
        if "saturated" in events:
            out["saturated"] = f"{events['saturated']} agent-steps"
        if "messages_lost" in events:
            out["messages lost"] = str(events["messages_lost"])
        if self.wheel_saturated is not None:
            out["wheels saturated"] = f"{self.wheel_saturated} agent-substeps"
        if failed.any():
            names = [self.setup.names[i] for i in np.flatnonzero(failed)]
            out["failed"] = ", ".join(names[:4]) + (" ..." if len(names) > 4 else "")
        return out
