"""summary.json: what a run shows, measured by pymunk and by the metrics, and its verdict."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from controllers.avoidance import mu3_bound
from controllers.laplacian import fit_formation
from sim.core.provenance import machine, versions
from sim.core.summary import (
    SCHEMA_VERSION,
    Certificate,
    Expectation,
    Failures,
    MinClearance,
    Parameters,
    Stall,
    Status,
    Summary,
)
from sim.diagnose import prediction as predicted
from sim.diagnose.margins import Margins
from sim.diagnose.margins import summary as margin_summary
from sim.diagnose.prediction import Prediction
from sim.record.metrics import StepRecorder, settle_time
from sim.record.results import trajectory_digest
from sim.scenario import Setup
from sim.world.space import AGENT_AGENT, Contact

#: The numbers of a summary that measure this machine's speed, not the run.
TIMINGS = (("wall_time",), ("controller", "us_per_agent_step"),
           ("controller", "sensor_us_per_agent_step"))


def without_timings(summary: Mapping[str, Any]) -> dict[str, Any]:
    """``summary`` without :data:`TIMINGS`: what the same scenario and seed reproduce."""
    out = dict(summary)
    for path in TIMINGS:
        if len(path) == 1:
            out.pop(path[0], None)
        elif isinstance(out.get(path[0]), Mapping):
            out[path[0]] = {k: v for k, v in out[path[0]].items() if k != path[1]}
    return out


def build_summary(s: Setup, rec: StepRecorder, contacts: Sequence[Contact],
                  traj: Mapping[str, np.ndarray], status: Status, reason: str | None,
                  wall: float, prediction: Prediction, stalls: list[Stall],
                  controller: Mapping[str, Any], failures: Failures,
                  disturbances: Mapping[str, Any] | None = None,
                  margins: Margins | None = None,
                  dynamics: Mapping[str, Any] | None = None) -> Summary:
    """``summary.json``, made here only: parameters, pymunk's verdict, metrics, expectations,
    failures' causes (the disturbances', dynamics' blocks and ``margins`` when given)."""
    g, law = s.gains, s.law
    series = rec.trimmed()
    n_steps = rec.k
    final_p = traj["p"][-1] if len(traj["p"]) else s.p0
    w1, _, final_err = fit_formation(final_p, law.beta)
    tol = s.expect.settle_tolerance
    settle = settle_time(traj["t"], traj["formation_error"], tol) if len(traj["t"]) else None
    duration = float(series["tc"][-1]) if n_steps else 0.0
    v_final = traj["v"][-1] if len(traj["v"]) else s.v0
    worst = rec.worst_entry
    lost_pairs = s.links[rec.lost].tolist()
    summary: Summary = {
        "schema_version": SCHEMA_VERSION,
        "scenario": s.name,
        "source": None if s.source is None else str(s.source),
        "seed": s.seed,
        "status": status,
        "reason": reason,
        "trajectory_sha256": trajectory_digest(traj),
        "versions": dict(versions()),
        "platform": dict(machine()),
        "parameters": _parameters(s),
        "collision_free": status == "completed" and not contacts,
        "contact_count": len(contacts),
        "contacts": [{"t": c.t, "kind": "agent-agent" if c.kind == AGENT_AGENT
                      else "agent-obstacle", "i": c.i, "j": c.j, "point": c.point,
                      "depth": c.depth} for c in contacts[:1000]],
        "min_clearance": _clearance(series, s.clearance_radius, rec.audit_pairs),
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
            "mu3_bound": float(mu3_bound(max(worst, rec.worst_entry_obstacle), g.r_a, g.R_a)),
        },
        "chattering": {"mean": float(rec.tv.mean()) / max(duration, 1e-12),
                       "max": float(rec.tv.max(initial=0.0)) / max(duration, 1e-12)},
        "control_effort": rec.effort,
        "barrier_violations": {"avoidance": rec.avoid_violations,
                               "maintenance": rec.maint_violations},
        "controller": dict(controller),
        "drawn": dict(s.drawn),
        "prediction": _prediction(s, prediction, final_p, margins),
        "stalls": stalls,
        "steps": n_steps,
        "wall_time": wall,
        "expectations": [],
        "passed": False,
        "failures": failures,
        "names": {"agents": list(s.names), "obstacles": list(s.obstacle_names)},
    }
    if disturbances is not None:
        summary["disturbances"] = dict(disturbances)
    if dynamics is not None:
        summary["dynamics"] = dict(dynamics)
    if rec.k:
        summary["peak_speed"] = rec.peak_speed
    _judge(summary, s.expect, duration)
    return summary


def _clearance(series: Mapping[str, np.ndarray], radius: float, pairs: int) -> MinClearance:
    """The least clearance the controllers' geometry and pymunk's second space measured."""
    return {"agents": {"controllers": _nanmin(series["min_clear_agents"]),
                       "pymunk": _nanmin(series["pm_clear_agents"])},
            "obstacles": {"controllers": _nanmin(series["min_clear_obstacles"]),
                          "pymunk": _nanmin(series["pm_clear_obstacles"])},
            "audit_radius": radius, "max_disagreement": _nanmax(series["audit_gap"]),
            "pairs_compared": pairs}


def _judge(summary: Summary, expect: Any, until: float) -> None:
    """The expectations and the verdict of ``summary``; a run that did not complete (its
    last control step at ``until``) judges none and says to when it was measured."""
    status = summary["status"]
    note = None
    if status != "completed":
        summary["measured_until"] = until
        note = f"{status} at t = {until:.4g} s"
    summary["expectations"] = evaluate(expect, summary, note)
    summary["passed"] = note is None and all(e["passed"] for e in summary["expectations"])


def _parameters(s: Setup) -> Parameters:
    """summary.json's ``parameters``: the law's and the run's, as the scenario resolved them."""
    g, law = s.gains, s.law
    return {
        "n": law.n, "mode": "leader-follower" if len(law.leaders) else "leaderless",
        "leaders": [int(k) for k in law.leaders], "alpha": law.alpha,
        "alpha_bound": law.alpha_bound,
        "r_a": g.r_a, "R_a": g.R_a, "mu1": g.mu1, "mu3": g.mu3,
        "r_m": g.r_m, "R_m": g.R_m, "mu2": g.mu2, "mu4": g.mu4,
        "eps": g.eps, "delta": g.delta, "avoidance": g.avoidance,
        "obstacle_avoidance": g.obstacle_avoidance,
        "maintenance": g.maintenance, "dt": s.dt, "substeps": s.substeps,
        "duration": s.duration, "clearance_radius": s.clearance_radius,
        "sensing_edges": len(law.sensing), "maintained_links": len(s.links),
        "obstacles": len(s.obstacles),
    }


def _prediction(s: Setup, prediction: Prediction, final_p: np.ndarray,
                margins: Margins | None) -> dict[str, Any]:
    """summary.json's ``prediction``: the final formation, what the run reached, and the
    margins when they were predicted."""
    seen = predicted.observed(prediction, final_p, s.law.beta)
    settle = predicted.settling(prediction, s.expect.settle_tolerance, s.duration)
    block = predicted.summary(prediction, s.names, seen, settle, s.obstacle_names)
    return block if margins is None else block | margin_summary(margins)


def _nanmin(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(x.min()) if len(x) else None


def _nanmax(x: np.ndarray) -> float | None:
    x = x[np.isfinite(x)]
    return float(x.max()) if len(x) else None


def with_certificates(summary: Summary, found: Mapping[str, Any]) -> Summary:
    """``summary`` with the certificates' negative controls (``rectform run --controls``,
    :func:`sim.certificates.runs.certify`'s result); a certificate that does not
    discriminate fails the run."""
    certs: dict[str, Certificate] = found["certificates"]
    out = summary.copy()
    out["controls"] = found["perturbation"]
    out["certificates"] = certs
    out["passed"] = summary["passed"] and all(c["discriminates"] for c in certs.values())
    return out


def evaluate(expect: Any, summary: Summary, not_judged: str | None = None
             ) -> list[Expectation]:
    """Check each expectation of the scenario's ``expect:`` block against the summary.

    A run that ended early (``not_judged`` says how, e.g. ``"interrupted at t = 2.3 s"``)
    is not judged: each expectation has ``passed`` None, ``not_judged`` and what was
    observed up to then.
    """
    settle = summary["formation"]["settle_time"]
    observed = {
        "collision_free": summary["contact_count"] == 0,
        "connectivity_maintained": summary["links"]["lost"] == 0,
        "formation_error_below": summary["formation"]["final_error"],
        "settle_time_below": settle,
        "contacts_at_least": summary["contact_count"],
        "links_lost_at_least": summary["links"]["lost"],
        "no_stall": not summary["stalls"],
    }
    checks = {
        "collision_free": lambda want, got: got == want,
        "connectivity_maintained": lambda want, got: got == want,
        "formation_error_below": lambda want, got: got < want,
        "settle_time_below": lambda want, got: got is not None and got < want,
        "contacts_at_least": lambda want, got: got >= want,
        "links_lost_at_least": lambda want, got: got >= want,
        "no_stall": lambda want, got: got == want,
    }
    out: list[Expectation] = []
    for name, check in checks.items():
        want = getattr(expect, name, None)
        if want is None:
            continue
        got = observed[name]
        if not_judged is None:
            out.append({"name": name, "expected": want, "observed": got,
                        "passed": bool(check(want, got))})
        else:
            out.append({"name": name, "expected": want, "observed": got, "passed": None,
                        "not_judged": not_judged})
    return out
