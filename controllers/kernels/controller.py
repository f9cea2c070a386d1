"""The composite controller on the compiled kernels: the same numbers as the reference.

:class:`CompiledController` is a :class:`~controllers.composite.CompositeController` whose
``proximity`` and ``control`` run :mod:`controllers.kernels.law`; the barrier derivatives
run :mod:`controllers.kernels.barrier` (numpy's own ``tan`` and powers on the pairs inside
the barriers' bands).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from controllers.avoidance import dtheta_dd
from controllers.composite import CompositeController, Diagnostics, SafetyGains
from controllers.connectivity import dlambda_dd
from controllers.formation import FormationLaw, Heard, leader_tracking
from controllers.kernels import barrier
from controllers.kernels import law as kernel
from controllers.kernels.neighbours import CompiledNeighbourList
from controllers.neighbours import candidate_pairs_between
from controllers.sensing import Near, Proximity, Rectangles
from controllers.switching import switched_term

__all__ = ["ALL_PAIRS_MAX", "CompiledController", "CompiledProximity"]

#: Up to this many agents every pair is a broad-phase candidate inside the kernel; above
#: it the Verlet list of :class:`~controllers.sensing.Proximity` supplies them. Either way
#: the pairs are exactly those of the reference.
ALL_PAIRS_MAX = 48
#: Up to this many agent-obstacle pairs the kernel tests them all (likewise).
ALL_OBSTACLE_PAIRS_MAX = 4096

_NO_PAIRS = np.zeros(0, np.int64)
_NO_COMPLEX = np.zeros(0, np.complex128)


class CompiledProximity(Proximity):
    """:class:`~controllers.sensing.Proximity` on :func:`controllers.kernels.law.near`, its
    neighbour list compiled too (:class:`~controllers.kernels.neighbours.CompiledNeighbourList`)."""

    neighbour_list = CompiledNeighbourList

    def __init__(self, lengths: np.ndarray, widths: np.ndarray, obstacles: Rectangles,
                 links: np.ndarray, cutoff: float) -> None:
        super().__init__(lengths, widths, obstacles, links, cutoff)
        n = len(self.lengths)
        self._obstacle_rows = np.ascontiguousarray(self._boxes[n:])
        self._obstacle_c = np.asarray(obstacles.c, np.complex128)
        self._obstacle_radius = np.asarray(self.obs_radius, float).reshape(-1)
        self._radius = np.broadcast_to(np.asarray(self.radius, float), (n,)).copy()
        self._links = np.ascontiguousarray(self.links)
        #: every agent-obstacle pair is a candidate inside the kernel (``ALL_OBSTACLE_PAIRS_MAX``)
        self.all_obstacles = n * len(self._obstacle_c) <= ALL_OBSTACLE_PAIRS_MAX

    def __call__(self, p: np.ndarray, phi: np.ndarray) -> Near:
        p = np.asarray(p, np.complex128)
        i, j, oi, ok = self.candidates(p)
        n = len(self.lengths)
        return self.unpack(*kernel.near(
            p, np.asarray(phi, float), self.lengths, self.widths, self._radius,
            self._obstacle_rows, self._obstacle_c, self._obstacle_radius, self._links,
            self.cutoff, i, j, n <= ALL_PAIRS_MAX, oi, ok, self.all_obstacles))

    def candidates(self, p: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The broad phase's candidate agent pairs and agent-obstacle pairs at ``p``
        (complex), empty where the kernel tests them all (``ALL_PAIRS_MAX``,
        :attr:`all_obstacles`)."""
        i = j = oi = ok = _NO_PAIRS
        if len(self.lengths) > ALL_PAIRS_MAX:
            i, j = self.neighbours.superset(p)
        if not self.all_obstacles:
            oi, ok = candidate_pairs_between(p, self._radius, self._obstacle_c,
                                             self._obstacle_radius, self.cutoff)
        return i, j, oi, ok

    @staticmethod
    def unpack(ints: np.ndarray, d: np.ndarray, g: np.ndarray, P: int, Q: int,
               finite: bool) -> Near:
        """:class:`Near` from what :func:`controllers.kernels.law.near` returns."""
        if not finite:
            raise ValueError("proximity: distances and gradients must be finite "
                             "(non-finite poses)")
        o = P + Q
        return Near(ints[:P], ints[P:2 * P], d[:P], g[:P], ints[2 * P:P + o], ints[P + o:],
                    d[P:o], g[P:o], d[o:], g[o:])


class CompiledController(CompositeController):
    """:class:`~controllers.composite.CompositeController` on the compiled kernels.

    Same parameters, same outputs (bit for bit on processors with FMA, see
    :mod:`controllers.kernels.arith`); the gains are checked once, here, by the reference's
    own checks.
    """

    proximity: CompiledProximity

    def __init__(self, law: FormationLaw, *args: object, **kwargs: object) -> None:
        super().__init__(law, *args, **kwargs)  # type: ignore[arg-type]
        self.proximity = CompiledProximity(self.lengths, self.widths, self.obstacles,
                                           self.links, self.cutoff)
        g = self.gains
        empty = np.zeros(0)
        if g.avoidance:
            dtheta_dd(empty, g.r_a, g.R_a, g.mu1, g.delta)
            switched_term(empty, g.mu3, empty, g.eps)
        if g.maintenance:
            dlambda_dd(empty, g.r_m, g.R_m, g.mu2, g.delta)
            switched_term(empty, g.mu4, empty, g.eps)
        self._gains = np.array([g.r_a, g.R_a, g.r_m, g.R_m, g.mu3, g.mu4, g.eps], float)
        self._barrier_gains = np.array(
            [*barrier.avoid_gains(g.r_a, g.R_a, g.mu1, g.delta),
             *barrier.maintain_gains(g.r_m, g.R_m, g.mu2, g.delta)], float)
        self._sensing = np.ascontiguousarray(law.sensing)
        self._comm = np.ascontiguousarray(law.comm)
        self._s = np.ascontiguousarray(law.s)
        self._a = np.ascontiguousarray(law.a, float)
        self._sum_conj_s = np.ascontiguousarray(law.sum_conj_s)
        self._leaders = np.ascontiguousarray(law.leaders, np.int64)
        pr = self.proximity
        flags = [len(self.lengths) <= ALL_PAIRS_MAX, pr.all_obstacles, g.avoidance,
                 g.maintenance, g.obstacle_avoidance]
        self._packed = kernel.pack(
            lengths=self.lengths, widths=self.widths, radius=pr._radius,
            obstacle_rows=pr._obstacle_rows, obstacle_radius=pr._obstacle_radius, a_w=self._a,
            gains=self._gains, barrier_gains=self._barrier_gains,
            scalars=[self.cutoff, law.alpha], links=self.links, sensing=self._sensing,
            comm=self._comm, leaders=self._leaders, flags=flags, obstacle_c=pr._obstacle_c,
            s=self._s, sum_conj_s=self._sum_conj_s)

    def step(self, p: np.ndarray, phi: np.ndarray, v: np.ndarray, dt: float,
             leader_ref: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
             ) -> tuple[np.ndarray, Diagnostics]:
        """:meth:`CompositeController.step`, in one compiled call where the kernel derives
        the barrier derivatives itself (``barrier.LIBM``): the same values as
        ``self.control(self.proximity(p, phi), p, v, dt, leader_ref)``."""
        if not barrier.LIBM:  # the derivatives come between the kernels, from numpy
            return super().step(p, phi, v, dt, leader_ref)
        p = np.asarray(p, np.complex128)
        v = np.asarray(v, np.complex128)
        u_lead, _ = self._lead(p, v, leader_ref, None)
        pr = self.proximity
        i, j, oi, ok = pr.candidates(p)
        ints, d, g, P, Q, finite, rows, active, avoid_viol, maint_viol = kernel.step(
            p, np.asarray(phi, float), v, self.p_tilde, self.v_tilde, *self._packed,
            float(dt), i, j, oi, ok, u_lead)
        return self._finish(pr.unpack(ints, d, g, P, Q, finite), rows, active, avoid_viol,
                            maint_viol)

    def control(self, near: Near, p: np.ndarray, v: np.ndarray, dt: float,
                leader_ref: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                heard: Heard | None = None) -> tuple[np.ndarray, Diagnostics]:
        """:meth:`CompositeController.control`, compiled."""
        g = self.gains
        p = np.asarray(p, np.complex128)
        v = np.asarray(v, np.complex128)
        u_lead, heard = self._lead(p, v, leader_ref, heard)
        sensed = pt_heard = vt_heard = _NO_COMPLEX  # exact: the kernel reads p, p~, v~
        if heard is not None:
            sensed, pt_heard, vt_heard = (np.ascontiguousarray(x, np.complex128) for x in
                                          (heard.sensed, heard.p_tilde, heard.v_tilde))
        keep = slice(None) if g.obstacle_avoidance else slice(0)  # as the reference
        oi, osd, on = near.oi[keep], near.osd[keep], near.on[keep]
        dth, dtho, dl = near.sd, osd, near.link_d  # derived in the kernel where LIBM
        if not barrier.LIBM:
            dth, dtho = _avoid(dth, g), _avoid(dtho, g)
            if g.maintenance:  # eq. (7)'s Lambda'
                dl = _or(barrier.dlambda(dl, g.r_m, g.R_m, g.mu2, g.delta), dl)
        rows, active, avoid_viol, maint_viol = kernel.control(
            p, v, self.p_tilde, self.v_tilde, sensed, pt_heard, vt_heard, self._sensing,
            self._s, self._comm, self._a, self._sum_conj_s, self.law.alpha, self._leaders,
            u_lead, near.i, near.j, near.sd, near.n, dth, oi, osd, on, dtho, self.links,
            near.link_d, near.link_n, dl, self._gains, g.avoidance, g.maintenance, float(dt),
            heard is None, self._barrier_gains, barrier.LIBM)
        return self._finish(near, rows, active, avoid_viol, maint_viol)

    def _lead(self, p: np.ndarray, v: np.ndarray,
              leader_ref: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
              heard: Heard | None) -> tuple[np.ndarray, Heard | None]:
        """The leaders' tracking law (empty without leaders) and ``heard`` with their
        reference v~; sets their v~ to it."""
        lead = self._leaders
        if not len(lead):
            return _NO_COMPLEX, heard
        if leader_ref is None:
            raise ValueError("leader-follower mode needs leader_ref = (p, v, a) per leader")
        p_ref, v_ref, a_ref = leader_ref
        self.v_tilde[lead] = v_ref  # leaders broadcast their reference velocity
        u_lead = np.asarray(leader_tracking(p[lead], v[lead], p_ref, v_ref, a_ref,
                                            self.leader_kp, self.leader_kd), np.complex128)
        return u_lead, self._with_leaders(heard, v_ref)

    def _finish(self, near: Near, rows: np.ndarray, active: np.ndarray, avoid_viol: int,
                maint_viol: int) -> tuple[np.ndarray, Diagnostics]:
        """The accelerations and Diagnostics from the law kernel's rows; keeps p~, v~."""
        # rows[k] rather than unpacking: an ndarray's iterator costs more than its indexing
        self.p_tilde, self.v_tilde = rows[6], rows[7]
        return rows[0], Diagnostics(rows[1], rows[2], rows[3], rows[4], rows[5], active[0],
                                    active[1], near.i, near.j, near.sd, near.n, near.oi,
                                    near.ok, near.osd, near.on, near.link_d, near.link_n,
                                    int(avoid_viol), int(maint_viol))


def _avoid(d: NDArray[np.float64], g: SafetyGains) -> NDArray[np.float64]:
    """Eq. (5)'s Theta' of ``d`` when avoidance acts and some pair is in its band;
    otherwise ``d`` itself, which the kernel does not read."""
    if not g.avoidance:
        return d
    return _or(barrier.dtheta(d, g.r_a, g.R_a, g.mu1, g.delta), d)


def _or(x: NDArray[np.float64] | None, d: NDArray[np.float64]) -> NDArray[np.float64]:
    return d if x is None else x
