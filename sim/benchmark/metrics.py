"""The metrics of one benchmark episode, from its run's typed summary and trajectory.

Every figure comes from what a run already records (:class:`sim.core.summary.Summary` and
the arrays of ``trajectory.npz``); the benchmark adds no recorder field. Where an episode
names its healthy agents (the ``harsh`` tier's faults), the formation error, the contacts and
the lost links are those of the healthy agents: a broken robot cannot be asked to form.

An episode succeeds when its run completed, the formation error of the healthy agents fell
below the family's tolerance and stayed there by the time limit, no healthy agent touched
anything, and no maintained link between healthy agents was lost.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from controllers.laplacian import FormationFit
from sim.batch.rows import row_from_summary
from sim.core.summary import Summary
from sim.record.metrics import settle_time
from sim.world.space import AGENT_AGENT

__all__ = ["METRIC_KEYS", "SOLVER_COUNTS", "episode_metrics", "error_metrics",
           "solver_failures"]

#: The metrics of an episode, in the order ``episodes.jsonl`` holds them.
METRIC_KEYS = ("success", "status", "reason", "formed", "time_to_form", "final_error",
               "min_clearance", "contacts", "first_contact_cause", "links_lost",
               "control_effort", "path_ratio", "max_jerk", "solver_failures", "wall_time")
#: Counts of a controller's report that are bookkeeping of a QP filter, not failures of it
#: (every other ``qp_*`` count is a solve that ended without an optimal point).
SOLVER_COUNTS = frozenset({"qp_filtered", "qp_active", "qp_solved", "qp_braked"})


def _finite(x: Any) -> float | None:
    if x is None or isinstance(x, str):
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def solver_failures(counts: Mapping[str, int]) -> int:
    """QP solves without an optimal point: every ``qp_*`` count of the controller's report
    but the bookkeeping of :data:`SOLVER_COUNTS` (0 for controllers that solve none)."""
    return int(sum(v for k, v in counts.items()
                   if k.startswith("qp_") and k not in SOLVER_COUNTS))


def _healthy(healthy: Sequence[int] | None, n: int) -> np.ndarray:
    """The mask of healthy agents (all when the episode names none)."""
    mask = np.zeros(n, bool) if healthy is not None else np.ones(n, bool)
    if healthy is not None:
        mask[list(healthy)] = True
    return mask


def _error_series(traj: Mapping[str, np.ndarray], mask: np.ndarray) -> np.ndarray:
    """The formation error of the healthy agents at each sample (the run's own series when
    every agent is healthy)."""
    if mask.all():
        return np.asarray(traj["formation_error"], float)
    beta = np.asarray(traj["beta"])[mask]
    return np.asarray(FormationFit(beta)(np.asarray(traj["p"])[:, mask])[2], float)


def _path_ratio(p: np.ndarray, mask: np.ndarray) -> float | None:
    """Path length over straight-line length, summed over the healthy agents (None when
    they end where they began)."""
    q = p[:, mask]
    if len(q) < 2:
        return None
    path = float(np.abs(np.diff(q, axis=0)).sum())
    line = float(np.abs(q[-1] - q[0]).sum())
    return path / line if line > 1e-9 else None


def _max_jerk(t: np.ndarray, u: np.ndarray) -> float | None:
    """The largest rate of change of a command (m/s^3), between consecutive samples."""
    if len(t) < 2:
        return None
    dt = np.diff(t)[:, None]
    return float((np.abs(np.diff(u, axis=0)) / dt).max(initial=0.0))


def _first_cause(summary: Summary, mask: np.ndarray) -> str | None:
    """What preceded the first contact of a healthy agent (:mod:`sim.record.causes`)."""
    for ev in summary["failures"]["first"]:
        if ev["kind"] != "contact":
            continue
        i, j = ev["pair"]
        if mask[i] or (not ev["obstacle"] and mask[j]):
            return ", ".join(ev["causes"])
    return None


def episode_metrics(summary: Summary, traj: Mapping[str, np.ndarray], *, tolerance: float,
                    time_limit: float, healthy: Sequence[int] | None = None,
                    judge_after: float | None = None) -> dict[str, Any]:
    """The :data:`METRIC_KEYS` of one episode's run.

    Parameters
    ----------
    summary : Summary
        The run's summary.
    traj : Mapping
        Its trajectory (``t``, ``p``, ``u``, ``beta``, ``formation_error``, ``contact_*``).
    tolerance : float
        The family's formation-error tolerance.
    time_limit : float
        Seconds by which the formation must have been reached.
    healthy : sequence of int, optional
        The agents that count (default: all).
    judge_after : float, optional
        The formation is judged from this time on (s; the corridor's, once past the gap).

    Returns
    -------
    dict
        ``success`` (bool), ``status`` (the run's), ``reason``, ``formed`` (the error of the
        healthy agents below ``tolerance`` from ``time_to_form`` on, at most ``time_limit``),
        ``time_to_form`` (s, None when never), ``final_error``, ``min_clearance`` (pymunk's,
        agents and obstacles), ``contacts`` and ``links_lost`` (those of healthy agents),
        ``first_contact_cause``, ``control_effort`` (the summary's integral of the fleet's
        mean ``|u|^2``), ``path_ratio``, ``max_jerk``, ``solver_failures``, ``wall_time``.
    """
    row = row_from_summary(0, 0, summary)
    n = int(summary["parameters"]["n"])
    mask = _healthy(healthy, n)
    t = np.asarray(traj["t"], float)
    err = _error_series(traj, mask)
    judged = t >= (judge_after or 0.0)
    t_form = settle_time(t[judged], err[judged], tolerance) if judged.any() else None
    formed = t_form is not None and t_form <= time_limit
    ci, cj = np.asarray(traj["contact_i"]), np.asarray(traj["contact_j"])
    kind = np.asarray(traj["contact_kind"])
    agent_pair = kind == AGENT_AGENT
    touched = mask[ci] | (agent_pair & mask[np.where(agent_pair, cj, 0)])
    contacts = int(touched.sum())
    lost = sum(1 for i, j in summary["links"]["lost_pairs"] if mask[i] and mask[j])
    completed = summary["status"] == "completed"
    ctl = summary["controller"]
    return {
        "success": bool(completed and formed and contacts == 0 and lost == 0),
        "status": str(summary["status"]),
        "reason": row["reason"],
        "formed": bool(formed),
        "time_to_form": t_form,
        "final_error": _finite(err[-1]) if len(err) else None,
        "min_clearance": row["min_clearance"],
        "contacts": contacts,
        "first_contact_cause": _first_cause(summary, mask) if contacts else None,
        "links_lost": lost,
        "control_effort": _finite(summary["control_effort"]),
        "path_ratio": _path_ratio(np.asarray(traj["p"]), mask),
        "max_jerk": _max_jerk(t, np.asarray(traj["u"])),
        "solver_failures": solver_failures(ctl.get("counts") or {}),
        "wall_time": float(summary["wall_time"]),
    }


def error_metrics(status: str, reason: str, wall_time: float) -> dict[str, Any]:
    """The :data:`METRIC_KEYS` of an episode whose run gave no result (it raised, its
    controller returned NaN or the wrong shape, its worker died): a failure, every measure
    None."""
    out: dict[str, Any] = dict.fromkeys(METRIC_KEYS)
    out.update(success=False, status=status, reason=reason, formed=False,
               wall_time=float(wall_time))
    return out
