"""The run loop: control at dt, zero-order hold over the physics substeps, audit every step."""

from __future__ import annotations

import contextlib
import platform
import time
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from controllers.avoidance import mu3_bound
from controllers.composite import CompositeController
from controllers.laplacian import fit_formation
from sim.metrics import StepRecorder, settle_time
from sim.results import write_npz, write_summary
from sim.scenario import Scenario, Setup, load
from sim.video.frames import Frames, open_video, scene, write_png
from sim.world import AGENT_AGENT, Contact, World


class SimulationError(RuntimeError):
    """The state or the control became non-finite; the run stops, keeping its records."""


@dataclass
class Result:
    """What a run produced: the summary (as in summary.json), the sampled trajectory
    (as in trajectory.npz), pymunk's contacts and how the run ended."""

    setup: Setup
    summary: dict[str, Any]
    trajectory: dict[str, np.ndarray]
    contacts: list[Contact] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return bool(self.summary["passed"])

    @property
    def status(self) -> str:
        return str(self.summary["status"])


def resolve(scenario: str | Path | Scenario | Setup, seed: int | None = None) -> Setup:
    """A Setup from a path, a loaded Scenario or a Setup (``seed`` overrides the file's)."""
    if isinstance(scenario, Setup):
        if seed is not None and seed != scenario.seed:
            return scenario.scenario.build(seed=seed)
        return scenario
    if isinstance(scenario, str | Path):
        scenario = load(scenario)
    return scenario.build(seed=seed)


def run(scenario: str | Path | Scenario | Setup, *, seed: int | None = None,
        out: str | Path | None = None, video: str | Path | None = None,
        plot: str | Path | None = None, progress: bool = False) -> Result:
    """Simulate a scenario in pymunk under the composite law and audit it.

    Parameters
    ----------
    scenario : path, Scenario or Setup
    seed : int, optional
        Overrides the scenario's seed (reproduces one run of a sweep).
    out : path, optional
        Folder for ``summary.json`` and ``trajectory.npz`` (written atomically).
    video : path, optional
        MP4 to write (streamed, atomically; none is left behind if the run fails).
    plot : path, optional
        PNG of trajectories and metrics.
    progress : bool
        Show a progress bar (only when stdout is a terminal).

    Returns
    -------
    Result
        Partial when the state diverged (``status == "diverged"``) or on Ctrl-C
        (``"interrupted"``); what was recorded until then is kept and written.
    """
    setup = resolve(scenario, seed)
    wall0 = time.perf_counter()
    loop = _Loop(setup)
    status, reason = "completed", None
    try:
        with contextlib.ExitStack() as stack:
            frames = open_video(stack, setup, video) if video is not None else None
            loop.run(frames, progress)
        if frames is not None and frames.poster is not None:
            write_png(Path(video).with_suffix(".poster.png"), frames.poster)
    except SimulationError as exc:
        status, reason = "diverged", str(exc)
    except KeyboardInterrupt:
        status, reason = "interrupted", "interrupted by the user (Ctrl-C)"
    wall = time.perf_counter() - wall0
    traj = loop.trajectory()
    summary = _summary(setup, loop, traj, status, reason, wall)
    result = Result(setup, summary, traj, list(loop.world.contacts))
    if out is not None:
        out = Path(out)
        write_npz(out / "trajectory.npz", traj)
        write_summary(out / "summary.json", summary)
    if plot is not None and loop.rec.k > 1:
        from sim.plots import plot_run
        plot_run(plot, scene(setup), traj)
    if status == "interrupted":
        raise KeyboardInterrupt(result)
    return result


class _Loop:
    """State of one run: world, controller, recorders."""

    def __init__(self, setup: Setup) -> None:
        s = setup
        self.setup = s
        self.world = World(s.p0, s.phi0, s.v0, s.lengths, s.widths, s.masses, s.obstacles,
                           clearance_radius=s.clearance_radius)
        self.ctrl = CompositeController(
            s.law, s.gains, s.lengths, s.widths, s.obstacles, s.links,
            report_radius=s.clearance_radius, leader_kp=s.leader_kp, leader_kd=s.leader_kd)
        self.ctrl.reset(s.p_tilde0, s.v_tilde0)
        self.steps = round(s.duration / s.dt)
        self.stride = max(1, round(1.0 / (s.sample_hz * s.dt)))
        n = s.law.n
        self.rec = StepRecorder(self.steps + 1, n, s.links, s.gains.R_a, s.gains.R_m)
        m = self.steps // self.stride + 2  # every stride-th step, and the last
        self.samples = 0
        self.traj = {"t": np.full(m, np.nan), "phi": np.zeros((m, n))}
        for key in ("p", "v", "p_tilde", "v_tilde", "u"):
            self.traj[key] = np.zeros((m, n), complex)

    def leader_ref(self, t: float) -> tuple[np.ndarray, ...] | None:
        if not self.setup.leaders:
            return None
        refs = [traj.reference(t) for _, traj in self.setup.leaders]
        return tuple(np.array([r[q] for r in refs], complex) for q in range(3))

    def run(self, frames: Frames | None, progress: bool) -> None:
        s, world, ctrl, rec = self.setup, self.world, self.ctrl, self.rec
        bar = _progress(self.steps, s.name) if progress else None
        try:
            for k in range(self.steps + 1):
                t = k * s.dt
                p, phi, v = world.state()
                _check_finite(t, "state", p, phi, v)
                pt, vt = ctrl.p_tilde, ctrl.v_tilde
                a, diag = ctrl.step(p, phi, v, s.dt, self.leader_ref(t))
                _check_finite(t, "control", a)
                # Every step: pymunk's clearance of every close pair, compared with the
                # controllers' geometry.
                rec.record(t, p, v, a, diag, world.clearance(p, phi), s.dt)
                if k % self.stride == 0 or k == self.steps:
                    self._sample(t, p, phi, v, pt, vt, a)
                if frames is not None:
                    frames.advance(t, p, phi, diag, world, rec)
                if k < self.steps:
                    world.step(a, s.dt, s.substeps)
                if bar is not None:
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()

    def _sample(self, t: float, p: np.ndarray, phi: np.ndarray, v: np.ndarray,
                pt: np.ndarray, vt: np.ndarray, a: np.ndarray) -> None:
        m, tr = self.samples, self.traj
        tr["t"][m] = t
        tr["p"][m], tr["phi"][m], tr["v"][m] = p, phi, v
        tr["p_tilde"][m], tr["v_tilde"][m], tr["u"][m] = pt, vt, a
        self.samples += 1

    def trajectory(self) -> dict[str, np.ndarray]:
        m = self.samples
        out = {k: x[:m] for k, x in self.traj.items()}
        out["formation_error"] = np.asarray(fit_formation(out["p"], self.setup.law.beta)[2])
        out.update(self.rec.trimmed())
        c = self.world.contacts
        out["contact_t"] = np.array([x.t for x in c], float)
        out["contact_kind"] = np.array([x.kind for x in c], np.int64)
        out["contact_i"] = np.array([x.i for x in c], np.int64)
        out["contact_j"] = np.array([x.j for x in c], np.int64)
        out["contact_point"] = np.array([x.point for x in c], complex)
        s = self.setup
        out["lengths"], out["widths"] = s.lengths, s.widths
        out["beta"], out["links"], out["sensing"] = s.law.beta, s.links, s.law.sensing
        out["obstacles_c"], out["obstacles_phi"] = s.obstacles.c, s.obstacles.phi
        out["obstacles_l"], out["obstacles_w"] = s.obstacles.l, s.obstacles.w
        return out


def _check_finite(t: float, what: str, *arrays: np.ndarray) -> None:
    for x in arrays:
        bad = np.flatnonzero(~np.isfinite(x))
        if len(bad):
            raise SimulationError(
                f"non-finite {what} at t = {t:.4f} s for agent {int(bad[0])} "
                f"({len(bad)} value(s)); the run stopped and kept what it recorded. "
                "Try a smaller timing.dt, more timing.substeps, or a larger gains.eps.")


def _progress(total: int, name: str) -> Any:
    import sys
    if not sys.stdout.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total + 1, desc=name, unit="step", leave=False)


# ---------------------------------------------------------------- summary -------------------


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("rectform", "numpy", "scipy", "pymunk", "pydantic", "pygame-ce", "imageio"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def _summary(s: Setup, loop: _Loop, traj: dict[str, np.ndarray], status: str,
             reason: str | None, wall: float) -> dict[str, Any]:
    rec, g, law = loop.rec, s.gains, s.law
    series = rec.trimmed()
    contacts = loop.world.contacts
    n_steps = rec.k
    final_p = traj["p"][-1] if len(traj["p"]) else s.p0
    w1, _, final_err = fit_formation(final_p, law.beta)
    tol = s.expect.settle_tolerance
    settle = settle_time(traj["t"], traj["formation_error"], tol) if len(traj["t"]) else None
    duration = float(series["tc"][-1]) if n_steps else 0.0
    v_final = traj["v"][-1] if len(traj["v"]) else s.v0
    worst = rec.worst_entry
    lost_pairs = s.links[rec.lost].tolist()
    summary: dict[str, Any] = {
        "scenario": s.name,
        "source": s.source,
        "seed": s.seed,
        "status": status,
        "reason": reason,
        "versions": _versions(),
        "parameters": {
            "n": law.n, "mode": "leader-follower" if len(law.leaders) else "leaderless",
            "leaders": law.leaders, "alpha": law.alpha, "alpha_bound": law.alpha_bound,
            "r_a": g.r_a, "R_a": g.R_a, "mu1": g.mu1, "mu3": g.mu3,
            "r_m": g.r_m, "R_m": g.R_m, "mu2": g.mu2, "mu4": g.mu4,
            "eps": g.eps, "delta": g.delta, "avoidance": g.avoidance,
            "maintenance": g.maintenance, "dt": s.dt, "substeps": s.substeps,
            "duration": s.duration, "clearance_radius": s.clearance_radius,
            "sensing_edges": len(law.sensing), "maintained_links": len(s.links),
            "obstacles": len(s.obstacles),
        },
        "collision_free": status == "completed" and not contacts,
        "contact_count": len(contacts),
        "contacts": [{"t": c.t, "kind": "agent-agent" if c.kind == AGENT_AGENT
                      else "agent-obstacle", "i": c.i, "j": c.j, "point": c.point,
                      "depth": c.depth} for c in contacts[:1000]],
        "min_clearance": {
            "agents": {"controllers": _nanmin(series["min_clear_agents"]),
                       "pymunk": _nanmin(series["pm_clear_agents"])},
            "obstacles": {"controllers": _nanmin(series["min_clear_obstacles"]),
                          "pymunk": _nanmin(series["pm_clear_obstacles"])},
            "audit_radius": s.clearance_radius,
            "max_disagreement": _nanmax(series["audit_gap"]),
            "pairs_compared": rec.audit_pairs,
        },
        "links": {"max_distance": _nanmax(series["max_link_d"]), "R_m": g.R_m,
                  "lost": len(lost_pairs), "lost_pairs": lost_pairs},
        "formation": {
            "final_error": float(final_err), "w1": complex(w1), "abs_w1": abs(complex(w1)),
            "arg_w1": float(np.angle(w1)), "settle_time": settle, "settle_tolerance": tol,
            "velocity_consensus_error": float(np.max(np.abs(v_final - v_final.mean()))),
        },
        "entry_speed": {
            "worst_agents": worst, "worst_obstacles": rec.worst_entry_obstacle,
            "mu3": g.mu3,
            "mu3_bound": mu3_bound(max(worst, rec.worst_entry_obstacle), g.r_a, g.R_a),
        },
        "chattering": {"mean": float(rec.tv.mean()) / max(duration, 1e-12),
                       "max": float(rec.tv.max(initial=0.0)) / max(duration, 1e-12)},
        "control_effort": rec.effort,
        "barrier_violations": {"avoidance": rec.avoid_violations,
                               "maintenance": rec.maint_violations},
        "steps": n_steps,
        "wall_time": wall,
    }
    summary["expectations"] = evaluate(s.expect, summary)
    summary["passed"] = status == "completed" and all(
        e["passed"] for e in summary["expectations"])
    return summary


def _nanmin(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(x.min()) if len(x) else None


def _nanmax(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(x.max()) if len(x) else None


def evaluate(expect: Any, summary: dict[str, Any]) -> list[dict[str, Any]]:
    """Check each expectation of the scenario's ``expect:`` block against the summary."""
    settle = summary["formation"]["settle_time"]
    observed = {
        "collision_free": summary["collision_free"],
        "connectivity_maintained": summary["links"]["lost"] == 0,
        "formation_error_below": summary["formation"]["final_error"],
        "settle_time_below": settle,
        "contacts_at_least": summary["contact_count"],
        "links_lost_at_least": summary["links"]["lost"],
    }
    checks = {
        "collision_free": lambda want, got: got == want,
        "connectivity_maintained": lambda want, got: got == want,
        "formation_error_below": lambda want, got: got < want,
        "settle_time_below": lambda want, got: got is not None and got < want,
        "contacts_at_least": lambda want, got: got >= want,
        "links_lost_at_least": lambda want, got: got >= want,
    }
    out = []
    for name, check in checks.items():
        want = getattr(expect, name, None)
        if want is None:
            continue
        got = observed[name]
        out.append({"name": name, "expected": want, "observed": got,
                    "passed": bool(check(want, got))})
    return out


__all__ = ["Result", "SimulationError", "evaluate", "resolve", "run", "scene"]
