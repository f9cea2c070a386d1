"""Run metrics (docs/paper.md §5).

Clearance, contacts and links decide pass/fail and are taken every control step; the
formation error is a smooth quantity and is computed on the sampled trajectory.
"""

from __future__ import annotations

import numpy as np

from controllers.composite import Diagnostics
from sim.world import Clearance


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
        self.worst_entry = 0.0
        self.worst_entry_obstacle = 0.0
        self._inside = np.zeros(0, np.int64)
        self._inside_obs = np.zeros(0, np.int64)

    def record(self, t: float, p: np.ndarray, v: np.ndarray, a: np.ndarray,
               diag: Diagnostics, clr: Clearance, dt: float) -> None:
        k, d, n = self.k, self.data, self.n
        d["tc"][k] = t
        d["min_clear_agents"][k] = diag.pair_d.min(initial=np.inf)
        d["min_clear_obstacles"][k] = diag.obs_d.min(initial=np.inf)
        d["pm_clear_agents"][k] = clr.d.min(initial=np.inf)
        d["pm_clear_obstacles"][k] = clr.od.min(initial=np.inf)
        d["max_link_d"][k] = diag.link_d.max(initial=-np.inf)
        gap, cnt = agreement(diag.pair_i, diag.pair_j, diag.pair_d, clr.i, clr.j, clr.d)
        ogap, ocnt = agreement(diag.obs_i, diag.obs_k, diag.obs_d, clr.oi, clr.ok, clr.od)
        d["audit_gap"][k] = max(gap, ogap)
        self.audit_pairs += cnt + ocnt
        self.lost |= diag.link_d >= self.R_m
        if self.prev_a is not None:
            self.tv += np.abs(a - self.prev_a)
        self.prev_a = a
        self.effort += float(np.sum(np.abs(a) ** 2)) * dt / n
        self.avoid_violations += diag.avoid_violations
        self.maint_violations += diag.maint_violations
        self._entries(diag, v)
        self.k += 1

    def _entries(self, diag: Diagnostics, v: np.ndarray) -> None:
        """Closing speed of pairs that enter Psi^a (d < R_a) this step (docs/paper.md §4)."""
        inside = diag.pair_d < self.R_a
        i, j = diag.pair_i[inside], diag.pair_j[inside]
        speed, self._inside = _entry_speed(i * self.n + j, self._inside,
                                           diag.pair_n[inside], v[i] - v[j])
        self.worst_entry = max(self.worst_entry, speed)
        inside = diag.obs_d < self.R_a
        oi, ok = diag.obs_i[inside], diag.obs_k[inside]
        speed, self._inside_obs = _entry_speed(ok * self.n + oi, self._inside_obs,
                                               diag.obs_n[inside], v[oi])
        self.worst_entry_obstacle = max(self.worst_entry_obstacle, speed)

    def trimmed(self) -> dict[str, np.ndarray]:
        return {k: x[: self.k] for k, x in self.data.items()}


def _entry_speed(keys: np.ndarray, before: np.ndarray, nvec: np.ndarray, dv: np.ndarray
                 ) -> tuple[float, np.ndarray]:
    """Largest closing speed among pairs (``keys``) not inside the region before (0 if none),
    and the keys to remember for the next step."""
    new = ~np.isin(keys, before, assume_unique=True)
    speed = float(closing_speed(nvec[new], dv[new]).max(initial=0.0))
    return speed, keys
