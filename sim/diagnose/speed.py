"""The speeds a scenario's formation law asks for, before the run (docs/diagnostics.md).

:func:`fly` integrates the formation law alone (eq. 4, no avoidance or maintenance term, no
contacts, the leaders tracking their references) from the scenario's initial state, with
the headings held (the law does not steer them), and records the peak speed and the
fastest entry of every agent pair and agent-obstacle pair into the avoidance region
(signed distance crossing R_a), with the pair and the time, and the formation error
(docs/paper.md §5) along the way: when it settles below ``expect.settle_tolerance`` with
the leaders moving, which the linear estimate from the initial state cannot say. The safety bound of
docs/paper.md §4, ``mu3 > v_n^2 / (4 (R_a - r_a))``, is then evaluated at that closing
speed: :func:`warn` issues a :class:`FastEntryWarning` when the scenario's mu3 is below it.
The safety terms slow the agents down in the run, so the closing speeds there are lower or
equal; the check costs at most :data:`MAX_STEPS` numpy steps.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from controllers.avoidance import mu3_bound
from controllers.formation import formation_rates, leader_tracking
from controllers.geometry import bounding_radius, signed_distance
from controllers.laplacian import FormationFit
from sim.diagnose.prediction import SlowSettlingWarning
from sim.scenario import ScenarioWarning

if TYPE_CHECKING:  # pragma: no cover
    from sim.scenario import Setup

__all__ = ["COVERS", "MAX_PAIR_AGENTS", "MAX_STEPS", "Entry", "FastEntryWarning", "Flight",
           "fly", "line", "messages", "settling_line", "warn", "warn_settling"]

#: Most integration steps of the check (the run's dt, coarsened to stay below this).
MAX_STEPS = 3000
#: Above this many agents only the peak speed is predicted (pairs cost n^2 per step).
MAX_PAIR_AGENTS = 200
#: What the prediction covers (said wherever it is printed).
COVERS = ("the formation law alone with the leaders moving; contacts, avoidance and "
          "maintenance terms not simulated")


class FastEntryWarning(ScenarioWarning):
    """A pair enters the avoidance region faster than the scenario's mu3 can stop it by the
    bound of docs/paper.md §4, on the formation law's own paths."""


@dataclass(frozen=True)
class Entry:
    """The fastest entry of a pair into the avoidance region (signed distance R_a).

    Attributes
    ----------
    speed : float
        Closing speed (m/s): the rate at which the signed distance falls through R_a.
    i, j : int
        The agent and the other agent (or the obstacle's index).
    t : float
        Time of the entry (s).
    mu3_needed : float
        ``v_n^2 / (4 (R_a - r_a))`` at that speed (docs/paper.md §4).
    """

    speed: float
    i: int
    j: int
    t: float
    mu3_needed: float


@dataclass(frozen=True)
class Flight:
    """What the formation law alone does (see :func:`fly`).

    Attributes
    ----------
    peak_speed : float
        Largest agent speed (m/s) over the run.
    peak_agent : int
    peak_time : float
    agents, obstacles : Entry or None
        The fastest entry at R_a of an agent pair and of an agent-obstacle pair (None when
        none enters, or when pairs are not checked).
    pairs_checked : bool
        False above :data:`MAX_PAIR_AGENTS` agents.
    initial_error, final_error : float
        Formation error (docs/paper.md §5) at the start and at the end; ``inf`` when the
        positions fit the formation only at scale 0 (a mirror-image start).
    peak_error, peak_error_time : float
        The largest finite error after the start and its time (s), 0 when there is none
        (a start near scale 0 makes it large: the error is relative to the fitted scale).
    settle_time : float or None
        Time (s) from which the error stays below ``expect.settle_tolerance`` to the end
        (None when it is above it at the end).
    """

    peak_speed: float
    peak_agent: int
    peak_time: float
    agents: Entry | None
    obstacles: Entry | None
    pairs_checked: bool
    initial_error: float
    final_error: float
    peak_error: float
    peak_error_time: float
    settle_time: float | None


#: Entries of one signed-distance batch (bounds the memory of the check).
_BATCH = 2**20


def _fastest_entry(P: NDArray[np.complex128], phi: NDArray[np.float64],
                   l: NDArray[np.float64], w: NDArray[np.float64],  # noqa: E741
                   Q: NDArray[np.complex128] | None, psi: NDArray[np.float64],
                   lq: NDArray[np.float64], wq: NDArray[np.float64], R_a: float, h: float
                   ) -> tuple[float, int, int, float]:
    """The fastest crossing of the signed distance through R_a, falling, over the path
    ``P`` (steps, n) against the boxes of ``Q`` (static obstacles) or, ``Q`` None, against
    each other: ``(speed, i, j, t)``, ``j = -1`` when none crosses.

    Only pairs whose bounding circles come within 2 R_a of each other at some step are
    measured, every step of them in one vectorized batch.
    """
    T, n = P.shape
    r = bounding_radius(l, w)
    rq = r if Q is None else bounding_radius(lq, wq)
    m = n if Q is None else Q.size
    dmin = np.full((n, m), np.inf)
    chunk = max(1, _BATCH // max(1, n * m))
    for s0 in range(0, T, chunk):
        other = P[s0:s0 + chunk, None, :] if Q is None else Q[None, None, :]
        d = np.abs(P[s0:s0 + chunk, :, None] - other).min(axis=0)
        dmin = np.minimum(dmin, d)
    near = dmin < r[:, None] + rq[None, :] + 2 * R_a
    if Q is None:
        near &= np.triu(np.ones((n, n), bool), 1)
    i, k = np.nonzero(near)
    best = (0.0, -1, -1, 0.0)
    per = max(1, _BATCH // T)
    for c0 in range(0, i.size, per):
        ii, kk = i[c0:c0 + per], k[c0:c0 + per]
        qk = P[:, kk] if Q is None else np.broadcast_to(Q[kk], (T, kk.size))
        sd, _ = signed_distance(P[:, ii].ravel(), np.tile(phi[ii], T), np.tile(l[ii], T),
                                np.tile(w[ii], T), qk.ravel(), np.tile(psi[kk], T),
                                np.tile(lq[kk], T), np.tile(wq[kk], T))
        sd = np.asarray(sd).reshape(T, kk.size)
        hit = (sd[:-1] > R_a) & (sd[1:] <= R_a)
        if hit.any():
            speed = np.where(hit, (sd[:-1] - sd[1:]) / h, -np.inf)
            s, q = np.unravel_index(int(np.argmax(speed)), speed.shape)
            if speed[s, q] > best[0]:
                best = (float(speed[s, q]), int(ii[q]), int(kk[q]), (s + 1) * h)
    return best


def fly(setup: Setup) -> Flight:
    """Integrate the formation law alone over ``setup.duration`` (see the module).

    Semi-implicit Euler at the run's control step ``setup.dt``, coarsened by a whole factor
    so that at most :data:`MAX_STEPS` steps are taken.
    """
    law, g = setup.law, setup.gains
    n = law.n
    steps_run = max(1, math.ceil(setup.duration / setup.dt - 1e-9))
    stride = max(1, math.ceil(steps_run / MAX_STEPS))
    h = setup.dt * stride
    steps = max(1, math.ceil(steps_run / stride))
    p, v = np.array(setup.p0, complex), np.array(setup.v0, complex)
    pt, vt = np.array(setup.p_tilde0, complex), np.array(setup.v_tilde0, complex)
    leaders = sorted(setup.leaders, key=lambda x: x[0])
    lead = np.array([i for i, _ in leaders], np.int64)
    times = h * np.arange(steps)
    refs = [traj.reference(times) for _, traj in leaders]
    ref = [np.array([np.broadcast_to(r[q], times.shape) for r in refs], complex).reshape(
        len(refs), steps) for q in range(3)]
    pairs = n <= MAX_PAIR_AGENTS
    P = np.empty((steps + 1, n if pairs else 0), complex)
    if pairs:
        P[0] = p
    speed0 = np.abs(v)
    k0 = int(np.argmax(speed0)) if n else 0
    peak = (float(speed0[k0]) if n else 0.0, k0, 0.0)
    fit = FormationFit(law.beta)
    error = np.empty(steps + 1)
    error[0] = fit(p)[2]
    for step in range(steps):
        if lead.size:
            vt[lead] = ref[1][:, step]  # leaders broadcast their reference velocity
        u, dpt, dvt = formation_rates(law, p, v, pt, vt)  # eq. (4)
        if lead.size:
            u[lead] = leader_tracking(p[lead], v[lead], ref[0][:, step], ref[1][:, step],
                                      ref[2][:, step], setup.leader_kp, setup.leader_kd)
        pt, vt = pt + h * dpt, vt + h * dvt
        v = v + h * u
        p = p + h * v
        if pairs:
            P[step + 1] = p
        error[step + 1] = fit(p)[2]
        speed = np.abs(v)
        k = int(np.argmax(speed)) if n else 0
        if n and speed[k] > peak[0]:
            peak = (float(speed[k]), k, (step + 1) * h)

    def entry(best: tuple[float, int, int, float]) -> Entry | None:
        if best[2] < 0:
            return None
        return Entry(best[0], best[1], best[2], best[3],
                     float(mu3_bound(best[0], g.r_a, g.R_a)))

    phi, l, w = setup.phi0, setup.lengths, setup.widths  # noqa: E741
    obs = setup.obstacles
    agents = obstacles = None
    if pairs and n > 1:
        agents = entry(_fastest_entry(P, phi, l, w, None, phi, l, w, g.R_a, h))
    if pairs and len(obs):
        obstacles = entry(_fastest_entry(P, phi, l, w, obs.c, obs.phi, obs.l, obs.w,
                                         g.R_a, h))
    return Flight(peak[0], peak[1], peak[2], agents, obstacles, pairs,
                  *_error_course(error, h, setup.expect.settle_tolerance))


def _error_course(error: NDArray[np.float64], h: float, tolerance: float
                  ) -> tuple[float, float, float, float, float | None]:
    """``(initial, final, peak, peak time, settle time)`` of the error at steps of ``h``."""
    later = np.where(np.isfinite(error[1:]), error[1:], -np.inf)
    k = int(np.argmax(later)) if later.size else 0
    peak = (float(later[k]), (k + 1) * h) if later.size and later[k] > 0 else (0.0, 0.0)
    above = np.flatnonzero(~(error < tolerance))
    settle = (0.0 if above.size == 0 else None if above[-1] == error.size - 1
              else float((above[-1] + 1) * h))
    return float(error[0]), float(error[-1]), peak[0], peak[1], settle


def _g(x: float) -> str:
    return f"{x:.3g}"


def line(flight: Flight, setup: Setup) -> str:
    """One line of the predicted speeds for ``rectform validate``."""
    names, onames = setup.names, setup.obstacle_names
    parts = [f"peak {_g(flight.peak_speed)} m/s ({names[flight.peak_agent]} at t = "
             f"{_g(flight.peak_time)} s)"]
    if not flight.pairs_checked:
        parts.append(f"pairs not checked above {MAX_PAIR_AGENTS} agents")
    for e, other, what in ((flight.agents, names, "agents"),
                           (flight.obstacles, onames, "obstacles")):
        if e is not None:
            parts.append(f"fastest entry at R_a = {setup.gains.R_a:g} m of {what}: "
                         f"{names[e.i]} and {other[e.j]} at {_g(e.speed)} m/s, t = {_g(e.t)} s "
                         f"(needs mu3 >= {_g(e.mu3_needed)}, set {setup.gains.mu3:g})")
    return "; ".join(parts) + f"; covers {COVERS}"


def settling_line(flight: Flight, setup: Setup) -> str:
    """How the formation error goes on the formation law's own paths, for
    ``rectform validate``: from the start, its peak, and when it settles below the
    tolerance (or what it is at the end), never an estimate of 0 or infinite seconds."""
    tol, end = setup.expect.settle_tolerance, setup.duration
    start = (f"{_g(flight.initial_error)} at t = 0 s" if math.isfinite(flight.initial_error)
             else "undefined at t = 0 s (the start fits the formation only at scale 0)")
    rises = math.isfinite(flight.initial_error) and (
        flight.peak_error > 1.1 * max(flight.initial_error, tol))
    peak = (f", rising to {_g(flight.peak_error)} at t = {_g(flight.peak_error_time)} s"
            if rises else "")
    if flight.settle_time is None:
        verdict = f"still {_g(flight.final_error)} at the end (t = {end:g} s), above {tol:g}"
    elif flight.settle_time == 0.0:
        verdict = f"below {tol:g} throughout the run ({end:g} s)"
    else:
        verdict = (f"below {tol:g} from t = {_g(flight.settle_time)} s to the end "
                   f"({end:g} s), {_g(flight.final_error)} there")
    return f"formation error {start}{peak}; {verdict}; covers {COVERS}"


def messages(flight: Flight, setup: Setup) -> list[str]:
    """The entries the scenario's mu3 does not cover by the bound of docs/paper.md §4 (each
    term only when it is on)."""
    g = setup.gains
    names, onames = setup.names, setup.obstacle_names
    out = []
    for e, on, other, what in (
            (flight.agents, g.avoidance, names, "agent"),
            (flight.obstacles, g.avoidance and g.obstacle_avoidance, onames, "obstacle")):
        if e is None or not on or g.mu3 >= e.mu3_needed:
            continue
        out.append(
            f"predicted entry too fast for mu3: on the formation law's own paths {names[e.i]} "
            f"meets {what} {other[e.j]} at R_a = {g.R_a:g} m at t = {_g(e.t)} s, closing at "
            f"{_g(e.speed)} m/s (peak speed {_g(flight.peak_speed)} m/s); that needs mu3 >= "
            f"v_n^2 / (4 (R_a - r_a)) = {_g(e.mu3_needed)} (docs/paper.md §4), gains.mu3 is "
            f"{g.mu3:g}: collision-free is not guaranteed. Fix: a larger mu3, a smaller alpha "
            "(a slower formation law), or a start closer to the formation; covers "
            f"{COVERS}.")
    return out


def warn(flight: Flight, setup: Setup, stacklevel: int = 2) -> None:
    """Issue every :func:`messages` entry as a :class:`FastEntryWarning`."""
    for text in messages(flight, setup):
        warnings.warn(FastEntryWarning(text), stacklevel=stacklevel + 1)


def warn_settling(flight: Flight, setup: Setup, stacklevel: int = 2) -> None:
    """A :class:`~sim.diagnose.prediction.SlowSettlingWarning` when the formation error is
    above ``expect.settle_tolerance`` at the end of the formation law's own paths."""
    if flight.settle_time is not None:
        return
    tol = setup.expect.settle_tolerance
    warnings.warn(SlowSettlingWarning(
        f"predicted not to settle: on the formation law's own paths the formation error is "
        f"still {_g(flight.final_error)} at the end (t = {setup.duration:g} s), above "
        f"{tol:g} (expect.settle_tolerance); covers {COVERS}. Fix: a longer duration, "
        "leaders that stop before the end, a better-conditioned sensing graph (fewer hops "
        "from the roots), or a start closer to the formation."), stacklevel=stacklevel + 1)
