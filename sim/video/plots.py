"""The plots a control paper would print, one PNG per run, beside its MP4.

matplotlib is imported inside :func:`plot_run` through ``matplotlib.figure.Figure`` with the
Agg canvas (no pyplot, no global state, no display), so ``import sim.video.plots`` stays
cheap.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.core.io import atomic_path
from sim.video.scene import Scene
from sim.video.shapes import box_body

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["plot_run", "wheel_speeds"]

_KIND = {0: ("agent-agent contact", "#d62728"), 1: ("agent-obstacle contact", "#9467bd")}


def _box(c: complex, phi: float, length: float, w: float) -> np.ndarray:
    """(4, 2) x, y corners of the box (length, w) at centre c, heading phi."""
    z = c + np.exp(1j * phi) * box_body(length, w)
    return np.stack([z.real, z.imag], 1)


def _series(traj: Mapping[str, np.ndarray], key: str, size: int) -> np.ndarray:
    v = traj.get(key)
    if v is None:
        return np.full(size, np.nan)
    v = np.asarray(v, float).reshape(-1)
    return v if v.size == size else np.full(size, np.nan)


def wheel_speeds(traj: Mapping[str, np.ndarray], wheels: Mapping[str, np.ndarray]
                 ) -> np.ndarray:
    """(T, n) each agent's faster wheel, ``max |v +- omega b / 2| / r`` (rad/s), at the
    samples of ``traj`` ("v" complex, "phi", "omega"), with ``wheels`` the per-agent
    ``wheel_radius`` and ``wheel_base`` (:func:`sim.scenario.dynamics.limits`); ``v`` is
    the forward speed, the velocity along the heading."""
    v = np.asarray(traj["v"], complex)
    fwd = (np.exp(-1j * np.asarray(traj["phi"], float)) * v).real
    half = 0.5 * np.asarray(traj["omega"], float) * wheels["wheel_base"]
    return np.maximum(np.abs(fwd + half), np.abs(fwd - half)) / wheels["wheel_radius"]


def plot_run(path: str | os.PathLike[str], scene: Scene, traj: Mapping[str, np.ndarray],
             *, stalls: Sequence[Mapping[str, Any]] = (),
             wheels: Mapping[str, np.ndarray] | None = None, dpi: int = 110) -> None:
    """Write one PNG: trajectories with start/end poses, clearance, link distance and
    formation error vs t, with contacts marked on the time axes, ``stalls`` (each with
    ``start`` and ``end``, as in summary.json) shaded on the formation error, and the steps
    with a saturated actuator or a lost message (``event_saturated``,
    ``event_messages_lost``) marked along its top. For differential-drive robots
    (``wheels``: the per-agent ``wheel_radius``, ``wheel_base`` and ``max_wheel_speed`` of
    :func:`sim.scenario.dynamics.limits`, and "v", "omega" in ``traj``) two more time axes:
    each agent's faster wheel against its limit, and the headings.

    ``traj`` keys: "t" (T,), "p" (T, n) complex, "phi" (T, n); "tc" (S,),
    "min_clear_agents", "min_clear_obstacles", "max_link_d" (S,); "formation_error" (T,),
    on the sample times "t";
    "contact_t" (k,), "contact_kind" (k,) (0 agent-agent, 1 agent-obstacle). Missing
    series, k = 0, no obstacles and no links are all fine.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    t = np.asarray(traj["t"], float).reshape(-1)
    p = np.asarray(traj["p"], complex).reshape(t.size, -1)
    phi = np.asarray(traj["phi"], float).reshape(p.shape)
    tc = np.asarray(traj.get("tc", np.zeros(0)), float).reshape(-1)
    S = tc.size
    ct = np.asarray(traj.get("contact_t", np.zeros(0)), float).reshape(-1)
    ck = np.asarray(traj.get("contact_kind", np.zeros(ct.size)), int).reshape(-1)
    if ck.size != ct.size:
        ck = np.zeros(ct.size, int)

    drive = wheels is not None and "omega" in traj and "v" in traj
    rows = 5 if drive else 3
    fig = Figure(figsize=(14.0, 7.6 + 2.4 * (rows - 3)), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(rows, 2, width_ratios=[1.25, 1.0])
    ax_xy = fig.add_subplot(gs[:, 0])
    ax_c = fig.add_subplot(gs[0, 1])
    ax_l = fig.add_subplot(gs[1, 1], sharex=ax_c)
    ax_f = fig.add_subplot(gs[2, 1], sharex=ax_c)
    time_axes = [ax_c, ax_l, ax_f]
    if drive:
        assert wheels is not None
        ax_w = fig.add_subplot(gs[3, 1], sharex=ax_c)
        ax_h = fig.add_subplot(gs[4, 1], sharex=ax_c)
        _wheels(ax_w, scene, t, wheel_speeds({**traj, "phi": phi}, wheels),
                np.asarray(wheels["max_wheel_speed"], float))
        _headings(ax_h, scene, t, phi)
        time_axes += [ax_w, ax_h]
    n_contacts = ", ".join(f"{(ck == k).sum()} {_KIND[k][0].split()[0]}" for k in (0, 1)
                           if (ck == k).any()) or "none"
    fig.suptitle(f"{scene.name}: t = 0 .. {t[-1] if t.size else 0:g} s, {p.shape[1]} agents, "
                 f"contacts: {n_contacts}", fontsize=13)

    _trajectories(ax_xy, scene, t, p, phi)
    _clearance(ax_c, scene, tc, _series(traj, "min_clear_agents", S),
               _series(traj, "min_clear_obstacles", S))
    _link_distance(ax_l, scene, tc, _series(traj, "max_link_d", S))
    _formation_error(ax_f, t, _series(traj, "formation_error", t.size))
    for k, stall in enumerate(stalls):
        ax_f.axvspan(float(stall["start"]), float(stall["end"]), color="C3", alpha=0.15,
                     lw=0, label="stall" if k == 0 else None)
    _event_rugs(ax_f, tc, traj)
    _contact_rugs(tuple(time_axes), ct, ck)
    if tc.size:
        ax_c.set_xlim(float(tc.min()), float(max(tc.max(), tc.min() + 1e-9)))
    elif t.size:
        ax_c.set_xlim(float(t.min()), float(max(t.max(), t.min() + 1e-9)))
    for ax in time_axes[:-1]:
        ax.tick_params(labelbottom=False)
        ax.set_xlabel("")

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)


#: Above this many agents the trajectory panel draws the paths and the end poses only, in
#: two collections (one artist per agent and pose takes minutes at 10,000 agents).
PLOT_DETAIL_MAX = 500


def _trajectories(ax: Axes, scene: Scene, t: np.ndarray, p: np.ndarray,
                  phi: np.ndarray) -> None:
    """Obstacles, each agent's path, a few faint snapshots, start (dashed) and end
    (filled) poses, the maintained links at the end (a swarm: paths and end poses)."""
    from matplotlib.patches import Polygon

    n = p.shape[1]
    cols = np.asarray(scene.colours, float).reshape(-1, 3) / 255.0
    for k in range(scene.obstacles_c.size):
        ax.add_patch(Polygon(_box(scene.obstacles_c[k], scene.obstacles_phi[k],
                                  scene.obstacles_l[k], scene.obstacles_w[k]),
                             closed=True, fc="0.55", ec="0.3", lw=0.8, zorder=2))
    swarm = n > PLOT_DETAIL_MAX
    if t.size and swarm:  # paths and end poses in two collections, no snapshots or links
        from matplotlib.collections import LineCollection, PolyCollection

        rgb = np.array([cols[i] if i < len(cols) else (0.2, 0.2, 0.2) for i in range(n)])
        paths = list(np.stack([p.real.T, p.imag.T], axis=-1))  # n paths of (T, 2)
        ax.add_collection(LineCollection(paths, colors=rgb, linewidths=0.5, zorder=3))
        ends = [_box(p[-1, i], phi[-1, i], scene.lengths[i], scene.widths[i])
                for i in range(n)]
        ax.add_collection(PolyCollection(ends, facecolors=rgb, edgecolors="none", zorder=5))
    elif t.size:
        if scene.links.size:  # maintained links at the end pose
            ends_i, ends_j = scene.links[:, 0], scene.links[:, 1]
            for a, b in zip(p[-1, ends_i], p[-1, ends_j], strict=True):
                ax.plot([a.real, b.real], [a.imag, b.imag], color="0.6", lw=0.7,
                        ls="--", zorder=1)
        # a few faint intermediate snapshots, then start (hollow) and end (filled) poses
        snaps = np.unique(np.linspace(0, t.size - 1, 6).round().astype(int))[1:-1]
        for i in range(n):
            c = cols[i] if i < len(cols) else (0.2, 0.2, 0.2)
            ax.plot(p[:, i].real, p[:, i].imag, color=c, lw=1.3, zorder=3)
            ln, wd = scene.lengths[i], scene.widths[i]
            for s in snaps:
                ax.add_patch(Polygon(_box(p[s, i], phi[s, i], ln, wd), closed=True,
                                     fc="none", ec=c, lw=0.6, alpha=0.35, zorder=3))
            ax.add_patch(Polygon(_box(p[0, i], phi[0, i], ln, wd), closed=True,
                                 fc="none", ec=c, lw=1.2, ls="--", zorder=4))
            ax.add_patch(Polygon(_box(p[-1, i], phi[-1, i], ln, wd), closed=True,
                                 fc=c, ec="k", lw=0.8, alpha=0.9, zorder=5))
            head = p[-1, i] + np.exp(1j * phi[-1, i]) * np.array([0.0, 0.5 * ln])
            ax.plot(head.real, head.imag, color="w", lw=1.2, zorder=6)
    if not swarm:
        ax.plot([], [], color="0.3", ls="--", lw=1.2, label="start pose")
    ax.add_patch(Polygon(np.zeros((4, 2)), fc="0.5", ec="k", label="end pose (heading)"))
    if scene.obstacles_c.size:
        ax.add_patch(Polygon(np.zeros((4, 2)), fc="0.55", ec="0.3", label="obstacle"))
    if scene.links.size and t.size and not swarm:
        ax.plot([], [], color="0.6", ls="--", lw=0.7, label="maintained link (end)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("trajectories (faint boxes: snapshots)")
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(loc="best", fontsize=8, framealpha=0.85)
    if t.size:  # make sure poses and obstacles are in view
        pts = [p.reshape(-1)]
        if scene.obstacles_c.size:
            pts.append(scene.obstacles_c)
        z = np.concatenate(pts)
        pad = float(np.max(np.hypot(scene.lengths, scene.widths), initial=1.0))
        ax.update_datalim(np.stack([[z.real.min() - pad, z.imag.min() - pad],
                                    [z.real.max() + pad, z.imag.max() + pad]]))
        ax.autoscale_view()


def _empty(ax: Axes, msg: str) -> None:
    """A grey note on an axes with nothing to plot."""
    ax.text(0.5, 0.75, msg, transform=ax.transAxes, ha="center", va="center", color="0.4")


def _clearance(ax: Axes, scene: Scene, tc: np.ndarray, clear_a: np.ndarray,
               clear_o: np.ndarray) -> None:
    """Minimum clearance of agent pairs and agent-obstacle pairs, r_a and R_a marked."""
    if np.isfinite(clear_a).any():
        ax.plot(tc, clear_a, lw=1.2, color="C0", label="min clearance, agent pairs")
    if np.isfinite(clear_o).any():
        ax.plot(tc, clear_o, lw=1.2, color="C1", label="min clearance, agent-obstacle")
    ax.axhline(scene.r_a, color="#d62728", ls="--", lw=1, label=f"r_a = {scene.r_a:g} m")
    ax.axhline(scene.R_a, color="#ff7f0e", ls=":", lw=1.2, label=f"R_a = {scene.R_a:g} m")
    ax.axhline(0.0, color="k", lw=0.6)
    finite = np.concatenate([clear_a[np.isfinite(clear_a)], clear_o[np.isfinite(clear_o)]])
    if finite.size:
        lo, hi = float(finite.min()), float(finite.max())
        top = max(hi, scene.R_a) * 1.08
        if hi > 8 * scene.R_a and lo < 4 * scene.R_a:  # keep the r_a .. R_a band readable
            top = 8 * scene.R_a
        ax.set_ylim(min(0.0, lo) - 0.05 * top, top)
    else:
        _empty(ax, "no pair within the clearance audit radius")
        ax.set_ylim(-0.05 * scene.R_a, 2 * scene.R_a)
    ax.set_ylabel("clearance d [m]")
    ax.set_title("minimum clearance (signed distance; < 0 = overlap)")


def _link_distance(ax: Axes, scene: Scene, tc: np.ndarray, link_d: np.ndarray) -> None:
    """The largest maintained-link distance, r_m and R_m marked."""
    if scene.links.size and np.isfinite(link_d).any():
        ax.plot(tc, link_d, lw=1.2, color="C2", label="max maintained-link d")
        ax.axhline(scene.r_m, color="#2ca02c", ls=":", lw=1.2, label=f"r_m = {scene.r_m:g} m")
        ax.axhline(scene.R_m, color="#d62728", ls="--", lw=1, label=f"R_m = {scene.R_m:g} m")
        ax.set_ylim(0, max(np.nanmax(link_d), scene.R_m) * 1.1)
    else:
        _empty(ax, "no maintained links")
    ax.set_ylabel("link distance d [m]")
    ax.set_title("maximum maintained-link distance")


def _formation_error(ax: Axes, t: np.ndarray, ferr: np.ndarray) -> None:
    """The formation error, log scale."""
    fe = np.where(ferr > 0, ferr, np.nan)
    if np.isfinite(fe).any():
        ax.semilogy(t, fe, lw=1.2, color="C4", label="formation error")
    else:
        _empty(ax, "formation error = 0 throughout" if (ferr == 0).any()
               else "no formation error samples")
        ax.set_yscale("log")
    ax.set_ylabel("formation error")
    ax.set_xlabel("t [s]")
    ax.set_title("formation error |p - Pi p| / |Pi p - mean(p) 1| (log)")


def _agent_colours(scene: Scene, n: int) -> np.ndarray:
    cols = np.asarray(scene.colours, float).reshape(-1, 3) / 255.0
    return np.array([cols[i] if i < len(cols) else (0.2, 0.2, 0.2) for i in range(n)])


def _wheels(ax: Axes, scene: Scene, t: np.ndarray, speed: np.ndarray,
            limit: np.ndarray) -> None:
    """Each agent's faster wheel (rad/s) and the wheels' limit (one dashed line per
    distinct limit)."""
    cols = _agent_colours(scene, speed.shape[1])
    for i in range(speed.shape[1]):
        ax.plot(t, speed[:, i], lw=0.9, color=cols[i])
    for k, lim in enumerate(np.unique(limit[np.isfinite(limit)])):
        ax.axhline(lim, color="#d62728", ls="--", lw=1,
                   label=f"max_wheel_speed = {lim:g} rad/s" if k < 3 else None)
    top = max(float(np.nanmax(speed, initial=0.0)), float(np.max(limit, initial=0.0)))
    ax.set_ylim(0.0, 1.08 * top if top > 0 else 1.0)
    ax.set_ylabel("wheel speed [rad/s]")
    ax.set_title("faster wheel of each robot |v +- omega b / 2| / r")


def _headings(ax: Axes, scene: Scene, t: np.ndarray, phi: np.ndarray) -> None:
    """Each agent's heading, unwrapped (rad)."""
    cols = _agent_colours(scene, phi.shape[1])
    un = np.unwrap(phi, axis=0) if phi.size else phi
    for i in range(phi.shape[1]):
        ax.plot(t, un[:, i], lw=0.9, color=cols[i])
    ax.set_ylabel("heading [rad]")
    ax.set_xlabel("t [s]")
    ax.set_title("heading of each robot (unwrapped)")


#: Disturbance events marked along the top of the formation error axis, when recorded.
_EVENTS = {"event_saturated": ("actuation saturated", "C1"),
           "event_messages_lost": ("messages lost", "C9")}


def _event_rugs(ax: Axes, tc: np.ndarray, traj: Mapping[str, np.ndarray]) -> None:
    """The control steps in which an actuator saturated or a message was lost, as rugs
    along the top of ``ax`` (only for the disturbances a run had)."""
    from matplotlib.transforms import blended_transform_factory

    tr = blended_transform_factory(ax.transData, ax.transAxes)
    for k, (key, (label, col)) in enumerate(_EVENTS.items()):
        if key in traj:
            hit = tc[_series(traj, key, tc.size) > 0]
            if hit.size:
                top = 1.0 - 0.07 * k
                ax.vlines(hit, top - 0.06, top, transform=tr, color=col, lw=0.8,
                          alpha=0.7, label=label)


def _contact_rugs(axes: tuple[Axes, ...], ct: np.ndarray, ck: np.ndarray) -> None:
    """Contacts as a rug along the bottom of every time axis (labelled on the first), then
    each axis' grid and legend."""
    from matplotlib.transforms import blended_transform_factory

    for ax in axes:
        tr = blended_transform_factory(ax.transData, ax.transAxes)
        for k, (label, col) in _KIND.items():
            sel = ct[ck == k]
            if sel.size:
                # "" is vlines' default: no legend entry
                ax.vlines(sel, 0.0, 0.12, transform=tr, color=col, lw=1.0, alpha=0.8,
                          label=label if ax is axes[0] else "")
        ax.grid(True, lw=0.4, alpha=0.5)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=7.5, framealpha=0.8)
