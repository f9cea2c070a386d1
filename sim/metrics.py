"""Run metrics (docs/paper.md §5).

Clearance, contacts and links decide pass/fail and are taken every control step; the
formation error is a smooth quantity and is computed on the sampled trajectory.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from controllers.sensing import Near
from sim.tally import tally
from sim.world import Clearance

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
        self.data = {k: np.full(steps, np.nan) for k in self.series}
        self.k = 0
        self.lost = np.zeros(len(links), bool)
        self.tv = np.zeros(n)
        self.prev_a: np.ndarray | None = None
        self.effort = 0.0
        self.audit_pairs = 0
        self.avoid_violations = 0
        self.maint_violations = 0
        self.counts: dict[str, int] = {}  # the controller's event counts, summed
        self.maxima: dict[str, float] = {}  # the controller's magnitudes, largest
        self.peak_u = 0.0
        self.worst_entry = 0.0
        self.worst_entry_obstacle = 0.0
        self._inside = np.zeros(0, np.int64)
        self._inside_obs = np.zeros(0, np.int64)

    def record(self, t: float, p: np.ndarray, v: np.ndarray, a: np.ndarray, near: Near,
               counts: Mapping[str, int], maxima: Mapping[str, float], clr: Clearance,
               dt: float) -> None:
        """One control step: the controllers' distances ``near``, pymunk's ``clr``, the
        control ``a`` and what the controller reported (``counts``, ``maxima``)."""
        k, d, n = self.k, self.data, self.n
        (d["min_clear_agents"][k], d["min_clear_obstacles"][k], d["pm_clear_agents"][k],
         d["pm_clear_obstacles"][k], d["max_link_d"][k], d["audit_gap"][k], pairs,
         worst, worst_obstacle, self._inside, self._inside_obs, size, peak) = tally(
            near.i, near.j, near.sd, near.n, near.oi, near.ok, near.osd, near.on,
            near.link_d, clr.i, clr.j, clr.d, clr.oi, clr.ok, clr.od,
            v, a, _NO_CONTROL if self.prev_a is None else self.prev_a, self.tv, self.lost,
            self.R_a, self.R_m, self._inside, self._inside_obs)
        d["tc"][k] = t
        self.audit_pairs += pairs
        self.worst_entry = max(self.worst_entry, worst)
        self.worst_entry_obstacle = max(self.worst_entry_obstacle, worst_obstacle)
        self.prev_a = a
        self.effort += size * dt / n
        self.avoid_violations += counts.get("avoid_violations", 0)
        self.maint_violations += counts.get("maint_violations", 0)
        for key, c in counts.items():
            self.counts[key] = self.counts.get(key, 0) + int(c)
        for key, x in maxima.items():
            self.maxima[key] = max(self.maxima.get(key, -np.inf), float(x))
        self.peak_u = max(self.peak_u, peak)
        self.k += 1

    def trimmed(self) -> dict[str, np.ndarray]:
        return {k: x[: self.k] for k, x in self.data.items()}
