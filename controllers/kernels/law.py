"""The composite law's per-step work, compiled: what each agent senses and computes.

Two kernels, each the scalar form of its numpy reference, with the same operations in the
same order (so the same bits; see :mod:`controllers.kernels.arith`):

* :func:`near` is :class:`controllers.sensing.Proximity`: the broad phase (bounding
  circles within the cutoff, then the centre-line shadow gap), and the signed distances of
  the close agent pairs, the close agent-obstacle pairs and every maintained link.
* :func:`control` is :meth:`controllers.composite.CompositeController.control` after the
  barrier derivatives: eq. (4) per agent over its own sensing and communication rows
  (:class:`controllers.formation.LocalAgent`), the sums ``G_i`` (eq. 5) and ``zeta_i``
  (eq. 7) over each agent's pairs, the switched terms and the Euler step of p~, v~.
* :func:`step` is the two in one call, :meth:`CompositeController.step` with the heard
  values exact: at small n a call's dispatch (about 0.1 us an argument) and the records
  between two calls cost more than the arithmetic, so its constant arrays come packed, one
  array per type (:func:`pack`).

The barrier derivatives ``Theta'`` and ``Lambda'`` (:mod:`controllers.kernels.barrier`)
run inside :func:`control` where numpy's ``tan`` and powers are the C library's
(``barrier.LIBM``); elsewhere they come between the two, on numpy's own calls, whose
dispatched loops may round differently from the scalar ones a compiled loop calls.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable
from numpy.typing import ArrayLike

from controllers.kernels.arith import cabs, cdiv_real, cmul
from controllers.kernels.barrier import dlambda_libm, dtheta_libm
from controllers.kernels.cache import cached_njit
from controllers.kernels.distance import centre_line_gap, signed_distance_rows
from controllers.kernels.search import lower_bound_from

__all__ = ["COMPLEX", "FLOATS", "INTS", "control", "near", "pack", "step"]


@register_jitable
def _within(a: complex, ra: float, b: complex, rb: float, cutoff: float) -> bool:
    """Bounding circles of a and b within ``cutoff`` (the reference's exact test)."""
    return (cabs(a.real - b.real, a.imag - b.imag) - ra) - rb <= cutoff


@cached_njit
def near(p: np.ndarray, phi: np.ndarray, lengths: np.ndarray, widths: np.ndarray,
         radius: np.ndarray, obstacle_rows: np.ndarray, obstacle_c: np.ndarray,
         obstacle_radius: np.ndarray, links: np.ndarray, cutoff: float, pair_i: np.ndarray,
         pair_j: np.ndarray, all_pairs: bool, obs_i: np.ndarray, obs_k: np.ndarray,
         all_obstacles: bool) -> tuple:
    """The three pair sets of :class:`controllers.sensing.Near` at ``p``, ``phi``.

    The headings are ``np.exp(1j phi)`` as numpy forms them, fused or not: ``1j phi``'s
    products each have a zero factor, and numba's complex ``exp`` is the C library's
    ``cos`` and ``sin`` of the angle, as numpy's.

    Candidate agent pairs are all pairs (``all_pairs``) or ``pair_i``, ``pair_j`` (a
    neighbour list's superset, sorted); candidate obstacle pairs are all pairs
    (``all_obstacles``) or ``obs_i``, ``obs_k`` (already within the cutoff, sorted). Returns
    ``i, j, oi, ok`` end to end in one int64 array, ``sd, osd, link_d`` in one float array,
    ``n, on, link_n`` in one complex array (one array per type: numba boxes each at about
    0.5 us, a slice costs less), the numbers of pairs and of obstacle pairs, and whether
    every distance and gradient is finite.
    """
    n, k_obs = len(p), len(obstacle_c)
    boxes = np.empty((n + k_obs, 6))
    for a in range(n):
        e = np.exp(1j * phi[a])
        boxes[a, 0], boxes[a, 1] = p[a].real, p[a].imag
        boxes[a, 2], boxes[a, 3] = e.real, e.imag
        boxes[a, 4], boxes[a, 5] = lengths[a], widths[a]
    for a in range(k_obs):
        for c in range(6):
            boxes[n + a, c] = obstacle_rows[a, c]
    m = n * (n - 1) // 2 if all_pairs else len(pair_i)
    i_out, j_out = np.empty(m, np.int64), np.empty(m, np.int64)
    count = 0
    if all_pairs:
        for a in range(n):
            for b in range(a + 1, n):
                if (_within(p[a], radius[a], p[b], radius[b], cutoff)
                        and centre_line_gap(boxes, a, b) <= cutoff):
                    i_out[count], j_out[count] = a, b
                    count += 1
    else:
        for q in range(m):
            a, b = pair_i[q], pair_j[q]
            if (_within(p[a], radius[a], p[b], radius[b], cutoff)
                    and centre_line_gap(boxes, a, b) <= cutoff):
                i_out[count], j_out[count] = a, b
                count += 1
    i_out, j_out = i_out[:count], j_out[:count]
    mo = n * k_obs if all_obstacles else len(obs_i)
    oi_out, ok_out = np.empty(mo, np.int64), np.empty(mo, np.int64)
    count = 0
    for q in range(mo):
        a, b = (q // k_obs, q % k_obs) if all_obstacles else (obs_i[q], obs_k[q])
        if not all_obstacles or _within(p[a], radius[a], obstacle_c[b], obstacle_radius[b],
                                        cutoff):
            oi_out[count], ok_out[count] = a, b
            count += 1
    oi_out, ok_out = oi_out[:count], ok_out[:count]
    sd, nv, ok_pairs = _distances(boxes, i_out, j_out, 0)
    osd, on, ok_obs = _distances(boxes, oi_out, ok_out, n)
    ld, ln, ok_links = _link_distances(boxes, links, i_out, j_out, sd, nv)
    return (np.concatenate((i_out, j_out, oi_out, ok_out)), np.concatenate((sd, osd, ld)),
            np.concatenate((nv, on, ln)), len(i_out), len(oi_out),
            ok_pairs and ok_obs and ok_links)


@register_jitable
def _link_distances(boxes: np.ndarray, links: np.ndarray, i: np.ndarray, j: np.ndarray,
                    sd: np.ndarray, nv: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Signed distances of the links: a link that is also a close pair (``i``, ``j``
    sorted) takes that pair's values, the others are computed.

    Each link is looked up from where the previous one was found
    (:func:`~controllers.kernels.search.lower_bound_from`): a task's links come in the
    order of their keys, and any order gives the same values.
    """
    n = len(boxes)
    keys = i * n + j
    ld = np.empty(len(links))
    ln = np.empty(len(links), np.complex128)
    finite = True
    at, last = 0, -1
    for q in range(len(links)):
        a, b = links[q, 0], links[q, 1]
        key = a * n + b
        at, last = lower_bound_from(keys, key, at, last), key
        if at < len(keys) and keys[at] == key:
            ld[q], ln[q] = sd[at], nv[at]
            continue
        d, nx, ny = signed_distance_rows(boxes, a, b)
        ld[q], ln[q] = d, complex(nx, ny)
        finite &= math.isfinite(d) and math.isfinite(nx) and math.isfinite(ny)
    return ld, ln, finite


@register_jitable
def _distances(boxes: np.ndarray, first: np.ndarray, second: np.ndarray, offset: int
               ) -> tuple[np.ndarray, np.ndarray, bool]:
    """Signed distances and gradients of rows ``first[q]`` and ``offset + second[q]``, and
    whether all are finite."""
    sd = np.empty(len(first))
    nv = np.empty(len(first), np.complex128)
    finite = True
    for q in range(len(first)):
        d, nx, ny = signed_distance_rows(boxes, first[q], offset + second[q])
        sd[q], nv[q] = d, complex(nx, ny)
        finite &= math.isfinite(d) and math.isfinite(nx) and math.isfinite(ny)
    return sd, nv, finite


@register_jitable
def _accumulate(index: np.ndarray, d: np.ndarray, nv: np.ndarray, deriv: np.ndarray,
                on: np.ndarray, acc: np.ndarray) -> None:
    """``acc[index[k]] += -deriv[k] nv[k]`` over the pairs with ``on[k]``, in pair order
    (the reference's ``np.bincount``; the other pairs add exact zeros there)."""
    for k in range(len(d)):
        if on[k]:
            wr, wi = cmul(-deriv[k], 0.0, nv[k].real, nv[k].imag)
            acc[index[k], 0] += wr
            acc[index[k], 1] += wi


@register_jitable
def _switched(u_f: np.ndarray, mu: float, z: np.ndarray, eps: float) -> np.ndarray:
    """``(|u_f| + mu) sgn_eps(z)`` (:func:`controllers.switching.switched_term`)."""
    out = np.empty(len(u_f), np.complex128)
    for a in range(len(u_f)):
        mag = cabs(z[a].real, z[a].imag)
        if eps > 0:
            mag = max(mag, eps)
        sr, si = cdiv_real(z[a].real, z[a].imag, mag) if mag > 0 else (0.0, 0.0)
        c = cabs(u_f[a].real, u_f[a].imag) + mu
        wr, wi = cmul(c, 0.0, sr, si)
        out[a] = complex(wr, wi)
    return out


@register_jitable
def _formation(p: np.ndarray, v: np.ndarray, pt: np.ndarray, vt: np.ndarray,
               sensed: np.ndarray, pt_heard: np.ndarray, vt_heard: np.ndarray,
               sensing: np.ndarray, s: np.ndarray, comm: np.ndarray, a_w: np.ndarray,
               sum_conj_s: np.ndarray, alpha: float, leaders: np.ndarray, u_lead: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (4): ``u_f, dp~, dv~`` (:func:`controllers.formation.formation_rates`), with the
    leaders' ``u_f`` rows replaced by their tracking law ``u_lead``. ``sensed``,
    ``pt_heard``, ``vt_heard``: :class:`controllers.formation.Heard`'s arrays."""
    n = len(p)
    dvt, dpt, msg = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
    for q in range(len(comm)):  # eq. (4), v~ consensus
        i, j = comm[q, 0], comm[q, 1]
        wr, wi = cmul(a_w[q], 0.0, vt_heard[q].real - vt[i].real,
                      vt_heard[q].imag - vt[i].imag)
        dvt[i, 0] += wr
        dvt[i, 1] += wi
    for q in range(len(sensing)):  # eq. (4), p~, and the messages conj(s_ij) p~_i to j
        i, j = sensing[q, 0], sensing[q, 1]
        # -(p_j - p_i) is p_i - p_j exactly
        wr, wi = cmul(s[q].real, s[q].imag, -sensed[q].real, -sensed[q].imag)
        dpt[i, 0] += wr
        dpt[i, 1] += wi
        wr, wi = cmul(s[q].real, -s[q].imag, pt_heard[q].real, pt_heard[q].imag)
        msg[j, 0] += wr
        msg[j, 1] += wi
    u_f = np.empty(n, np.complex128)
    dp = np.empty(n, np.complex128)
    dv = np.empty(n, np.complex128)
    for i in range(n):
        ar, ai = cmul(alpha, 0.0, pt[i].real, pt[i].imag)
        dp[i] = complex(dpt[i, 0] - ar, dpt[i, 1] - ai)
        dv[i] = complex(dvt[i, 0], dvt[i, 1])
        ur, ui = cmul(-sum_conj_s[i].real, -sum_conj_s[i].imag, pt[i].real, pt[i].imag)
        u_f[i] = complex(((ur + msg[i, 0]) + vt[i].real) - v[i].real,
                         ((ui + msg[i, 1]) + vt[i].imag) - v[i].imag)
    for q in range(len(leaders)):
        u_f[leaders[q]] = u_lead[q]
        dp[leaders[q]] = 0.0
        dv[leaders[q]] = 0.0
    return u_f, dp, dv


@register_jitable
def _heard(p: np.ndarray, pt: np.ndarray, vt: np.ndarray, sensing: np.ndarray,
           comm: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:class:`controllers.formation.Heard` when every message arrives exact and instant:
    ``p_j - p_i`` and ``p~_i`` per sensing row, ``v~_j`` per communication row."""
    sensed = np.empty(len(sensing), np.complex128)
    pt_heard = np.empty(len(sensing), np.complex128)
    for q in range(len(sensing)):
        i, j = sensing[q, 0], sensing[q, 1]
        sensed[q] = p[j] - p[i]
        pt_heard[q] = pt[i]
    vt_heard = np.empty(len(comm), np.complex128)
    for q in range(len(comm)):
        vt_heard[q] = vt[comm[q, 1]]
    return sensed, pt_heard, vt_heard


@register_jitable
def _derivatives(pair_d: np.ndarray, pair_dtheta: np.ndarray, obs_d: np.ndarray,
                 obs_dtheta: np.ndarray, link_d: np.ndarray, link_dlambda: np.ndarray,
                 g: np.ndarray, avoidance: bool, maintenance: bool
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``Theta'`` of the pairs and obstacle pairs and ``Lambda'`` of the links where they
    are needed (as :func:`controllers.kernels.barrier.dtheta` and ``dlambda`` decide);
    the arrays passed in where they are not."""
    if avoidance:
        if len(pair_d):
            out, needed = dtheta_libm(pair_d, g[0], g[1], g[2], g[3], g[4])
            if needed:
                pair_dtheta = out
        if len(obs_d):
            out, needed = dtheta_libm(obs_d, g[0], g[1], g[2], g[3], g[4])
            if needed:
                obs_dtheta = out
    if maintenance and len(link_d):
        out, needed = dlambda_libm(link_d, g[5], g[6], g[7], g[8], g[9])
        if needed:
            link_dlambda = out
    return pair_dtheta, obs_dtheta, link_dlambda


@cached_njit
def control(p: np.ndarray, v: np.ndarray, pt: np.ndarray, vt: np.ndarray,
            sensed: np.ndarray, pt_heard: np.ndarray, vt_heard: np.ndarray,
            sensing: np.ndarray, s: np.ndarray, comm: np.ndarray, a_w: np.ndarray,
            sum_conj_s: np.ndarray, alpha: float, leaders: np.ndarray, u_lead: np.ndarray,
            pair_i: np.ndarray, pair_j: np.ndarray, pair_d: np.ndarray, pair_n: np.ndarray,
            pair_dtheta: np.ndarray, obs_i: np.ndarray, obs_d: np.ndarray, obs_n: np.ndarray,
            obs_dtheta: np.ndarray, links: np.ndarray, link_d: np.ndarray,
            link_n: np.ndarray, link_dlambda: np.ndarray, gains: np.ndarray,
            avoidance: bool, maintenance: bool, dt: float, exact: bool,
            barrier_gains: np.ndarray, derive: bool) -> tuple:
    """The composite law for all agents, eq. (3) / eq. (6).

    ``sensed``, ``pt_heard``, ``vt_heard``: :class:`controllers.formation.Heard`'s arrays,
    formed here with ``exact`` (:func:`_heard`). ``pair_dtheta``, ``obs_dtheta``: ``Theta'``
    of the pairs (any values where ``d >= R_a``), ``link_dlambda``: ``Lambda'`` of the links
    (any where ``d <= r_m``), computed here with ``derive`` (:func:`_derivatives`, only where
    ``barrier.LIBM``) from ``barrier_gains`` = ``avoid_gains`` then ``maintain_gains``.
    ``gains`` = ``r_a, R_a, r_m, R_m, mu3, mu4, eps``. Returns the rows
    ``a, u_f, u_c, u_a, G, zeta, p~ + dt dp~, v~ + dt dv~`` of one ``(8, n)`` array, the
    rows ``avoid_active, maint_active`` of one ``(2, n)`` array, and the avoidance and
    maintenance violations (one array per type: numba boxes each at about 0.5 us).
    """
    r_a, R_a, r_m, R_m, mu3, mu4, eps = gains
    n = len(p)
    if exact:
        sensed, pt_heard, vt_heard = _heard(p, pt, vt, sensing, comm)
    if derive:
        pair_dtheta, obs_dtheta, link_dlambda = _derivatives(
            pair_d, pair_dtheta, obs_d, obs_dtheta, link_d, link_dlambda, barrier_gains,
            avoidance, maintenance)
    u_f, dp, dv = _formation(p, v, pt, vt, sensed, pt_heard, vt_heard, sensing, s, comm,
                             a_w, sum_conj_s, alpha, leaders, u_lead)
    zero = np.zeros(n, np.complex128)
    G, u_c, zeta, u_a = zero, zero, zero, zero
    avoid_active, maint_active = np.zeros(n, np.bool_), np.zeros(n, np.bool_)
    avoid_viol = maint_viol = 0
    if avoidance:  # eq. (5): G_i = (sum over pairs at i) - (at j) + (obstacles)
        si, sj, so = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
        on = pair_d < R_a
        _accumulate(pair_i, pair_d, pair_n, pair_dtheta, on, si)
        _accumulate(pair_j, pair_d, pair_n, pair_dtheta, on, sj)
        on_obs = obs_d < R_a
        _accumulate(obs_i, obs_d, obs_n, obs_dtheta, on_obs, so)
        G = np.empty(n, np.complex128)
        for a in range(n):
            G[a] = complex((si[a, 0] - sj[a, 0]) + so[a, 0], (si[a, 1] - sj[a, 1]) + so[a, 1])
        for q in range(len(pair_d)):
            if on[q]:
                avoid_active[pair_i[q]] = avoid_active[pair_j[q]] = True
            avoid_viol += pair_d[q] <= r_a
        for q in range(len(obs_d)):
            if on_obs[q]:
                avoid_active[obs_i[q]] = True
            avoid_viol += obs_d[q] <= r_a
        u_c = _switched(u_f, mu3, G, eps)
    if maintenance and len(links):  # eq. (7)
        si, sj = np.zeros((n, 2)), np.zeros((n, 2))
        on = link_d > r_m
        _accumulate(links[:, 0], link_d, link_n, link_dlambda, on, si)
        _accumulate(links[:, 1], link_d, link_n, link_dlambda, on, sj)
        zeta = np.empty(n, np.complex128)
        for a in range(n):
            zeta[a] = complex(si[a, 0] - sj[a, 0], si[a, 1] - sj[a, 1])
        for q in range(len(link_d)):
            if on[q]:
                maint_active[links[q, 0]] = maint_active[links[q, 1]] = True
            maint_viol += link_d[q] >= R_m
        u_a = _switched(u_f, mu4, zeta, eps)
    rows = np.empty((8, n), np.complex128)
    for a in range(n):
        rows[0, a] = (u_f[a] + u_c[a]) + u_a[a]  # eq. (3) / eq. (6)
        rows[1, a], rows[2, a], rows[3, a] = u_f[a], u_c[a], u_a[a]
        rows[4, a], rows[5, a] = G[a], zeta[a]
        pr, pi = cmul(dt, 0.0, dp[a].real, dp[a].imag)
        rows[6, a] = complex(pt[a].real + pr, pt[a].imag + pi)
        vr, vi = cmul(dt, 0.0, dv[a].real, dv[a].imag)
        rows[7, a] = complex(vt[a].real + vr, vt[a].imag + vi)
    active = np.empty((2, n), np.bool_)
    active[0], active[1] = avoid_active, maint_active
    return rows, active, avoid_viol, maint_viol


#: The constant arrays of :func:`step`, laid end to end in one array per type by
#: :func:`pack` (``scalars`` = ``cutoff, alpha``; ``flags`` = ``all_pairs, all_obstacles,
#: avoidance, maintenance, obstacle_avoidance``).
FLOATS = ("lengths", "widths", "radius", "obstacle_rows", "obstacle_radius", "a_w", "gains",
          "barrier_gains", "scalars")
INTS = ("links", "sensing", "comm", "leaders", "flags")
COMPLEX = ("obstacle_c", "s", "sum_conj_s")
_I0 = len(FLOATS) + 1  # where the ints' bounds start in pack's ``at``
_C0 = _I0 + len(INTS) + 1  # ... and the complex ones'


def pack(**arrays: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The arrays named in :data:`FLOATS`, :data:`INTS` and :data:`COMPLEX`, flattened end to
    end per type, and ``at``: the bounds of each (``at[k]:at[k + 1]``, the floats', then the
    ints', then the complex arrays')."""
    groups = [[np.asarray(arrays[name], dtype).ravel() for name in names]
              for names, dtype in ((FLOATS, np.float64), (INTS, np.int64),
                                   (COMPLEX, np.complex128))]
    at = np.concatenate([np.cumsum([0] + [len(x) for x in g]) for g in groups])
    floats, ints, cplx = (np.ascontiguousarray(np.concatenate(g)) for g in groups)
    return floats, ints, cplx, at.astype(np.int64)


@register_jitable
def _part(flat: np.ndarray, at: np.ndarray, k: int) -> np.ndarray:
    return flat[at[k]:at[k + 1]]


@cached_njit
def step(p: np.ndarray, phi: np.ndarray, v: np.ndarray, pt: np.ndarray, vt: np.ndarray,
         floats: np.ndarray, ints: np.ndarray, cplx: np.ndarray, at: np.ndarray, dt: float,
         pair_i: np.ndarray, pair_j: np.ndarray, obs_i: np.ndarray, obs_k: np.ndarray,
         u_lead: np.ndarray) -> tuple:
    """:func:`near`, then :func:`control` on its pairs with the heard values exact and the
    barrier derivatives derived (where ``barrier.LIBM``), in one call: the same values.

    ``floats``, ``ints``, ``cplx``, ``at``: :func:`pack` of the constant arrays; ``pair_i``,
    ``pair_j``, ``obs_i``, ``obs_k`` and ``u_lead`` as for :func:`near` and :func:`control`.
    Returns :func:`near`'s six values, then :func:`control`'s four (empty where some
    distance is not finite: no control is computed then).
    """
    lengths, widths, radius = _part(floats, at, 0), _part(floats, at, 1), _part(floats, at, 2)
    obstacle_rows = np.ascontiguousarray(_part(floats, at, 3)).reshape(-1, 6)
    obstacle_radius, a_w = _part(floats, at, 4), _part(floats, at, 5)
    gains, barrier_gains = _part(floats, at, 6), _part(floats, at, 7)
    cutoff, alpha = _part(floats, at, 8)[0], _part(floats, at, 8)[1]
    links = np.ascontiguousarray(_part(ints, at, _I0)).reshape(-1, 2)
    sensing = np.ascontiguousarray(_part(ints, at, _I0 + 1)).reshape(-1, 2)
    comm = np.ascontiguousarray(_part(ints, at, _I0 + 2)).reshape(-1, 2)
    leaders, flags = _part(ints, at, _I0 + 3), _part(ints, at, _I0 + 4)
    obstacle_c, s = _part(cplx, at, _C0), _part(cplx, at, _C0 + 1)
    sum_conj_s = _part(cplx, at, _C0 + 2)
    all_pairs, all_obstacles = flags[0] != 0, flags[1] != 0
    avoidance, maintenance, keep = flags[2] != 0, flags[3] != 0, flags[4] != 0
    out_i, d, g, P, Q, finite = near(p, phi, lengths, widths, radius, obstacle_rows,
                                     obstacle_c, obstacle_radius, links, cutoff, pair_i,
                                     pair_j, all_pairs, obs_i, obs_k, all_obstacles)
    if not finite:
        return (out_i, d, g, P, Q, finite, np.empty((8, 0), np.complex128),
                np.empty((2, 0), np.bool_), 0, 0)
    o = P + Q
    kept = Q if keep else 0  # the obstacle terms off: as if no obstacle were near
    oi, osd, on = out_i[2 * P:2 * P + kept], d[P:P + kept], g[P:P + kept]
    heard = np.empty(0, np.complex128)  # exact: control forms them
    rows, active, avoid_viol, maint_viol = control(
        p, v, pt, vt, heard, heard, heard, sensing, s, comm, a_w, sum_conj_s, alpha, leaders,
        u_lead, out_i[:P], out_i[P:2 * P], d[:P], g[:P], d[:P], oi, osd, on, osd, links,
        d[o:], g[o:], d[o:], gains, avoidance, maintenance, dt, True, barrier_gains, True)
    return out_i, d, g, P, Q, finite, rows, active, avoid_viol, maint_viol
