"""The composite control law, eq. (3) / eq. (6): a_i = u_if + u_ic + u_ia."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from controllers.avoidance import avoidance_control, repulsion
from controllers.connectivity import attraction, maintenance_control
from controllers.formation import FormationLaw, formation_rates, leader_tracking
from controllers.geometry import (
    NeighbourList,
    bounding_radius,
    box_table,
    candidate_pairs_between,
    centre_line_gap,
    signed_distance_indexed,
)


@dataclass(frozen=True)
class SafetyGains:
    """Parameters of the avoidance (eq. 5) and maintenance (eq. 7) terms (docs/paper.md §4).

    Distances are signed rectangle distances ``sd`` (docs/paper.md §2). ``eps`` is the
    boundary layer of ``sgn_eps`` (0 = the paper's sgn); ``delta`` keeps the barriers away
    from their poles.
    """

    r_a: float
    R_a: float
    mu1: float
    mu3: float
    r_m: float
    R_m: float
    mu2: float
    mu4: float
    eps: float = 0.0
    delta: float = 1e-3
    avoidance: bool = True
    maintenance: bool = True


@dataclass(frozen=True)
class Rectangles:
    """Static rectangles (obstacles): centres (complex), headings, lengths, widths."""

    c: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    phi: np.ndarray = field(default_factory=lambda: np.zeros(0))
    l: np.ndarray = field(default_factory=lambda: np.zeros(0))  # noqa: E741
    w: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __len__(self) -> int:
        return len(self.c)


@dataclass(frozen=True)
class Diagnostics:
    """What one control step computed, for metrics and rendering.

    Pair arrays (``pair_i``, ``pair_j``, ``pair_d``, ``pair_n``) cover every agent pair that
    the broad phase cannot rule out within ``report_radius`` (a superset of the pairs with
    ``sd < report_radius``, hence of the avoidance pairs);
    ``obs_i``, ``obs_k``, ``obs_d``, ``obs_n`` the same for agents against obstacles;
    ``link_d`` the signed distance of every maintained link.
    """

    u_f: np.ndarray
    u_c: np.ndarray
    u_a: np.ndarray
    G: np.ndarray
    zeta: np.ndarray
    avoid_active: np.ndarray
    maint_active: np.ndarray
    pair_i: np.ndarray
    pair_j: np.ndarray
    pair_d: np.ndarray
    pair_n: np.ndarray
    obs_i: np.ndarray
    obs_k: np.ndarray
    obs_d: np.ndarray
    obs_n: np.ndarray
    link_d: np.ndarray
    avoid_violations: int
    maint_violations: int


class CompositeController:
    """The distributed law of eq. (3)/(6), evaluated for all agents at once.

    Each agent's acceleration uses only its own state, its sensing in-neighbours' relative
    positions, its communication messages (``formation_rates``; ``LocalAgent`` proves the
    vectorized form distributed) and the distances to boxes it can sense (avoidance:
    d < R_a; maintenance: its maintained links).

    Parameters
    ----------
    law : FormationLaw
        Formation maneuvering, eq. (4).
    gains : SafetyGains
        Avoidance (eq. 5) and maintenance (eq. 7) parameters.
    lengths, widths : (n,) arrays
        Box sizes of the agents.
    obstacles : Rectangles
        Static obstacles (avoidance term only).
    links : (K, 2) int array
        Maintained pairs i < j (eq. 7 acts on these).
    report_radius : float
        Every pair with ``sd`` below this is reported in ``Diagnostics`` (for clearance
        metrics); at least ``gains.R_a``.
    leader_kp, leader_kd : float
        Tracking gains of the leaders in leader-follower mode.
    """

    def __init__(self, law: FormationLaw, gains: SafetyGains, lengths: np.ndarray,
                 widths: np.ndarray, obstacles: Rectangles | None = None,
                 links: np.ndarray | None = None, *, report_radius: float = 0.0,
                 leader_kp: float = 4.0, leader_kd: float = 4.0) -> None:
        self.law = law
        self.gains = gains
        self.lengths = np.asarray(lengths, float)
        self.widths = np.asarray(widths, float)
        self.radius = bounding_radius(self.lengths, self.widths)
        self.obstacles = obstacles if obstacles is not None else Rectangles()
        self.obs_radius = bounding_radius(self.obstacles.l, self.obstacles.w)
        obs_rows = box_table(self.obstacles.c, np.exp(1j * self.obstacles.phi),
                             self.obstacles.l, self.obstacles.w)
        self._boxes = np.concatenate([np.zeros((len(self.lengths), 6)), obs_rows])
        self.links = (np.zeros((0, 2), np.int64) if links is None
                      else np.asarray(links, np.int64).reshape(-1, 2))
        self.cutoff = max(float(report_radius), gains.R_a)
        # Verlet skin: agents move ~0.01-0.02 m per step, so a list lasts many steps.
        self.neighbours = NeighbourList(self.radius, self.cutoff, skin=0.5 * self.cutoff)
        n = law.n
        self._link_key = self.links[:, 0] * n + self.links[:, 1]
        self.leader_kp = leader_kp
        self.leader_kd = leader_kd
        self.p_tilde = np.zeros(law.n, complex)
        self.v_tilde = np.zeros(law.n, complex)

    def reset(self, p_tilde0: np.ndarray | None = None,
              v_tilde0: np.ndarray | None = None) -> None:
        """Set the auxiliary states p~ and v~ of eq. (4) (default 0)."""
        n = self.law.n
        self.p_tilde = np.zeros(n, complex) if p_tilde0 is None else np.array(p_tilde0, complex)
        self.v_tilde = np.zeros(n, complex) if v_tilde0 is None else np.array(v_tilde0, complex)

    def _distances(self, p: np.ndarray, phi: np.ndarray) -> tuple[np.ndarray, ...]:
        """Signed distances of close agent pairs, close agent-obstacle pairs and links.

        One ``signed_distance_indexed`` call for all three sets (per-call numpy overhead,
        not arithmetic, dominates at small N); a link that is also a close pair is computed
        once.
        """
        L, W, obs, n = self.lengths, self.widths, self.obstacles, self.law.n
        e = np.exp(1j * phi)  # one rotation per box, shared by all its pairs
        i, j = self.neighbours(p)
        near = centre_line_gap(p[i], e[i], L[i], W[i], p[j], e[j], L[j], W[j]) <= self.cutoff
        i, j = i[near], j[near]
        oi, ok = candidate_pairs_between(p, self.radius, obs.c, self.obs_radius, self.cutoff)
        # Pairs are sorted, so their keys are too: find the links among them.
        key = i * n + j
        at = np.minimum(np.searchsorted(key, self._link_key), max(len(key) - 1, 0))
        shared = key[at] == self._link_key if len(key) else np.zeros(len(self.links), bool)
        own = np.flatnonzero(~shared)  # links that are not close pairs: computed after them
        cut = len(i) + len(oi)
        at[own] = cut + np.arange(len(own))  # where each link's distance lands
        # Agents in rows 0..n-1 of the table, obstacles after them.
        self._boxes[:n] = box_table(p, e, L, W)
        li, lj = self.links[own, 0], self.links[own, 1]
        sd, nvec = signed_distance_indexed(self._boxes, np.concatenate([i, oi, li]),
                                           np.concatenate([j, n + ok, lj]))
        k = len(i)
        return (i, j, sd[:k], nvec[:k], oi, ok, sd[k:cut], nvec[k:cut], sd[at], nvec[at])

    def step(self, p: np.ndarray, phi: np.ndarray, v: np.ndarray, dt: float,
             leader_ref: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
             ) -> tuple[np.ndarray, Diagnostics]:
        """Accelerations for the measured poses; advances p~ and v~ by ``dt`` (Euler).

        ``leader_ref`` = (p_ref, v_ref, a_ref) for ``law.leaders`` in leader-follower mode.
        """
        law, g = self.law, self.gains
        n = law.n
        lead = law.leaders
        if len(lead):
            if leader_ref is None:
                raise ValueError("leader-follower mode needs leader_ref = (p, v, a) per leader")
            p_ref, v_ref, a_ref = leader_ref
            self.v_tilde[lead] = v_ref  # leaders broadcast their reference velocity
        u_f, dp_tilde, dv_tilde = formation_rates(law, p, v, self.p_tilde, self.v_tilde)
        if len(lead):
            u_f[lead] = leader_tracking(p[lead], v[lead], p_ref, v_ref, a_ref,
                                        self.leader_kp, self.leader_kd)

        i, j, sd, nij, oi, ok, osd, on, ld, ln = self._distances(p, phi)
        zero = np.zeros(n, complex)
        G, u_c, avoid_active, avoid_viol = zero, zero, np.zeros(n, bool), 0
        if g.avoidance:  # eq. (5)
            rep = repulsion(n, i, j, sd, nij, g.r_a, g.R_a, g.mu1, g.delta,
                            obs_i=oi, obs_d=osd, obs_n=on)
            G, avoid_active = rep.G, rep.active
            avoid_viol = int(rep.violations + rep.obstacle_violations)
            u_c = avoidance_control(u_f, G, g.mu3, g.eps)
        zeta, u_a, maint_active, maint_viol = zero, zero, np.zeros(n, bool), 0
        li, lj = self.links[:, 0], self.links[:, 1]
        if g.maintenance and len(li):  # eq. (7)
            att = attraction(n, li, lj, ld, ln, g.r_m, g.R_m, g.mu2, g.delta)
            zeta, maint_active, maint_viol = att.zeta, att.active, int(att.violations)
            u_a = maintenance_control(u_f, zeta, g.mu4, g.eps)

        a = u_f + u_c + u_a  # eq. (3) / eq. (6)
        self.p_tilde = self.p_tilde + dt * dp_tilde
        self.v_tilde = self.v_tilde + dt * dv_tilde
        return a, Diagnostics(u_f, u_c, u_a, G, zeta, avoid_active, maint_active,
                              i, j, sd, nij, oi, ok, osd, on, ld, avoid_viol, maint_viol)
