"""The predicted outcome of a scenario, before it runs (docs/paper.md §3, §4).

:func:`predict` places every box of a :class:`~sim.scenario.Setup` at its predicted final
pose (:func:`controllers.prediction.predict`) and :func:`grade` says what to expect:

- ``reached``: the predicted formation keeps every pair R_a apart, every link below R_m and
  every box R_a clear of the static obstacles at the end of the run;
- ``reshaped``: it does not, but a barrier reshapes it into the same shape at another scale
  (leaderless: the scale is free): the avoidance widens a formation too small for its boxes,
  the maintenance shrinks one whose links would pass R_m; the grade names the barrier and
  the range of ``|w1|`` to expect (from the scale the boxes need to the one the links
  allow);
- ``unpredicted``: an agent stops following the law during the run (``disturbances.faults``):
  where it ends, and so the formation the others can reach, depends on the run;
- ``cannot_form``: a box would end within R_a of an obstacle (the agent-obstacle term holds
  it off its place, barrier ``obstacle avoidance``; the grade names the obstacle), no scale
  works (the boxes need more than the links allow), the leaders fix a scale that does not,
  or the predicted scale is :data:`CANNOT_FORM_FACTOR` or more times below the one the
  boxes need (``|w1|`` near 0, e.g. a mirror-image start): the pushes on the way do not
  widen it that much, and avoidance holds the agents.

:func:`messages` explains a ``cannot_form`` grade in words and :func:`warn` issues them as
:class:`UnreachableFormationWarning`; :func:`notes` says how a ``reshaped`` one ends, or why
an ``unpredicted`` one is not predicted.
:func:`summary` is the ``prediction`` block of ``summary.json`` and :func:`observed` its
``observed`` part, from the run's final positions. How often each grade is right is
measured in docs/diagnostics.md.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from controllers.laplacian import fit_formation
from controllers.prediction import NUMPY, Prediction, Separation
from controllers.prediction import predict as predict_poses
from sim.scenario import ScenarioWarning

if TYPE_CHECKING:  # pragma: no cover
    from sim.scenario import Setup

__all__ = ["CANNOT_FORM_FACTOR", "COVERS_FINAL", "COVERS_SETTLING", "GRADES", "Grade",
           "SlowSettlingWarning", "UnreachableFormationWarning", "final_formation", "grade",
           "messages", "notes", "observed", "predict", "settling", "summary", "warn",
           "warn_settling"]

#: The grades of a prediction, from best to worst (``unpredicted``: no claim).
GRADES = ("reached", "reshaped", "cannot_form", "unpredicted")
#: The predicted |w1| this many times below the scale the boxes need is ``cannot_form``
#: (tuned on the tuning seeds of docs/diagnostics.md).
CANNOT_FORM_FACTOR = 1.72


#: What the predicted final formation covers (said wherever it is printed).
COVERS_FINAL = ("the linear law's final formation (the leaders' final references); the "
                "obstacles checked there only, avoidance pushes on the way not simulated")
#: What the predicted settling covers: the slowest linear mode from the initial error.
COVERS_SETTLING = ("the linear law from the initial state; leaders' motion, avoidance pushes "
                   "and obstacles not simulated")


class SlowSettlingWarning(ScenarioWarning):
    """The slowest mode of the linear loop needs longer than the scenario's duration to
    bring the formation error to the settle tolerance (docs/paper.md §3)."""


class UnreachableFormationWarning(ScenarioWarning):
    """The formation cannot form (grade ``cannot_form``): no scale of it keeps the boxes R_a
    apart and the links below R_m, or the one the run is headed for is far too small
    (docs/paper.md §3, §4)."""


def predict(setup: Setup, separation: Separation = NUMPY) -> Prediction:
    """The predicted final poses of ``setup`` and their distances.

    Leader-follower mode uses the leaders' reference positions and velocities at the end of
    the run (``setup.duration``); the obstacles are checked then (leaderless: after the
    drift of ``setup.duration`` seconds). With ``gains.maintenance: false`` no link is held
    below R_m, so none limits the scale. ``separation`` tests the scales: numpy's (which
    ``rectform validate`` keeps, importing no numba), or the compiled tests a run's engine
    gives (``controllers.kernels.prediction.COMPILED``), the same answers.
    """
    p_l = v_l = None
    if setup.leaders:
        refs = [traj.reference(setup.duration) for _, traj in sorted(setup.leaders,
                                                                     key=lambda x: x[0])]
        p_l = np.array([r[0] for r in refs], complex)
        v_l = np.array([r[1] for r in refs], complex)
    g = setup.gains
    pred = predict_poses(setup.law, setup.p0, setup.v0, setup.p_tilde0, setup.v_tilde0,
                         setup.phi0, setup.lengths, setup.widths,
                         setup.links if g.maintenance else np.zeros((0, 2), np.int64), g.R_a, g.R_m,
                         leader_positions=p_l, leader_velocities=v_l,
                         obstacles=setup.obstacles, final_time=setup.duration,
                         separation=separation)
    return replace(pred, leave_law=_leaving(setup))


def final_formation(pred: Prediction, duration: float) -> tuple[complex, float, float]:
    """Where the predicted formation stands at ``duration``: its centroid (m; a leaderless
    one drifted by ``vbar duration``), rotation ``arg w1`` (rad) and scale ``|w1|`` of beta
    (``p ~ w1 beta + w2``, docs/paper.md §3)."""
    centroid = complex(pred.p.mean()) if pred.p.size else 0j
    if pred.leaderless:
        centroid += pred.vbar * duration
    return centroid, float(np.angle(pred.w1)), abs(pred.w1)


def _leaving(setup: Setup) -> tuple[int, ...]:
    """The agents a fault takes off the law (a ``silent`` one keeps following it)."""
    d = setup.disturbances
    if d is None:
        return ()
    return tuple(sorted({i for f, i in zip(d.faults, setup.fault_agents, strict=True)
                         if f.kind != "silent"}))


@dataclass(frozen=True)
class Grade:
    """What a prediction says the run will reach.

    Attributes
    ----------
    kind : str
        One of :data:`GRADES`.
    barrier : str or None
        ``"avoidance"`` (it widens the formation) or ``"maintenance"`` (it shrinks it) for
        ``reshaped``; for ``cannot_form``, the barrier that holds the agents
        (``"obstacle avoidance"`` when a box would end within R_a of an obstacle).
    scale_range : tuple of float or None
        The ``|w1|`` to expect at the end for ``reshaped`` (low, high).
    """

    kind: str
    barrier: str | None = None
    scale_range: tuple[float, float] | None = None


def grade(pred: Prediction) -> Grade:
    """The grade of a prediction (see the module docstring)."""
    if pred.leave_law:
        return Grade("unpredicted")
    if not pred.clear_of_obstacles:
        return Grade("cannot_form", "obstacle avoidance")
    return _shape_grade(pred)


def _shape_grade(pred: Prediction) -> Grade:
    """The grade of the formation among the agents alone (the obstacles left out)."""
    if pred.separated and pred.links_held:
        return Grade("reached")
    barrier = "avoidance" if not pred.separated else "maintenance"
    if not pred.leaderless or pred.scale_needed >= pred.scale_limit:
        return Grade("cannot_form", barrier)
    w1 = abs(pred.w1)
    if not pred.separated and pred.scale_needed >= CANNOT_FORM_FACTOR * w1:
        return Grade("cannot_form", barrier)
    return Grade("reshaped", barrier, (pred.scale_needed, pred.scale_limit))


def _g(x: float) -> str:
    return f"{x:.3g}"


def _names(pred: Prediction, names: Sequence[str] | None) -> Sequence[str]:
    return names if names is not None else [f"a{i}" for i in range(pred.p.size)]


def _who(names: Sequence[str], pair: tuple[int, int]) -> str:
    i, j = pair
    return f"agents {names[i]} and {names[j]} ({i}, {j})"


def _too_close(pred: Prediction, names: Sequence[str]) -> str:
    d, pair = pred.least_distance, pred.least_pair
    assert pair is not None
    w1 = abs(pred.w1)
    factor = pred.scale_needed / w1 if w1 > 0 else float("inf")
    set_by = "" if pred.scale_pair is None else f", set by {_who(names, pred.scale_pair)}"
    depth = (f"{_g(-d)} m into each other" if d < 0 else f"at signed distance {_g(d)} m")
    arg = round(float(np.angle(pred.w1)), 2) + 0.0  # + 0.0: no "-0.00"
    text = (
        f"predicted formation unreachable: at the predicted scale |w1| = {_g(w1)}, "
        f"{_who(names, pair)} would end {depth}, {_g(pred.R_a - d)} m inside "
        f"R_a = {_g(pred.R_a)} ({pred.close_pairs} pair(s) within R_a); these boxes need "
        f"|w1| >= {_g(pred.scale_needed)} ({_g(factor)} times the predicted, at arg w1 = "
        f"{arg:.2f} rad{set_by}) to stay R_a apart: the avoidance pushes on the way do "
        f"not widen it that much (it takes {_g(CANNOT_FORM_FACTOR)} times or more), so "
        "avoidance holds the agents at R_a and the formation error stays large. "
    )
    if pred.leaderless:
        return text + (
            "Fix: the initial spread sets the scale (w1 is the projection of the initial "
            "state onto beta; a mirror-image start gives |w1| near 0): start spread out "
            "along beta, or give two leaders, which fix the scale.")
    return text + ("Fix: the leaders' final reference positions set the scale: move them "
                   f"{_g(factor)} times farther apart.")


def _link_limit(pred: Prediction, names: Sequence[str]) -> str:
    d, pair = pred.max_link_distance, pred.max_link_pair
    assert d is not None and pair is not None
    i, j = pair
    fix = ("a tighter formation (a smaller beta, or a smaller initial spread: it sets |w1|)"
           if pred.leaderless else "a tighter formation (leaders' references closer)")
    return (
        f"predicted formation unreachable: the maintained link {names[i]}-{names[j]} "
        f"({i}, {j}) would end at {_g(d)} m, {_g(d - pred.R_m)} m beyond "
        f"R_m = {_g(pred.R_m)}: the links allow |w1| < {_g(pred.scale_limit)}, the predicted "
        f"scale is |w1| = {_g(abs(pred.w1))}. The maintenance term pulls the link in: the run "
        f"ends smaller than predicted or held at the link limit. Fix: a larger R_m or {fix}."
    )


def _on_obstacle(pred: Prediction, names: Sequence[str],
                 obstacle_names: Sequence[str] | None) -> str:
    d, pair = pred.obstacle_distance, pred.obstacle_pair
    assert pair is not None
    i, k = pair
    obstacle = obstacle_names[k] if obstacle_names is not None else f"o{k}"
    depth = (f"{_g(-d)} m into obstacle {obstacle} ({k})" if d < 0 else
             f"at signed distance {_g(d)} m from obstacle {obstacle} ({k})")
    arg = float(np.angle(pred.w1))
    if pred.leaderless:
        fix = ("Fix: the initial state sets where a leaderless formation ends (its place, "
               f"its rotation arg w1 = {arg:.2f} rad and its scale |w1| = {_g(abs(pred.w1))}): "
               "give two leaders, which pin the formation's place, rotation and scale, start "
               "the agents laid out as the formation should stand, move the obstacle, or end "
               "the run where the formation is clear of it.")
    else:
        fix = ("Fix: the two leaders pin the formation's place, rotation and scale: move "
               "their final references so the formation stands clear of the obstacle, or "
               "move the obstacle.")
    return (
        f"predicted formation unreachable: at the end of the run agent {names[i]} ({i}) "
        f"would stand {depth}, {_g(pred.R_a - d)} m inside R_a = {_g(pred.R_a)} m of it: "
        "the agent-obstacle term (eq. 5) holds the box off its "
        f"place and the formation ends deformed round the obstacle. {fix}")


def messages(pred: Prediction, names: Sequence[str] | None = None,
             obstacle_names: Sequence[str] | None = None) -> list[str]:
    """Why the formation cannot form (grade ``cannot_form``), one message per cause (empty
    for the other grades).

    Each message names the pair (or the agent and the obstacle), by how much, the predicted
    ``|w1|`` against the scale the boxes need (or the links allow) and what would fix it.

    Parameters
    ----------
    pred : Prediction
    names : sequence of str, optional
        Agent names (``Setup.names``); default ``a0, a1, ...``.
    obstacle_names : sequence of str, optional
        Obstacle names (``Setup.obstacle_names``); default ``o0, o1, ...``.
    """
    names = _names(pred, names)
    out: list[str] = []
    if grade(pred).kind != "cannot_form":
        return out
    if not pred.clear_of_obstacles:
        out.append(_on_obstacle(pred, names, obstacle_names))
    if _shape_grade(pred).kind != "cannot_form":
        return out
    if not pred.separated:
        out.append(_too_close(pred, names))
    if not pred.links_held:
        out.append(_link_limit(pred, names))
    if pred.scale_needed >= pred.scale_limit:
        out.append(
            f"no scale of this formation is reachable: the boxes need |w1| >= "
            f"{_g(pred.scale_needed)} to stay R_a = {_g(pred.R_a)} apart, the links allow "
            f"|w1| < {_g(pred.scale_limit)} below R_m = {_g(pred.R_m)}. Fix: a larger R_m, "
            "a smaller R_a, smaller boxes, or a beta whose linked points are closer together "
            "relative to its other points.")
    return out


def notes(pred: Prediction, names: Sequence[str] | None = None) -> list[str]:
    """How a ``reshaped`` formation ends, or why an ``unpredicted`` one is not predicted, one
    line (empty for the other grades)."""
    g = grade(pred)
    if g.kind == "unpredicted":
        who = ", ".join(_names(pred, names)[i] for i in pred.leave_law)
        one = len(pred.leave_law) == 1
        return [f"not predicted: {who} {'leaves' if one else 'leave'} the law during the run "
                "(disturbances.faults); the formation the others can reach depends on where "
                f"{'it ends' if one else 'they end'} up"]
    if g.kind != "reshaped" or g.scale_range is None:
        return []
    low, high = g.scale_range
    how = ("the avoidance widens it: the boxes need" if g.barrier == "avoidance"
           else "the maintenance shrinks it: the links allow")
    scale = pred.scale_needed if g.barrier == "avoidance" else pred.scale_limit
    return [f"the formation is reached at another scale: predicted |w1| = "
            f"{_g(abs(pred.w1))}, {how} {_g(scale)}; expect |w1| in [{_g(low)}, {_g(high)})"]


def warn(pred: Prediction, names: Sequence[str] | None = None, stacklevel: int = 2, *,
         obstacle_names: Sequence[str] | None = None) -> None:
    """Issue every :func:`messages` entry as an :class:`UnreachableFormationWarning`."""
    for text in messages(pred, names, obstacle_names):
        warnings.warn(UnreachableFormationWarning(text), stacklevel=stacklevel + 1)


def settling(pred: Prediction, tolerance: float, duration: float) -> dict[str, Any]:
    """The predicted settling of the formation error: the ``settling`` part of the
    ``prediction`` block (``sigma_low``, ``decay_rate``, ``time_constant``,
    ``initial_error``, ``tolerance``, ``settle_time``, ``duration``, ``exceeds_duration``)."""
    t = pred.settle_time(tolerance)
    return {"sigma_low": pred.sigma_low, "decay_rate": pred.decay_rate,
            "time_constant": 1.0 / pred.decay_rate if pred.decay_rate > 0 else float("inf"),
            "initial_error": pred.initial_error, "tolerance": tolerance, "settle_time": t,
            "duration": duration, "exceeds_duration": bool(t > duration)}


def warn_settling(pred: Prediction, tolerance: float, duration: float,
                  stacklevel: int = 2) -> None:
    """A :class:`SlowSettlingWarning` when :func:`settling` exceeds ``duration``; none when
    the start fits the formation only at scale 0 (an infinite initial error: the linear
    estimate says nothing then)."""
    t = pred.settle_time(tolerance)
    if t > duration and np.isfinite(pred.initial_error):
        which = "sigma_3(L_s)" if pred.leaderless else "sigma_min(L_ff)"
        when = (f"predicted settling time {_g(t)} s exceeds the duration {_g(duration)} s"
                if pred.decay_rate > 0 else "predicted not to settle")
        warnings.warn(SlowSettlingWarning(
            f"{when}: the slowest mode of the linear loop decays at {_g(pred.decay_rate)} /s "
            f"({which} = {_g(pred.sigma_low)}, rate ~ sigma^2 / alpha, docs/paper.md §3), "
            f"from the initial formation error {_g(pred.initial_error)} to {_g(tolerance)} "
            f"(expect.settle_tolerance) if the error lies in that mode; covers "
            f"{COVERS_SETTLING}. Fix: a "
            "better-conditioned sensing graph (fewer hops from the roots, agents that sense "
            "farther agents), a start closer to the formation, or a longer duration."),
            stacklevel=stacklevel + 1)


def observed(pred: Prediction, final_p: ArrayLike, beta: ArrayLike) -> dict[str, Any]:
    """What the run reached, beside the prediction: the ``observed`` block.

    Parameters
    ----------
    pred : Prediction
    final_p : array_like of complex, (n,)
        Final positions of the run.
    beta : array_like of complex, (n,)
        Desired formation.

    Returns
    -------
    dict
        ``w1`` (complex), ``abs_w1``, ``arg_w1`` and ``final_error`` of the least-squares fit
        ``p ~ w1 beta + w2`` (docs/paper.md §5), and ``w1_gap`` = ``|w1 - predicted w1|``.
    """
    fit, _, err = fit_formation(final_p, beta)
    w1 = complex(fit)
    return {"w1": w1, "abs_w1": abs(w1), "arg_w1": float(np.angle(w1)),
            "final_error": float(err), "w1_gap": abs(w1 - pred.w1)}


def _pair(pair: tuple[int, int] | None) -> list[int] | None:
    return None if pair is None else [pair[0], pair[1]]


def summary(pred: Prediction, names: Sequence[str] | None = None,
            seen: dict[str, Any] | None = None,
            settle: dict[str, Any] | None = None,
            obstacle_names: Sequence[str] | None = None) -> dict[str, Any]:
    """The ``prediction`` block of ``summary.json``.

    Parameters
    ----------
    pred : Prediction
    names : sequence of str, optional
        Agent names, for the warnings.
    seen : dict, optional
        :func:`observed` of the run (``None`` before a run).
    settle : dict, optional
        :func:`settling` (``None`` when not given).
    obstacle_names : sequence of str, optional
        Obstacle names, for the warnings.

    Returns
    -------
    dict
        ``mode`` (``"leaderless"`` / ``"leader-follower"``), ``w1``, ``w2``, ``vbar``
        (complex), ``abs_w1``, ``arg_w1``, ``reachable``, ``separated``, ``links_held``,
        ``least_distance``, ``least_pair``, ``close_pairs``, ``R_a``, ``max_link_distance``,
        ``max_link_pair``, ``R_m``, ``scale_needed``, ``scale_pair``, ``scale_limit``,
        ``obstacle_distance`` (``None`` when no box ends within R_a of an obstacle),
        ``obstacle_pair`` (agent, obstacle),
        ``grade`` (:func:`grade`: ``kind``, ``barrier``, ``scale_range``), ``warnings``
        (:func:`messages`), ``notes`` (:func:`notes`), ``observed`` and ``settling``.
    """
    g = grade(pred)
    return {
        "mode": "leaderless" if pred.leaderless else "leader-follower",
        "w1": pred.w1, "abs_w1": abs(pred.w1), "arg_w1": float(np.angle(pred.w1)),
        "w2": pred.w2, "vbar": pred.vbar,
        "reachable": pred.reachable, "separated": pred.separated,
        "links_held": pred.links_held,
        "least_distance": pred.least_distance, "least_pair": _pair(pred.least_pair),
        "close_pairs": pred.close_pairs, "R_a": pred.R_a,
        "max_link_distance": pred.max_link_distance, "max_link_pair": _pair(pred.max_link_pair),
        "R_m": pred.R_m,
        "scale_needed": pred.scale_needed, "scale_pair": _pair(pred.scale_pair),
        "scale_limit": pred.scale_limit,
        "obstacle_distance": (pred.obstacle_distance if np.isfinite(pred.obstacle_distance)
                              else None),
        "obstacle_pair": _pair(pred.obstacle_pair),
        "grade": {"kind": g.kind, "barrier": g.barrier,
                  "scale_range": None if g.scale_range is None else list(g.scale_range)},
        "warnings": messages(pred, names, obstacle_names),
        "notes": notes(pred, names),
        "observed": seen,
        "settling": settle,
    }
