"""What an episode's draw must satisfy before it counts (docs/benchmark.md, "Validation").

A draw is valid when its document builds (no overlapping boxes, no box on an obstacle,
a 2-rooted sensing graph), every pair of boxes, and every box and obstacle, starts farther
apart than r_a (outside the avoidance barrier's pole), every maintained link starts below
R_m, the initial formation error is at least :data:`ERROR_FACTOR` times the tolerance
(there is something to form), the predicted final formation is reachable (its boxes R_a
apart, its links below R_m: docs/paper.md §4), and the reference run
(:mod:`sim.benchmark.reference`) settles within the manifest's ``reference_fraction`` of
the time limit. The first failure is the reason a draw is redrawn.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.geometry import signed_distance
from controllers.laplacian import fit_formation
from controllers.neighbours import candidate_pairs, candidate_pairs_between
from sim.benchmark.reference import run_reference, scenario_text
from sim.diagnose.prediction import predict
from sim.scenario import ScenarioError, Setup, loads

__all__ = ["ERROR_FACTOR", "Verdict", "validate"]

#: The initial formation error must be at least this many tolerances.
ERROR_FACTOR = 5.0


@dataclass(frozen=True)
class Verdict:
    """A draw's validation: ``reason`` is None when it counts, else why not; ``t_ref`` the
    reference run's settle time (None when it was not reached or not run)."""

    reason: str | None
    initial_error: float
    t_ref: float | None


def validate(document: Mapping[str, Any], tolerance: float, time_limit: float,
             reference_fraction: float) -> Verdict:
    """Check one draw (see the module's docstring); the reference run is made last, only
    for a draw that passes the cheap checks."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            setup = loads(scenario_text(document), f"<{document['name']}>").build()
    except ScenarioError as exc:
        return Verdict(f"does not build: {str(exc).splitlines()[0]}", float("nan"), None)
    error = float(fit_formation(setup.p0, setup.law.beta)[2])
    reason = _start(setup) or _formation(setup, error, tolerance)
    if reason is not None:
        return Verdict(reason, error, None)
    ref = run_reference(document)
    if ref.settle_time is None or ref.settle_time > reference_fraction * time_limit:
        got = "never" if ref.settle_time is None else f"at {ref.settle_time:.3g} s"
        return Verdict(f"the reference run settles {got}; allowed: by "
                       f"{reference_fraction * time_limit:.3g} s", error, ref.settle_time)
    return Verdict(None, error, ref.settle_time)


def _start(setup: Setup) -> str | None:
    g = setup.gains
    c, phi, length, width = setup.p0, setup.phi0, setup.lengths, setup.widths
    i, j = candidate_pairs(c, np.hypot(length, width) / 2, g.r_a)
    if len(i):
        sd, _ = signed_distance(c[i], phi[i], length[i], width[i], c[j], phi[j], length[j],
                                width[j])
        k = int(np.argmin(sd))
        if sd[k] <= g.r_a:
            return (f"agents {i[k]} and {j[k]} start {sd[k]:.3g} m apart; "
                    f"allowed: more than r_a = {g.r_a:g} m")
    obs = setup.obstacles
    if len(obs):
        ag, ob = candidate_pairs_between(c, np.hypot(length, width) / 2, obs.c,
                                         np.hypot(obs.l, obs.w) / 2, g.r_a)
        if len(ag):
            sd, _ = signed_distance(c[ag], phi[ag], length[ag], width[ag], obs.c[ob],
                                    obs.phi[ob], obs.l[ob], obs.w[ob])
            m = int(np.argmin(sd))
            if sd[m] <= g.r_a:
                return (f"agent {ag[m]} starts {sd[m]:.3g} m from obstacle {ob[m]}; "
                        f"allowed: more than r_a = {g.r_a:g} m")
    links = setup.links
    if len(links):
        a, b = links[:, 0], links[:, 1]
        sd, _ = signed_distance(c[a], phi[a], length[a], width[a], c[b], phi[b], length[b],
                                width[b])
        k = int(np.argmax(sd))
        if sd[k] >= g.R_m:
            return (f"link {a[k]}-{b[k]} starts {sd[k]:.3g} m long; "
                    f"allowed: below R_m = {g.R_m:g} m")
    return None


def _formation(setup: Setup, error: float, tolerance: float) -> str | None:
    if error < ERROR_FACTOR * tolerance:
        return (f"initial formation error {error:.3g}; allowed: at least "
                f"{ERROR_FACTOR:g} x the tolerance {tolerance:g}")
    pred = predict(setup)
    if not pred.reachable:
        return (f"the predicted final formation is not reachable: its closest boxes "
                f"{pred.least_distance:.3g} m apart (R_a = {pred.R_a:g} m), its longest link "
                f"{pred.max_link_distance or 0:.3g} m (R_m = {pred.R_m:g} m)")
    return None
