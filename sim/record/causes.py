"""What preceded each contact and each lost link of a run, from its own records
(docs/comparison.md, "Why a contender collides").

An event is a pymunk contact (a ``begin`` event of the audit) or a maintained link reaching
``R_m`` (once per link). It happened between two control samples; the causes are looked for
at the sample before it (what the controller computed and held over the interval) and
across the interval:

* ``qp_infeasible``: the agent's CBF QP (or its group's) had no point satisfying its rows
  and the least-violation rule relaxed them (:class:`controllers.cbf.CbfDetail`); the
  evidence is the relaxation (m/s^2) and, where the pair had one, its row (``row``: ``b``
  and the ``w`` the input applied gave it).
* ``barrier_row_met``: the pair's CBF row (:meth:`controllers.cbf.CbfDetail.achieved_rows`)
  was met by the input applied at the sample before, ``active`` when it held with equality:
  the row's model of the step (headings held fixed, the distance linearised at its closest
  features) did not foresee the contact. The evidence is ``b``, ``w`` and ``active``.
* ``no_barrier_row``: the pair had no CBF row at the sample before (farther apart than the
  filter's sensing radius); the evidence is its signed distance then.
* ``velocity_untracked``: the ``orca`` controller's velocity for an agent of the pair needed
  more acceleration than its bound gave, so the acceleration was clipped short of it
  (:class:`controllers.orca.OrcaDetail`); the evidence is the agents.
* ``barrier_cancelled``: the paper's ``G_i`` (eq. 5) was below :data:`CANCELLED_BELOW` of
  its largest single term (opposing neighbours cancelled,
  :func:`controllers.avoidance.cancellation`), or ``sgn(G_i)`` did not point away from the
  box it then touched. Only where eq. (5) acts.
* ``entry_speed_above_mu3``: the pair entered ``R_a`` closing faster than ``mu3`` stops
  (``mu3 < v_n^2 / (4 (R_a - r_a))``, :func:`controllers.avoidance.mu3_bound`). Only where
  eq. (5) acts.
* ``entry_speed_above_cbf``: the pair entered the ``cbf`` filter's sensing radius closing
  faster than ``a1 (R - r_safe)`` (under ``barrier: braking``: the speed whose braking
  distance is ``R - r_safe``), outside the safe set of its barrier
  (:meth:`controllers.cbf.CbfController.entry_rule`). Only under ``cbf``.
* ``vertex_switch``: the closest features of the two boxes changed between the sample and
  the event (:func:`controllers.geometry.closest_features`) and the distance's gradient
  turned by more than :data:`SWITCH_DEGREES`: the distance was not smooth across the
  interval and the direction the safety term acted on was no longer the one that mattered.
* ``none found`` when none of these holds.

Per step the recorder keeps a reference to the step's record and the closing speeds of the
pairs that entered ``R_a`` (found by the step recorder's compiled tally); the causes are
computed only when an event happens.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.avoidance import cancellation, mu3_bound
from controllers.composite import SafetyGains
from controllers.filtering import BarrierRows
from controllers.geometry import Features, closest_features, signed_distance
from controllers.protocol import Controller, EntryRule
from controllers.registry import row
from controllers.sensing import Rectangles
from sim.core.info import StepInfo
from sim.core.summary import Failures
from sim.record.metrics import StepRecorder, closing_speed
from sim.record.tally import entries
from sim.world.space import AGENT_AGENT, Contact

__all__ = ["ACTIVE_RTOL", "CANCELLED_BELOW", "CAUSES", "FIRST", "NONE_FOUND", "SWITCH_DEGREES",
           "CauseRecorder", "EntryRule", "Guard", "rules", "why"]

#: The causes, in the order they are listed.
CAUSES = ("avoidance_off", "maintenance_off", "qp_infeasible", "barrier_row_met",
          "no_barrier_row", "velocity_untracked", "barrier_cancelled",
          "entry_speed_above_mu3", "entry_speed_above_cbf", "vertex_switch")
NONE_FOUND = "none found"
#: ``|G_i|`` below this fraction of its largest term counts as cancelled.
CANCELLED_BELOW = 0.2
#: A change of the closest features counts as a switch when the distance's gradient turned
#: by more than this between the two instants (parallel edges trade closest vertices
#: without turning it).
SWITCH_DEGREES = 10.0
#: A row met within this relative margin (of ``1 + |b|``) holds with equality (``active``).
ACTIVE_RTOL = 1e-9
#: Events whose evidence the block lists; the rest are counted.
FIRST = 5


@dataclass(frozen=True)
class Guard:
    """Which causes apply to a controller (:func:`rules`).

    ``barrier``: eq. (5) acts (``barrier_cancelled`` is looked for); ``entry``: its
    entry-speed rule, or None; ``agents``, ``obstacles``: whether the paper's law has a term
    that keeps two agents, an agent and an obstacle apart (False: ``avoidance_off``);
    ``links``: whether it has one that holds a link below R_m (False: ``maintenance_off``;
    also for the cbf filter, which has no connectivity constraint). True for any other
    controller, whose safety is its own.
    """

    barrier: bool
    entry: EntryRule | None
    agents: bool = True
    obstacles: bool = True
    links: bool = True


def rules(kind: str, controller: Controller, gains: SafetyGains) -> Guard:
    """Which causes apply to ``controller`` of ``kind``, from the safety terms of its row
    (:data:`controllers.registry.BUILTIN`) and the scenario's gains: whether eq. (5) acts
    (the ``avoidance`` term with ``gains.avoidance``), which pairs no term keeps apart (a
    kind without ``avoidance`` or ``filter``, or the gain switched off) and whether a term
    holds its links (``maintenance`` with ``gains.maintenance``; a filter holds none); the
    entry-speed rule is the controller's own (:meth:`Controller.entry_rule`). A user class
    (no row) keeps its safety to itself: every guard on."""
    r = row(kind)
    entry = controller.entry_rule()
    if r is None:
        return Guard(False, entry)
    links = "maintenance" in r.terms and gains.maintenance
    if "filter" in r.terms:
        return Guard(False, entry, links=links)
    avoid = "avoidance" in r.terms and gains.avoidance
    if not avoid:
        return Guard(False, None, agents=False, obstacles=False, links=links)
    return Guard(True, entry, obstacles="obstacle_avoidance" in r.terms
                 and gains.obstacle_avoidance, links=links)


@dataclass(frozen=True)
class _Event:
    t: float
    kind: str
    i: int
    j: int
    obstacle: bool


class CauseRecorder:
    """The events of a run and their causes (module docstring).

    Parameters
    ----------
    gains : SafetyGains
        The scenario's gains (``r_a``, ``R_a``, ``mu1``, ``mu3``, ``delta``, ``R_m``).
    lengths, widths : ndarray of float, (n,)
        The agents' sizes.
    obstacles : Rectangles
        The static obstacles.
    links : ndarray of int64, (K, 2)
        The maintained links.
    guard : Guard
        Which causes apply (:func:`rules`).
    """

    def __init__(self, gains: SafetyGains, lengths: np.ndarray, widths: np.ndarray,
                 obstacles: Rectangles, links: np.ndarray, guard: Guard) -> None:
        self.gains, self.guard = gains, guard
        # read every step: held as plain floats
        self._R_m, self._R_a = gains.R_m, gains.R_a
        self._radius = None if guard.entry is None else guard.entry.radius
        self.lengths, self.widths, self.obstacles = lengths, widths, obstacles
        self.links = links
        self.n = len(lengths)
        self._prev: StepInfo | None = None
        none = np.zeros(0, np.int64)
        self._inside = (none, none)  # keys of the pairs inside a radius of its own
        self._entry: dict[tuple[bool, int], float] = {}  # speed at the latest entry, by key
        self._lost = np.zeros(len(links), bool)
        self.count = 0
        self.by_cause: Counter[str] = Counter()
        self.first: list[dict[str, Any]] = []

    def record(self, info: StepInfo, metrics: StepRecorder) -> None:
        """One control step, after ``metrics`` recorded it: explain its events from the
        step before, then note the pairs that entered the entry rule's radius (those that
        entered ``R_a`` the step recorder's tally found; another radius, found here)."""
        if info.contacts or metrics.largest_link >= self._R_m:
            for ev in self._events(info):
                self._add(ev, self._explain(ev, info))
        if self._radius is not None:
            keys, speeds, okeys, ospeeds = (metrics.entered if self._radius == self._R_a
                                            else self._entered(info, self._radius))
            if len(keys) or len(okeys):
                for obstacle, k, x in ((False, keys, speeds), (True, okeys, ospeeds)):
                    for key, speed in zip(k.tolist(), x.tolist(), strict=True):
                        self._entry[obstacle, key] = speed
        self._prev = info

    def _events(self, info: StepInfo) -> list[_Event]:
        """This step's contacts, then the links that reached ``R_m`` for the first time."""
        events = [self._contact(c) for c in info.contacts]
        crossed = info.near.link_d >= self.gains.R_m
        new = np.flatnonzero(crossed & ~self._lost)
        self._lost |= crossed
        return events + [_Event(info.t, "link_lost", int(self.links[k, 0]),
                                int(self.links[k, 1]), False) for k in new]

    def block(self) -> Failures:
        """summary.json's ``failures``: ``events`` (how many), ``by_cause`` (events per
        cause; an event may have several), ``first`` (the first :data:`FIRST` events with
        their causes and evidence)."""
        order = [*CAUSES, NONE_FOUND]
        return {"events": self.count,
                "by_cause": {c: self.by_cause[c] for c in order if self.by_cause[c]},
                "first": self.first}

    def _contact(self, c: Contact) -> _Event:
        if c.kind == AGENT_AGENT:
            return _Event(c.t, "contact", min(c.i, c.j), max(c.i, c.j), False)
        return _Event(c.t, "contact", c.i, c.j, True)

    def _add(self, ev: _Event, evidence: dict[str, dict[str, Any]]) -> None:
        causes = [c for c in CAUSES if c in evidence] or [NONE_FOUND]
        self.count += 1
        self.by_cause.update(causes)
        if len(self.first) < FIRST:
            self.first.append({"t": ev.t, "kind": ev.kind, "pair": [ev.i, ev.j],
                               "obstacle": ev.obstacle, "causes": causes,
                               "evidence": evidence})

    def _entered(self, info: StepInfo, radius: float) -> tuple[np.ndarray, ...]:
        """The pairs that entered ``radius`` at this step (keys and closing speeds, agents
        then obstacles), by the step recorder's kernel."""
        near, v, n = info.near, info.v, self.n
        _, now, keys, speeds = entries(near.i, near.j, near.sd, near.n, v, False, n, radius,
                                       self._inside[0])
        _, onow, okeys, ospeeds = entries(near.oi, near.ok, near.osd, near.on, v, True, n,
                                          radius, self._inside[1])
        self._inside = (now, onow)
        return keys, speeds, okeys, ospeeds

    def _explain(self, ev: _Event, now: StepInfo) -> dict[str, dict[str, Any]]:
        """The evidence of each cause that holds for ``ev``, by cause."""
        before = self._prev
        if before is None:  # touching at the start: nothing preceded it
            return {}
        out: dict[str, dict[str, Any]] = {}
        if ev.kind == "contact" and not (self.guard.obstacles if ev.obstacle
                                         else self.guard.agents):
            out["avoidance_off"] = {"obstacle": ev.obstacle}
        if ev.kind == "link_lost" and not self.guard.links:
            out["maintenance_off"] = {}
        detail = before.report.detail
        agents = (ev.i,) if ev.obstacle else (ev.i, ev.j)
        infeasible = getattr(detail, "infeasible", None)
        slack = getattr(detail, "slack", None)
        if infeasible is not None and slack is not None:
            bad = [a for a in agents if infeasible[a]]
            if bad:
                out["qp_infeasible"] = {"agents": bad, "slack": max(float(slack[a]) for a in bad)}
        (f0, sd, n0), (f1, _, n1) = self._geometry(ev, before), self._geometry(ev, now)
        achieved = getattr(detail, "achieved_rows", None)
        if achieved is not None and ev.kind == "contact":
            out.update(self._barrier_row(ev, achieved(), sd, out.get("qp_infeasible")))
        clipped = getattr(detail, "clipped", None)
        if clipped is not None:
            short = [a for a in agents if clipped[a]]
            if short:
                out["velocity_untracked"] = {"agents": short}
        grads = [(ev.i, n0)] if ev.obstacle else [(ev.i, n0), (ev.j, -n0)]
        if ev.kind == "contact":
            if self.guard.barrier and sd < self.gains.R_a:
                out.update(self._cancelled(before, grads))
            if self.guard.entry is not None:
                out.update(self._entry_speed(ev, before, sd, n0))
        turn = float(np.degrees(abs(np.angle(n1 * np.conj(n0)))))
        if f0.direction != f1.direction and turn > SWITCH_DEGREES:
            out["vertex_switch"] = {"before": [f0.vertex, f0.feature],
                                    "after": [f1.vertex, f1.feature], "turn_degrees": turn}
        return out

    @staticmethod
    def _barrier_row(ev: _Event, rows: BarrierRows, sd: float,
                     infeasible: dict[str, Any] | None) -> dict[str, dict[str, Any]]:
        """The pair's CBF row at the sample before, where its signed distance was ``sd``:
        ``barrier_row_met`` (with ``active``), ``no_barrier_row``, or, where the row was not
        met, the row added to ``infeasible``'s evidence."""
        if ev.obstacle:
            at = np.flatnonzero((rows.oi == ev.i) & (rows.ok == ev.j))
            b, w = rows.ob[at], rows.ow[at]
        else:
            at = np.flatnonzero(((rows.i == ev.i) & (rows.j == ev.j))
                                | ((rows.i == ev.j) & (rows.j == ev.i)))
            b, w = rows.b[at], rows.w[at]
        if not len(at):
            return {"no_barrier_row": {"sd": sd}}
        row = {"b": float(b[0]), "w": float(w[0])}
        tol = ACTIVE_RTOL * (1.0 + abs(row["b"]))  # the QP's halves sum with rounding
        if row["w"] < row["b"] - tol:
            if infeasible is not None:
                infeasible["row"] = row
            return {}
        return {"barrier_row_met": row | {"active": row["w"] - row["b"] <= tol}}

    def _cancelled(self, before: StepInfo, grads: list[tuple[int, complex]]
                   ) -> dict[str, dict[str, Any]]:
        """``barrier_cancelled``: an agent of the pair whose ``G_i`` (eq. 5) was cancelled,
        or did not point away from the other box, at the sample before the contact."""
        g, d = self.gains, before.report.detail
        ratio = cancellation(d.G, d.pair_i, d.pair_j, d.pair_d, g.r_a, g.R_a, g.mu1, g.delta,
                             d.obs_i, d.obs_d)
        found = {}
        for a, nv in grads:
            Ga = complex(d.G[a])
            away = (nv.conjugate() * Ga).real / abs(Ga) if Ga != 0 else 0.0
            if ratio[a] < CANCELLED_BELOW or away <= 0:
                found[str(a)] = {"ratio": float(ratio[a]), "away": float(away)}
        return {"barrier_cancelled": found} if found else {}

    def _entry_speed(self, ev: _Event, before: StepInfo, sd: float, n0: complex
                     ) -> dict[str, dict[str, Any]]:
        """The entry-speed cause: the pair's closing speed at its latest entry into the
        rule's radius (or, entering within the last interval, at the sample before, where
        its distance was ``sd`` and its gradient ``n0``)."""
        rule, g, n = self.guard.entry, self.gains, self.n
        assert rule is not None
        key = (True, ev.j * n + ev.i) if ev.obstacle else (False, ev.i * n + ev.j)
        speed = self._entry.get(key)
        if sd >= rule.radius:  # it entered and touched within one step
            dv = before.v[ev.i] - (0 if ev.obstacle else before.v[ev.j])
            speed = float(closing_speed(np.asarray(n0), np.asarray(dv)))
        limit = rule.limit_obstacle if ev.obstacle else rule.limit
        if speed is None or not speed > limit:
            return {}
        evidence: dict[str, Any] = {"entry_speed": speed, "limit": limit}
        if rule.cause == "entry_speed_above_mu3":
            evidence |= {"mu3": g.mu3, "mu3_needed": float(mu3_bound(speed, g.r_a, g.R_a))}
        return {rule.cause: evidence}

    def _geometry(self, ev: _Event, s: StepInfo) -> tuple[Features, float, complex]:
        """The event's pair at ``s``: its closest features, signed distance and gradient
        (w.r.t. agent ``i``)."""
        i, j = ev.i, ev.j
        a = (s.p[i], s.phi[i], self.lengths[i], self.widths[i])
        if ev.obstacle:
            o = self.obstacles
            b = (o.c[j], o.phi[j], o.l[j], o.w[j])
        else:
            b = (s.p[j], s.phi[j], self.lengths[j], self.widths[j])
        sd, nv = signed_distance(*a, *b)
        return closest_features(*a, *b), float(sd), complex(nv)


def why(entry: Mapping[str, Any]) -> str:
    """The table's ``why`` cell: the events (contacts and lost links) and how many of them
    each cause preceded, most frequent first (``none`` for "none found"); ``-`` without
    events."""
    f = entry.get("failures")
    if not f or not f["events"]:
        return "-"
    ranked = sorted(f["by_cause"].items(), key=lambda kv: (-kv[1], kv[0]))  # records sort keys
    causes = ", ".join(f"{'none' if c == NONE_FOUND else c} {k}" for c, k in ranked)
    return f"{f['events']}: {causes}"
