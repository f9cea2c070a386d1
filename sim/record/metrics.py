"""Run metrics (docs/paper.md §5).

Clearance, contacts and links decide pass/fail and are taken every control step; the
formation error is a smooth quantity and is computed on the sampled trajectory.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from controllers.sensing import Near
from sim.core.info import StepInfo
from sim.core.summary import PeakSpeed
from sim.record.tally import split, tally
from sim.world.space import Clearance

_NO_CONTROL = np.zeros(0, complex)  # prev_a before the first step


def settle_time(t: np.ndarray, err: np.ndarray, tol: float) -> float | None:
    """First time after which ``err`` stays below ``tol`` to the end (None if it never does)."""
    above = np.flatnonzero(~(err < tol))
    if len(above) == 0:
        return float(t[0])
    if above[-1] == len(err) - 1:
        return None
    return float(t[above[-1] + 1])


def closing_speed(nij: np.ndarray, dv: np.ndarray) -> np.ndarray:
    """-d(sd)/dt for pairs with gradient ``nij`` (w.r.t. the first box) and ``dv = v_i - v_j``.

    Positive when the boxes approach. Headings are not controlled, so the rotational part of
    d(sd)/dt is ignored.
    """
    return -(nij.conj() * dv).real


def agreement(ci: np.ndarray, cj: np.ndarray, cd: np.ndarray, pi: np.ndarray,
              pj: np.ndarray, pd: np.ndarray) -> tuple[float, int]:
    """Largest |controllers' sd - pymunk's d| over separated pairs seen by both, and how many.

    ``(ci, cj, cd)`` and ``(pi, pj, pd)`` are pair rows, one row per pair ``(i, j)``.
    """
    base = int(max(cj.max(initial=0), pj.max(initial=0))) + 1  # keys i * base + j unique
    _, a, b = np.intersect1d(ci * base + cj, pi * base + pj, assume_unique=True,
                             return_indices=True)
    sep = (cd[a] > 0) & (pd[b] > 0)
    if not sep.any():
        return 0.0, 0
    return float(np.max(np.abs(cd[a][sep] - pd[b][sep]))), int(sep.sum())


class StepRecorder:
    """Per-control-step series, preallocated for ``steps`` steps."""

    series = ("tc", "min_clear_agents", "min_clear_obstacles", "pm_clear_agents",
              "pm_clear_obstacles", "max_link_d", "audit_gap")

    def __init__(self, steps: int, n: int, links: np.ndarray, R_a: float, R_m: float) -> None:
        self.n = n
        self.R_a, self.R_m = R_a, R_m
        self._series = np.full((len(self.series), steps), np.nan)
        self.data = dict(zip(self.series, self._series, strict=True))  # rows of _series
        self.k = 0
        self.lost = np.zeros(len(links), bool)
        self.tv = np.zeros(n)
        self.prev_a: np.ndarray | None = None
        # audited pairs, worst entry speed (agents, obstacles), effort, peak |u|, the
        # largest |v| (value, agent, t)
        self._acc = np.zeros(8)
        self.counts: dict[str, int] = {}  # the controller's event counts, summed
        self.maxima: dict[str, float] = {}  # the controller's magnitudes, largest
        self._inside = np.zeros(0, np.int64)
        self._inside_obs = np.zeros(0, np.int64)
        none = np.zeros(0, np.int64)
        #: The pairs that entered R_a at the last step: agents' keys ``i n + j`` and their
        #: closing speeds, then agent i against obstacle k as ``k n + i`` and theirs.
        self.entered: tuple[np.ndarray, ...] = (none, np.zeros(0), none, np.zeros(0))
        self._steps = steps
        self.events: dict[str, np.ndarray] = {}  # per disturbance event, its value per step

    @property
    def audit_pairs(self) -> int:
        """Pairs whose two clearances were compared, over all steps."""
        return int(self._acc[0])

    @property
    def largest_link(self) -> float:
        """The largest maintained-link distance at the last step (-inf without links)."""
        return float(self._series[5, self.k - 1]) if self.k else -np.inf

    @property
    def worst_entry(self) -> float:
        """Largest closing speed of two agents entering ``R_a`` of each other."""
        return float(self._acc[1])

    @property
    def worst_entry_obstacle(self) -> float:
        """Largest closing speed of an agent entering ``R_a`` of an obstacle."""
        return float(self._acc[2])

    @property
    def effort(self) -> float:
        """Sum over steps of ``dt`` times the mean ``|u|^2`` over agents."""
        return float(self._acc[3])

    @property
    def peak_u(self) -> float:
        """Largest ``|u|`` of any agent at any step."""
        return float(self._acc[4])

    @property
    def peak_speed(self) -> PeakSpeed:
        """The largest ``|v|`` of any agent at any step (m/s), the agent and the time."""
        value, agent, t = self._acc[5:]
        return {"value": float(value), "agent": int(agent), "t": float(t)}

    @property
    def avoid_violations(self) -> int:
        return self.counts.get("avoid_violations", 0)

    @property
    def maint_violations(self) -> int:
        return self.counts.get("maint_violations", 0)

    def record(self, info: StepInfo, dt: float) -> None:
        """One control step: its true distances, pymunk's clearance, the commanded control
        and what the controller reported."""
        self.add(info.t, dt, info.near, info.clearance, info.v, info.u, info.report.counts,
                 info.report.maxima, info.events)

    def add(self, t: float, dt: float, near: Near, clr: Clearance, v: np.ndarray,
            a: np.ndarray, counts: Mapping[str, int], maxima: Mapping[str, float],
            events: Mapping[str, float]) -> None:
        """:meth:`record` of the step's parts: the true distances ``near``, pymunk's
        clearance ``clr``, the velocities ``v``, the commanded control ``a``, the
        controller's event counts and magnitudes, and what the disturbances did."""
        self._inside, self._inside_obs, *entered = split(tally(
            self._series, self._acc, self.k, t, dt,
            near.i, near.j, near.sd, near.n, near.oi, near.ok, near.osd, near.on,
            near.link_d, clr.i, clr.j, clr.d, clr.oi, clr.ok, clr.od,
            v, a, _NO_CONTROL if self.prev_a is None else self.prev_a, self.tv, self.lost,
            self.R_a, self.R_m, self._inside, self._inside_obs))
        self.entered = (entered[0], entered[1], entered[2], entered[3])
        self.prev_a = a
        for key, c in counts.items():
            self.counts[key] = self.counts.get(key, 0) + int(c)
        for key, x in maxima.items():
            self.maxima[key] = max(self.maxima.get(key, -np.inf), float(x))
        for key, value in events.items():
            series = self.events.get(key)
            if series is None:
                series = self.events[key] = np.zeros(self._steps)
            series[self.k] = value
        self.k += 1

    def trimmed(self) -> dict[str, np.ndarray]:
        """The per-step series so far; each disturbance event as ``event_<name>``."""
        out = {k: x[: self.k] for k, x in self.data.items()}
        out.update({f"event_{k}": x[: self.k] for k, x in self.events.items()})
        return out
