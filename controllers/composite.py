"""The composite control law, eq. (3) / eq. (6): a_i = u_if + u_ic + u_ia."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.avoidance import avoidance_control, repulsion
from controllers.connectivity import attraction, maintenance_control
from controllers.formation import FormationLaw, Heard, formation_rates, leader_tracking
from controllers.sensing import Near, Proximity, Rectangles

__all__ = ["CompositeController", "Diagnostics", "Rectangles", "SafetyGains"]


@dataclass(frozen=True)
class SafetyGains:
    """Parameters of the avoidance (eq. 5) and maintenance (eq. 7) terms (docs/paper.md §4).

    Distances are signed rectangle distances ``sd`` (docs/paper.md §2). ``eps`` is the
    boundary layer of ``sgn_eps`` (0 = the paper's sgn); ``delta`` keeps the barriers away
    from their poles. ``obstacle_avoidance`` False drops the agent-obstacle terms of eq. (5)
    and keeps the agent-agent ones (the control that shows what the obstacle terms do).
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
    obstacle_avoidance: bool = True


@dataclass(slots=True)
class Diagnostics:
    """What one control step computed, for metrics and rendering.

    Pair arrays (``pair_i``, ``pair_j``, ``pair_d``, ``pair_n``) cover every agent pair that
    the broad phase cannot rule out within ``report_radius`` (a superset of the pairs with
    ``sd < report_radius``, hence of the avoidance pairs);
    ``obs_i``, ``obs_k``, ``obs_d``, ``obs_n`` the same for agents against obstacles;
    ``link_d`` and ``link_n`` the signed distance and gradient of every maintained link:
    together, the :class:`~controllers.sensing.Near` the step used (:attr:`near`).

    Slotted, not frozen, as :class:`controllers.sensing.Near`: one is made every control
    step.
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
    link_n: np.ndarray
    avoid_violations: int
    maint_violations: int

    @property
    def near(self) -> Near:
        """The distances this step used."""
        return Near(self.pair_i, self.pair_j, self.pair_d, self.pair_n, self.obs_i, self.obs_k,
                    self.obs_d, self.obs_n, self.link_d, self.link_n)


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
        self.obstacles = obstacles if obstacles is not None else Rectangles()
        self.links = (np.zeros((0, 2), np.int64) if links is None
                      else np.asarray(links, np.int64).reshape(-1, 2))
        self.cutoff = max(float(report_radius), gains.R_a)
        self.proximity = Proximity(self.lengths, self.widths, self.obstacles, self.links,
                                   self.cutoff)
        self.leader_kp = leader_kp
        self.leader_kd = leader_kd
        self.p_tilde = np.zeros(law.n, complex)
        self.v_tilde = np.zeros(law.n, complex)
        # communication rows whose sender is a leader, and that leader's place in leaders
        from_leader = np.isin(law.comm[:, 1], law.leaders)
        self._leader_rows = np.flatnonzero(from_leader)
        self._leader_of_row = np.searchsorted(law.leaders, law.comm[from_leader, 1])

    def reset(self, p_tilde0: np.ndarray | None = None,
              v_tilde0: np.ndarray | None = None) -> None:
        """Set the auxiliary states p~ and v~ of eq. (4) (default 0)."""
        n = self.law.n
        self.p_tilde = np.zeros(n, complex) if p_tilde0 is None else np.array(p_tilde0, complex)
        self.v_tilde = np.zeros(n, complex) if v_tilde0 is None else np.array(v_tilde0, complex)

    def step(self, p: np.ndarray, phi: np.ndarray, v: np.ndarray, dt: float,
             leader_ref: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
             ) -> tuple[np.ndarray, Diagnostics]:
        """Accelerations for the measured poses; advances p~ and v~ by ``dt`` (Euler).

        ``leader_ref`` = (p_ref, v_ref, a_ref) for ``law.leaders`` in leader-follower mode.
        """
        return self.control(self.proximity(p, phi), p, v, dt, leader_ref)

    def control(self, near: Near, p: np.ndarray, v: np.ndarray, dt: float,
                leader_ref: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                heard: Heard | None = None) -> tuple[np.ndarray, Diagnostics]:
        """:meth:`step` with the distances already measured (``self.proximity(p, phi)``).

        ``near`` must come from a :class:`~controllers.sensing.Proximity` with the same
        sizes, obstacles, links and cutoff (the observation of
        :class:`controllers.protocol.Sensor` is one). ``heard``: the relative positions
        and messages as the agents received them (None: exact and instant).
        """
        law, g = self.law, self.gains
        n = law.n
        lead = law.leaders
        if len(lead):
            if leader_ref is None:
                raise ValueError("leader-follower mode needs leader_ref = (p, v, a) per leader")
            p_ref, v_ref, a_ref = leader_ref
            self.v_tilde[lead] = v_ref  # leaders broadcast their reference velocity
            heard = self._with_leaders(heard, v_ref)
        u_f, dp_tilde, dv_tilde = formation_rates(law, p, v, self.p_tilde, self.v_tilde, heard)
        if len(lead):
            u_f[lead] = leader_tracking(p[lead], v[lead], p_ref, v_ref, a_ref,
                                        self.leader_kp, self.leader_kd)

        i, j, sd, nij = near.i, near.j, near.sd, near.n
        oi, ok, osd, on, ld, ln = near.oi, near.ok, near.osd, near.on, near.link_d, near.link_n
        zero = np.zeros(n, complex)
        G, u_c, avoid_active, avoid_viol = zero, zero, np.zeros(n, bool), 0
        if g.avoidance:  # eq. (5)
            keep = slice(None) if g.obstacle_avoidance else slice(0)
            rep = repulsion(n, i, j, sd, nij, g.r_a, g.R_a, g.mu1, g.delta,
                            obs_i=oi[keep], obs_d=osd[keep], obs_n=on[keep])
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
                              i, j, sd, nij, oi, ok, osd, on, ld, ln, avoid_viol, maint_viol)

    def _with_leaders(self, heard: Heard | None, v_ref: np.ndarray) -> Heard | None:
        """``heard`` with the leaders' v~ at their reference velocity: a schedule every
        agent knows, so it does not age in transit."""
        if heard is None or not len(self._leader_rows):
            return heard
        vt = heard.v_tilde.copy()
        vt[self._leader_rows] = np.asarray(v_ref, complex)[self._leader_of_row]
        return Heard(heard.sensed, heard.p_tilde, vt)
