"""Semantic checks of a resolved scenario (docs/paper.md §4), and its warnings.

Errors: unique names, the gains' ordering and barrier ranges (resolved into
:class:`SafetyGains`), boxes that overlap at t = 0, obstacles on agents, links already at
R_m. Warnings (:class:`ScenarioWarning`): mu3 below the bound for the initial closing
speeds, boxes starting inside the avoidance barrier's pole, headings outside [-2 pi, 2 pi]
(degrees given for radians), sizes or distances implausible for metres (the hint is also
added to the errors about boxes). Each message names an agent or obstacle by its name
when it has one, gives every length in metres and, where it lists only the first few
cases, says how many more there are.
"""

from __future__ import annotations

import math
import sys
import warnings
from collections.abc import Callable, Mapping
from types import FrameType
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pydantic import ValidationError

from controllers.avoidance import MU1_FRACTION, check_mu1, mu1_auto, mu3_bound
from controllers.composite import Rectangles, SafetyGains
from controllers.connectivity import MU2_FRACTION, check_mu2, mu2_auto
from controllers.dynamics import VELOCITY
from controllers.geometry import bounding_radius, signed_distance
from controllers.neighbours import candidate_pairs, candidate_pairs_between
from controllers.protocol import Inapplicable, observed
from controllers.registry import make_controller, row
from sim.scenario.bodies import Bodies
from sim.scenario.dynamics import model_of
from sim.scenario.errors import (
    INAPPLICABLE,
    FieldPath,
    Issue,
    ScenarioError,
    ScenarioWarning,
    Where,
    dotted,
    fmt,
    g,
    metres,
    more,
    named,
)
from sim.scenario.gains import GainsSpec
from sim.scenario.settings import Expect
from sim.scenario.setup import Setup
from sim.scenario.validation import allowed_text
from sim.world.dynamics import load as load_dynamics

__all__ = ["MAX_LISTED", "PLAUSIBLE_SIDE", "PLAUSIBLE_SPREAD", "check_geometry", "check_names",
           "controller", "drawn_gains", "safety", "unit_hint", "warn"]

#: Cases of one kind a message lists before "... and N more".
MAX_LISTED = 5
#: Agent box sides (m) a robot measured in metres has; outside it a message says the unit
#: (a 1.2 x 0.6 m cart written in centimetres is 120 x 60).
PLAUSIBLE_SIDE = (0.01, 50.0)
#: Largest spread of the starting positions (m) that reads as metres (not millimetres).
PLAUSIBLE_SPREAD = 1e4

#: The two tan barriers' constants: default, range check, default's fraction of the bound.
_BARRIERS: dict[str, tuple[Callable[[float, float], float],
                           Callable[[float, float, float], None], float]] = {
    "mu1": (mu1_auto, check_mu1, MU1_FRACTION),
    "mu2": (mu2_auto, check_mu2, MU2_FRACTION),
}


def check_names(bodies: Bodies, obstacle_names: tuple[str, ...], at: Where) -> None:
    """Agent and obstacle names are unique together."""
    seen: dict[str, FieldPath] = {}
    paths: list[FieldPath] = [("agents", i, "name") if bodies.explicit else ("agents",)
                              for i in range(len(bodies.names))]
    paths += [("obstacles", k, "name") for k in range(len(obstacle_names))]
    for name, path in zip(bodies.names + obstacle_names, paths, strict=True):
        if name in seen:
            raise at.error(path, f"got {name!r}, already the name of {dotted(seen[name][:2])};"
                           " allowed: a unique name", "name")
        seen[name] = path


def drawn_gains(gains: GainsSpec, drawn: Mapping[str, float], at: Where) -> GainsSpec:
    """The gains with the ``randomize.gains`` draws in place (each checked by the model)."""
    if not drawn:
        return gains
    try:
        return GainsSpec.model_validate({**gains.model_dump(), **drawn})
    except ValidationError as e:
        issues = []
        for err in e.errors(include_url=False):
            name = str(err["loc"][0])
            allowed = allowed_text(err["msg"])
            issues.append(at.issue(("randomize", "gains", name), f"drew {name} = "
                                   f"{fmt(err['input'])}; allowed: {allowed}", "gains"))
        raise ScenarioError(issues) from None


def safety(gs: GainsSpec, drawn: frozenset[str], at: Where) -> SafetyGains:
    """The avoidance and maintenance gains, mu1 and mu2 resolved, after the range checks
    (a gain in ``drawn`` is named as drawn by ``randomize.gains``)."""
    issues: list[Issue] = []

    def bad(name: str, message: str, unit: str = " m") -> None:
        note = " (drawn by randomize.gains)" if name in drawn else ""
        path = ("randomize", "gains", name) if name in drawn else ("gains", name)
        issues.append(at.issue(path, f"got {fmt(getattr(gs, name))}{unit}{note}; allowed: "
                               f"{message}", "gains"))

    if not gs.r_a < gs.R_a:
        bad("r_a", f"r_a < R_a (R_a = {fmt(gs.R_a)} m)")
    if not gs.r_m < gs.R_m:
        bad("r_m", f"r_m < R_m (R_m = {fmt(gs.R_m)} m)")
    if not gs.R_a < gs.r_m:
        bad("R_a", f"R_a < r_m (r_m = {fmt(gs.r_m)} m): avoidance must switch off before "
            "maintenance switches on (docs/paper.md §4)")

    def barrier_mu(mu: str, inner: str, outer: str) -> float:
        """The barrier constant (mu1 or mu2): 'auto' or checked against its range."""
        lo, hi, value = getattr(gs, inner), getattr(gs, outer), getattr(gs, mu)
        if not lo < hi:
            return math.nan  # already reported above
        auto, check, fraction = _BARRIERS[mu]
        if value == "auto":
            return auto(lo, hi)
        try:
            check(lo, hi, value)
            return float(value)
        except ValueError:
            bad(mu, f"0 < {mu} < {g(auto(lo, hi) / fraction)} /m^2 (pi / (2 ({outer}^2 - "
                f"{inner}^2)) with {inner} = {fmt(lo)} m, {outer} = {fmt(hi)} m; 'auto' "
                f"gives {g(auto(lo, hi))} /m^2)", " /m^2")
            return math.nan

    mu1 = barrier_mu("mu1", "r_a", "R_a")
    mu2 = barrier_mu("mu2", "r_m", "R_m")
    if gs.r_a < gs.R_a and gs.r_m < gs.R_m:
        room = min(gs.R_a - gs.r_a, gs.R_m - gs.r_m)
        if not gs.delta < room:
            bad("delta", f"0 < delta < min(R_a - r_a, R_m - r_m) = {g(room)} m")
    if issues:
        raise ScenarioError(issues)
    return SafetyGains(
        r_a=gs.r_a, R_a=gs.R_a, mu1=mu1, mu3=gs.mu3, r_m=gs.r_m, R_m=gs.R_m, mu2=mu2,
        mu4=gs.mu4, eps=gs.eps, delta=gs.delta, avoidance=gs.avoidance,
        obstacle_avoidance=gs.obstacle_avoidance,
        maintenance=gs.maintenance,
    )


def _pair_distances(ag: Bodies, i: NDArray[np.int64], j: NDArray[np.int64]
                    ) -> NDArray[np.float64]:
    sd, _ = signed_distance(ag.p[i], ag.phi[i], ag.l[i], ag.w[i],
                            ag.p[j], ag.phi[j], ag.l[j], ag.w[j])
    return np.atleast_1d(sd)


def check_expect(expect: Expect, links: NDArray[np.int64], at: Where) -> None:
    """Refuse a links-lost bound above the links there are (no run can meet it)."""
    want = expect.links_lost_at_least
    if want is not None and want > len(links):
        raise at.error(("expect", "links_lost_at_least"), f"got {want}; allowed: at most the "
                       f"{len(links)} maintained links", "expect")


def unit_hint(ag: Bodies) -> str:
    """`` (lengths are in metres: ...)`` when the agents' sizes or the spread of their
    starts are implausible for metres (:data:`PLAUSIBLE_SIDE`, :data:`PLAUSIBLE_SPREAD`),
    else empty."""
    if not ag.p.size:
        return ""
    sides = np.concatenate([ag.l, ag.w])
    lo, hi = float(sides.min()), float(sides.max())
    spread = float(max(np.ptp(ag.p.real), np.ptp(ag.p.imag)))
    if lo < PLAUSIBLE_SIDE[0] or hi > PLAUSIBLE_SIDE[1]:
        what = f"the boxes' sides run from {metres(lo)} to {metres(hi)}"
    elif spread > PLAUSIBLE_SPREAD:
        what = f"the agents start {metres(spread)} apart"
    else:
        return ""
    return (f" (lengths are in metres: {what}; a 1.2 x 0.6 m cart is size: [1.2, 0.6])")


def check_geometry(ag: Bodies, gains: SafetyGains, links: NDArray[np.int64],
                   obstacles: Rectangles, at: Where, obstacle_names: tuple[str, ...]) -> None:
    """No two boxes overlap at t = 0, no obstacle sits on an agent, and every maintained
    link starts shorter than R_m."""
    def where(i: int) -> FieldPath:
        return ("agents", i) if ag.explicit else ("agents",)

    def agent(i: int) -> str:
        return named("agents", i, ag.names)

    hint = unit_hint(ag)
    issues: list[Issue] = []
    r = bounding_radius(ag.l, ag.w)
    i, j = candidate_pairs(ag.p, r, 0.0)
    if i.size:
        sd = _pair_distances(ag, i, j)
        hit = np.flatnonzero(sd <= 0)
        for k in hit[:MAX_LISTED]:
            a_, b_, s_ = int(i[k]), int(j[k]), float(sd[k])
            issues.append(at.issue(where(a_), f"{agent(a_)} and {agent(b_)} overlap at t=0 "
                                   f"(signed distance {metres(s_)}){hint}; allowed: disjoint "
                                   "boxes (signed distance > 0 m)", "overlap"))
        if hit.size > MAX_LISTED:
            issues.append(more(at, ("agents",), issues, hit.size - MAX_LISTED,
                                "overlapping pairs", "overlap"))
    if len(obstacles):
        ro = bounding_radius(obstacles.l, obstacles.w)
        i, k = candidate_pairs_between(ag.p, r, obstacles.c, ro, 0.0)
        listed: list[Issue] = []
        if i.size:
            sd, _ = signed_distance(ag.p[i], ag.phi[i], ag.l[i], ag.w[i], obstacles.c[k],
                        obstacles.phi[k], obstacles.l[k], obstacles.w[k])
            sd = np.atleast_1d(sd)
            hit = np.flatnonzero(sd <= 0)
            for m in hit[:MAX_LISTED]:
                listed.append(at.issue(
                    ("obstacles", int(k[m])), f"{named('obstacles', int(k[m]), obstacle_names)}"
                    f" overlaps {agent(int(i[m]))} at t=0 (signed distance "
                    f"{metres(float(sd[m]))}){hint}; allowed: disjoint (signed distance > 0 m)",
                    "obstacle"))
            if hit.size > MAX_LISTED:
                listed.append(more(at, ("obstacles",), listed, hit.size - MAX_LISTED,
                                    "obstacles on agents", "obstacle"))
        issues += listed
    if links.size:
        sd = _pair_distances(ag, links[:, 0], links[:, 1])
        far = np.flatnonzero(sd >= gains.R_m)
        listed = []
        for m in far[:MAX_LISTED]:
            p, q = int(links[m, 0]), int(links[m, 1])
            listed.append(at.issue(
                where(p), f"maintained link {agent(p)}-{agent(q)} is at distance "
                f"{metres(float(sd[m]))} at t=0{hint}; allowed: distance < R_m = "
                f"{fmt(gains.R_m)} m on every sensing or communication link", "link"))
        if far.size > MAX_LISTED:
            listed.append(more(at, ("agents",), listed, far.size - MAX_LISTED,
                                "links at or beyond R_m", "link"))
        issues += listed
    if issues:
        raise ScenarioError(issues)


def _max_closing_speed(p: NDArray[np.complex128], v: NDArray[np.complex128],
                       q: NDArray[np.complex128], u: NDArray[np.complex128], same: bool,
                       entries: int = 2**20) -> tuple[float, int, int]:
    """Largest closing speed ``-(v_i - u_k) . (p_i - q_k) / |p_i - q_k|`` over pairs (i, k)
    (i != k when ``same``), and the first such pair in (i, k) order; (0, -1, -1) when no
    pair closes in.

    Exact, without visiting every pair: a pair's closing speed is at most ``|v_i - u_k| <=
    |v_i - m| + max_k |u_k - m|`` (``m`` the mean of ``u``), so rows are taken in blocks of
    about ``entries`` pairs by that bound, largest first, and the search stops at the first block
    whose bound is below the best speed found. A swarm whose velocities are spread evenly
    still costs all pairs; one whose fastest movers are few costs their rows.
    """
    best, bi, bk = 0.0, -1, -1
    if p.size == 0 or q.size == 0 or (v.size and np.all(v == v[0]) and np.all(u == v[0])):
        return best, bi, bk  # no pair closes in (a swarm starting at one velocity)
    m = u.mean()
    # widened by far more than the rounding of the speeds and of the bound itself
    bound = (np.abs(v - m) + np.abs(u - m).max()) * (1 + 1e-9) + 1e-300
    order = np.argsort(-bound, kind="stable")
    block = max(1, entries // q.size)
    for start in range(0, p.size, block):
        rows = order[start:start + block]
        if bound[rows[0]] < best:
            break  # no later row can reach it (a tie still gets its block searched)
        dp = p[rows, None] - q[None, :]
        dv = v[rows, None] - u[None, :]
        dist = np.abs(dp)
        with np.errstate(invalid="ignore", divide="ignore"):
            vn = -(dv.real * dp.real + dv.imag * dp.imag) / dist
        vn = np.where(dist > 0, vn, 0.0)
        if same:
            vn[np.arange(rows.size), rows] = 0.0
        top = float(vn.max())
        if top > 0 and top >= best:
            r, k = np.nonzero(vn == top)
            first = int(np.argmin(rows[r] * q.size + k))  # the first pair in (i, k) order
            i, j = int(rows[r[first]]), int(k[first])
            if top > best or (i, j) < (bi, bk):
                best, bi, bk = top, i, j
    return best, bi, bk


def _warn_caller(warning: ScenarioWarning) -> None:
    """Issue ``warning`` at the first frame outside this package (the caller of build)."""
    level = 2
    frame: FrameType | None = sys._getframe(1)
    while frame is not None and frame.f_globals.get("__name__", "").startswith("sim.scenario"):
        level, frame = level + 1, frame.f_back
    warnings.warn(warning, stacklevel=level)


def _warn_units(ag: Bodies, at: Where) -> None:
    """Headings outside [-2 pi, 2 pi] (degrees where radians are meant), and sizes or
    distances implausible for metres."""
    wild = np.flatnonzero(np.abs(ag.phi) > 2 * math.pi)
    if wild.size:
        shown = ", ".join(f"{named('agents', int(i), ag.names)} {g(float(ag.phi[i]))} rad"
                          for i in wild[:MAX_LISTED])
        more = f" ... and {wild.size - MAX_LISTED} more" if wild.size > MAX_LISTED else ""
        path: FieldPath = ("agents", int(wild[0]), "pose") if ag.explicit else ("agents",)
        _warn_caller(ScenarioWarning(str(at.issue(
            path, f"headings outside [-2 pi, 2 pi]: {shown}{more}; headings are in radians "
            f"(180 degrees is {g(math.pi)} rad)", "heading"))))
    hint = unit_hint(ag)
    if hint:
        _warn_caller(ScenarioWarning(str(at.issue(
            ("agents",), f"sizes or distances implausible for metres{hint}", "units"))))


def warn(ag: Bodies, gains: SafetyGains, obstacles: Rectangles, at: Where,
         obstacle_names: tuple[str, ...]) -> None:
    """Warn about headings and lengths in the wrong unit, and (avoidance on) when mu3 is
    below v_n^2 / (4 (R_a - r_a)) for the initial closing speeds or two boxes start within
    r_a."""
    _warn_units(ag, at)
    if not gains.avoidance:
        return
    n = ag.p.size
    vn, i, j = _max_closing_speed(ag.p, ag.v, ag.p, ag.v, same=True)
    vo, io, ko = _max_closing_speed(ag.p, ag.v, obstacles.c,
                                    np.zeros(len(obstacles), complex), same=False)
    for speed, what in ((vn, f"{named('agents', i, ag.names)} and "
                             f"{named('agents', j, ag.names)}"),
                        (vo, f"{named('agents', io, ag.names)} and "
                             f"{named('obstacles', ko, obstacle_names)}")):
        if speed > 0 and n:
            bound = float(mu3_bound(speed, gains.r_a, gains.R_a))
            if gains.mu3 < bound:
                _warn_caller(ScenarioWarning(str(at.issue(
                    ("gains", "mu3"), f"got {fmt(gains.mu3)}; below the safety bound "
                    f"v_n^2 / (4 (R_a - r_a)) = {g(bound)} for the initial closing speed "
                    f"v_n = {g(speed)} m/s of {what} (docs/paper.md §4): collision-free is "
                    "not guaranteed", "mu3"))))
    r = bounding_radius(ag.l, ag.w)
    a_, b_ = candidate_pairs(ag.p, r, gains.r_a)
    if a_.size:
        sd = _pair_distances(ag, a_, b_)
        close = np.flatnonzero(sd <= gains.r_a)
        if close.size:
            m = int(close[np.argmin(sd[close])])
            extra = close.size - 1
            more = f" ... and {extra} more pair{'s' * (extra > 1)}" if extra else ""
            _warn_caller(ScenarioWarning(str(at.issue(
                ("agents",), f"{named('agents', int(a_[m]), ag.names)} and "
                f"{named('agents', int(b_[m]), ag.names)} start at distance "
                f"{metres(float(sd[m]))} <= r_a = {fmt(gains.r_a)} m, inside the "
                f"avoidance barrier's pole (docs/paper.md §4){more}", "barrier"))))


def controller(setup: Setup[Any], at: Where) -> None:
    """The ``controller:`` block names a class that accepts its options and the run's task
    (an import error, an unknown option or a bad value, named at ``controller``) and returns
    a command the dynamics model takes; velocity targets are not accelerations, so the
    acceleration limits of ``disturbances.actuation`` do not apply to them."""
    spec = setup.controller
    try:
        ctrl = make_controller(spec.kind, spec.target, spec.options)
        ctrl.reset(observed(setup.task(), ctrl))
    except Inapplicable as e:
        raise at.error(("controller", "options"), str(e), INAPPLICABLE) from None
    except ValueError as e:
        field = "target" if row(spec.kind) is None and "target" in str(e) else "options"
        said = str(e)  # a message that says what is allowed keeps its own words
        tail = "see docs/controllers.md"
        tail = f" ({tail})" if "allowed" in said else f"; allowed: {tail}"
        raise at.error(("controller", field), said + tail, "controller") from None
    model = load_dynamics(model_of(setup.dynamics)).model
    if ctrl.command not in model.commands:
        raise at.error(("controller",), f"{type(ctrl).__name__} commands {ctrl.command!r}; "
                       f"allowed for dynamics model {model.name}: "
                       f"{', '.join(model.commands)}", "controller")
    act = setup.disturbances.actuation if setup.disturbances is not None else None
    for name in ("max_accel", "rate_limit"):
        if ctrl.command == VELOCITY and act is not None and getattr(act, name):
            raise at.error(("disturbances", "actuation", name), f"got {getattr(act, name)!r} "
                           f"with {type(ctrl).__name__}, which commands velocity targets; "
                           "allowed: an acceleration limit only for a controller commanding "
                           "accelerations (the wheels limit the velocities)", "controller")

