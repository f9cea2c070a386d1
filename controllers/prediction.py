"""Predicted outcome of a run: every box at its predicted final pose (docs/paper.md §3, §4).

The linear closed loop of eq. (4) ends at a formation that the initial state fixes:

* leaderless: ``p(t) -> w1 beta + w2 1 + vbar t 1``
  (:func:`~controllers.laplacian.predicted_formation`); the drift ``vbar t`` moves every box
  alike, so it changes no distance between agents and is dropped from the poses;
* leader-follower: the leaders sit at their reference positions ``p_l`` and the followers at
  ``-L_ff^-1 L_fl p_l`` (:meth:`~controllers.formation.FormationLaw.follower_formation`).

The law does not steer headings, so the final headings are the initial ones. The avoidance
term (eq. 5) acts while two boxes, or a box and an obstacle, are closer than ``R_a`` and the
maintenance term (eq. 7) keeps every maintained link below ``R_m``: a predicted formation
with two boxes within ``R_a``, a box within ``R_a`` of an obstacle, or a link at ``R_m`` or
beyond is not an equilibrium of the full law, and the run cannot reach it. Static obstacles
are checked at the end of the run: the leaderless formation has drifted by ``vbar t`` then
(:func:`obstacle_distance`); only the final poses are checked, not the way there.

This is the linear loop's prediction: while the switched terms (eqs. 5, 7) and contacts are
silent, ``u^H (p + v)`` for ``u`` in ``span{1, beta}`` moves only with ``v~``, so the run ends
at exactly this ``w1``; every push of a switched term or a contact moves it.

Scale. With ``arg w1`` kept, the boxes at ``s exp(i arg w1) beta`` (translations do not matter)
are at least ``R_a`` apart for every scale ``s`` from :func:`scale_needed` on, and every link
stays below ``R_m`` up to :func:`scale_limit`.

Pure numpy + scipy: no simulator imports.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controllers.formation import FormationLaw
from controllers.geometry import (
    bounding_radius,
    box_table,
    signed_distance,
    signed_distance_indexed,
)
from controllers.laplacian import fit_formation, predicted_formation
from controllers.neighbours import candidate_pairs, candidate_pairs_between
from controllers.sensing import Rectangles
from controllers.spectrum import settling_rate

__all__ = [
    "NUMPY",
    "Prediction",
    "Separation",
    "final_positions",
    "least_distance",
    "link_distances",
    "obstacle_distance",
    "pairs_within",
    "predict",
    "scale_limit",
    "scale_needed",
]

#: Relative width at which the scale bisections stop.
SCALE_RTOL = 1e-9

Pair = tuple[int, int]


@dataclass(frozen=True, eq=False)
class Prediction:
    """The predicted final formation and what it means for the barriers.

    Attributes
    ----------
    leaderless : bool
        True in leaderless mode, False in leader-follower mode.
    p : ndarray of complex, (n,)
        Predicted final centres (leaderless: ``w1 beta + w2``, drift dropped).
    phi : ndarray of float, (n,)
        Final headings (the initial ones).
    w1, w2 : complex
        The formation ``p ~ w1 beta + w2`` (leader-follower: fitted to ``p``).
    vbar : complex
        Drift velocity of the formation (leader-follower: mean of the leaders' reference
        velocities, 0 when none were given).
    R_a, R_m : float
        Avoidance and maintenance radii the prediction was checked against.
    least_distance : float
        Least signed distance between two agents at ``p`` (``inf`` for one agent).
    least_pair : tuple of int or None
        The pair ``(i, j)``, ``i < j``, at ``least_distance``.
    close_pairs : int
        Number of agent pairs with signed distance ``<= R_a`` at ``p``.
    max_link_distance : float or None
        Largest signed distance of a maintained link at ``p`` (None without links).
    max_link_pair : tuple of int or None
        That link.
    scale_needed : float
        Least ``|w1|`` (``arg w1`` kept) at which every agent pair is at least ``R_a`` apart.
    scale_pair : tuple of int or None
        The pair that sets ``scale_needed`` (the last one to clear ``R_a``).
    scale_limit : float
        Largest ``|w1|`` at which every link is below ``R_m`` (``inf`` without links).
    obstacle_distance : float
        Least signed distance between a box and a static obstacle at the end of the run
        (``p`` plus the drift until then), when some box is within ``R_a`` of one (``inf``
        otherwise).
    obstacle_pair : tuple of int or None
        The ``(agent, obstacle)`` at ``obstacle_distance``.
    sigma_low : float
        ``sigma_3(L_s)`` (leaderless) or ``sigma_min(L_ff)`` (leader-follower).
    decay_rate : float
        Decay rate (1/s) of the slowest mode of the linear loop (docs/paper.md §3): the
        least :func:`~controllers.spectrum.settling_rate` over ``[sigma_low, sigma_max]``
        (taken at both ends), about ``sigma_low^2 / alpha``.
    initial_error : float
        The formation error at ``p0`` (docs/paper.md §5).
    leave_law : tuple of int
        Agents that stop following the law during the run (a fault); the predicted final
        formation assumes every agent follows it to the end, so with any it predicts
        nothing (set by the caller, who knows the run's faults; default none).
    """

    leaderless: bool
    p: NDArray[np.complex128]
    phi: NDArray[np.float64]
    w1: complex
    w2: complex
    vbar: complex
    R_a: float
    R_m: float
    least_distance: float
    least_pair: Pair | None
    close_pairs: int
    max_link_distance: float | None
    max_link_pair: Pair | None
    scale_needed: float
    scale_pair: Pair | None
    scale_limit: float
    obstacle_distance: float
    obstacle_pair: Pair | None
    sigma_low: float
    decay_rate: float
    initial_error: float
    leave_law: tuple[int, ...] = ()

    def settle_time(self, tolerance: float) -> float:
        """Time for the slowest mode to bring the formation error from
        :attr:`initial_error` to ``tolerance``: ``ln(e0 / tol) / decay_rate`` (0 when it
        starts below it; ``inf`` at rate 0). An upper estimate: only the share of the
        error in the slowest mode decays this slowly."""
        if self.initial_error <= tolerance:
            return 0.0
        if self.decay_rate <= 0:
            return float("inf")
        return float(np.log(self.initial_error / tolerance) / self.decay_rate)

    @property
    def separated(self) -> bool:
        """No two agents within ``R_a`` of each other at the predicted poses."""
        return self.least_distance > self.R_a

    @property
    def links_held(self) -> bool:
        """Every maintained link below ``R_m`` at the predicted poses."""
        return self.max_link_distance is None or self.max_link_distance < self.R_m

    @property
    def clear_of_obstacles(self) -> bool:
        """No box within ``R_a`` of an obstacle at the end of the run."""
        return self.obstacle_distance > self.R_a

    @property
    def reachable(self) -> bool:
        """The predicted formation is an equilibrium of the full law: separated, links held,
        clear of the obstacles."""
        return self.separated and self.links_held and self.clear_of_obstacles


def final_positions(
    law: FormationLaw,
    p0: ArrayLike,
    v0: ArrayLike,
    pt0: ArrayLike,
    vt0: ArrayLike,
    leader_positions: ArrayLike | None = None,
    leader_velocities: ArrayLike | None = None,
) -> tuple[NDArray[np.complex128], complex, complex, complex]:
    """Predicted final centres and the formation ``(w1, w2, vbar)`` they make.

    Parameters
    ----------
    law : FormationLaw
        The formation law.
    p0, v0, pt0, vt0 : array_like of complex, (n,)
        Initial ``p, v, p~, v~``.
    leader_positions : array_like of complex, optional
        Leader-follower mode: the leaders' reference positions at the final time, in the
        order of ``law.leaders`` (required there, ignored when leaderless).
    leader_velocities : array_like of complex, optional
        Leader-follower mode: their reference velocities then (only for ``vbar``).

    Returns
    -------
    p : ndarray of complex, (n,)
        Leaderless: ``w1 beta + w2`` (the drift ``vbar t`` dropped); leader-follower: the
        leaders at ``leader_positions``, the followers at ``-L_ff^-1 L_fl p_l``.
    w1, w2 : complex
        Leaderless: the projection of docs/paper.md §3; leader-follower: fitted to ``p``.
    vbar : complex
        Drift (leader-follower: mean of ``leader_velocities``, 0 if not given).

    Raises
    ------
    ValueError
        Leader-follower mode without ``leader_positions``, or with one per leader missing.
    """
    beta = law.beta
    if not law.leaders.size:
        w1, w2, vbar = predicted_formation(p0, v0, pt0, vt0,
                                           law.L_c if law.dense else law.sparse_L_c, beta)
        return w1 * beta + w2, w1, w2, vbar
    if leader_positions is None:
        raise ValueError("leader-follower mode needs the leaders' final reference positions")
    p_l = np.asarray(leader_positions, np.complex128).ravel()
    if p_l.size != law.leaders.size:
        raise ValueError(f"{p_l.size} leader positions for {law.leaders.size} leaders")
    p = np.empty(law.n, np.complex128)
    p[law.leaders] = p_l
    p[law.followers] = law.follower_formation(p_l)
    fw1, fw2, _ = fit_formation(p, beta)
    vbar = 0j if leader_velocities is None else complex(
        np.asarray(leader_velocities, np.complex128).mean())
    return p, complex(fw1), complex(fw2), vbar


def _table(p: ArrayLike, phi: ArrayLike, lengths: ArrayLike,
           widths: ArrayLike) -> NDArray[np.float64]:
    return box_table(p, np.exp(1j * np.asarray(phi, float)), lengths, widths)


def pairs_within(
    p: ArrayLike, phi: ArrayLike, lengths: ArrayLike, widths: ArrayLike, cutoff: float
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64]]:
    """Agent pairs ``i < j`` with signed distance ``<= cutoff`` and their distances.

    Parameters
    ----------
    p : array_like of complex, (n,)
        Centres.
    phi, lengths, widths : array_like of float, (n,)
        Headings, lengths, widths.
    cutoff : float
        Largest signed distance kept.

    Returns
    -------
    i, j : ndarray of int64
        The pairs, sorted lexicographically.
    sd : ndarray of float
        Their signed distances (docs/paper.md §2).
    """
    p = np.asarray(p, np.complex128).ravel()
    radius = bounding_radius(lengths, widths)
    i, j = candidate_pairs(p, radius, cutoff)  # a superset: bounding circles within cutoff
    sd, _ = signed_distance_indexed(_table(p, phi, lengths, widths), i, j)
    keep = sd <= cutoff
    return i[keep], j[keep], sd[keep]


#: cKDTree's default leaf size. A tree of at most this many points is one leaf that a query
#: scans in index order: its pair is the first agent at the least distance and that agent's
#: first nearest, which the all-pairs search of :func:`_nearest_pair` finds too, ties included.
_TREE_LEAF = 16


def _nearest_pair(p: NDArray[np.complex128]) -> tuple[int, int]:
    """The two agents with the nearest centres (``p.size >= 2``; a k-d tree's answer)."""
    if p.size <= _TREE_LEAF:  # all pairs: cheaper than importing scipy.spatial
        dx, dy = p.real[:, None] - p.real, p.imag[:, None] - p.imag
        d2 = dx * dx + dy * dy  # the tree's squared distance
        np.fill_diagonal(d2, np.inf)
        a = int(np.argmin(np.sqrt(d2.min(axis=1))))  # the tree returns the square roots
        return a, int(np.argmin(d2[a]))
    from scipy.spatial import cKDTree

    xy = np.column_stack([p.real, p.imag])
    dist, idx = cKDTree(xy).query(xy, k=2)
    a = int(np.argmin(dist[:, 1]))
    b = int(idx[a, 1])
    if b == a:  # coincident centres: the tree may list the point itself second
        b = int(idx[a, 0])
    return a, b


def _least_bound(p: NDArray[np.complex128], phi: ArrayLike, lengths: ArrayLike,
                 widths: ArrayLike) -> float:
    """An upper bound on the least signed distance: that of the nearest centres (``-inf``
    for fewer than two agents)."""
    if p.size < 2:
        return -np.inf
    a, b = _nearest_pair(p)
    return float(signed_distance_indexed(_table(p, phi, lengths, widths), [a], [b])[0][0])


def _least(i: NDArray[np.int64], j: NDArray[np.int64],
           sd: NDArray[np.float64]) -> tuple[float, Pair | None]:
    if not sd.size:
        return float("inf"), None
    m = int(np.argmin(sd))
    return float(sd[m]), (int(i[m]), int(j[m]))


def least_distance(
    p: ArrayLike, phi: ArrayLike, lengths: ArrayLike, widths: ArrayLike
) -> tuple[float, Pair | None]:
    """Least signed distance between two agents and the pair at it.

    Any pair's distance bounds the least from above; the pair with the nearest centres gives
    that bound, and :func:`pairs_within` it holds the minimiser. Cost ~ ``n log n`` plus the
    pairs within that bound.

    Parameters
    ----------
    p : array_like of complex, (n,)
        Centres.
    phi, lengths, widths : array_like of float, (n,)
        Headings, lengths, widths.

    Returns
    -------
    distance : float
        ``inf`` for fewer than two agents.
    pair : tuple of int or None
        ``(i, j)``, ``i < j``; the first in lexicographic order on ties.
    """
    p = np.asarray(p, np.complex128).ravel()
    return _least(*pairs_within(p, phi, lengths, widths, _least_bound(p, phi, lengths, widths)))


def link_distances(
    p: ArrayLike, phi: ArrayLike, lengths: ArrayLike, widths: ArrayLike, links: ArrayLike
) -> NDArray[np.float64]:
    """Signed distance of every maintained link ``(i, j)`` (rows of ``links``, shape (K, 2))."""
    links = np.asarray(links, np.int64).reshape(-1, 2)
    sd, _ = signed_distance_indexed(_table(p, phi, lengths, widths), links[:, 0], links[:, 1])
    return sd


def obstacle_distance(
    p: ArrayLike, phi: ArrayLike, lengths: ArrayLike, widths: ArrayLike,
    obstacles: Rectangles, cutoff: float,
) -> tuple[float, Pair | None]:
    """Least signed distance between a box and an obstacle, when some pair is within
    ``cutoff``, and the ``(agent, obstacle)`` at it (first in lexicographic order on ties).

    Returns ``(inf, None)`` when no box comes within ``cutoff`` of an obstacle (bounding
    circles decide which pairs are measured).
    """
    p = np.asarray(p, np.complex128).ravel()
    if not len(obstacles) or not p.size:
        return float("inf"), None
    i, k = candidate_pairs_between(p, bounding_radius(lengths, widths), obstacles.c,
                                   bounding_radius(obstacles.l, obstacles.w), cutoff)
    if not i.size:
        return float("inf"), None
    phi, lengths, widths = (np.asarray(x, float).ravel() for x in (phi, lengths, widths))
    sd, _ = signed_distance(p[i], phi[i], lengths[i], widths[i], obstacles.c[k],
                            obstacles.phi[k], obstacles.l[k], obstacles.w[k])
    m = int(np.argmin(sd))  # the pairs come sorted: the first on ties
    return float(sd[m]), (int(i[m]), int(k[m]))


@dataclass(frozen=True)
class Separation:
    """The two tests the scale bisections make, on boxes at ``p``, ``phi`` with the sizes.

    ``closer(p, phi, lengths, widths, bound)``: some pair of boxes is at a signed distance
    below ``bound``. ``beyond(p, phi, lengths, widths, links, bound)``: some link is at
    ``bound`` or more. :data:`NUMPY` is the reference;
    ``controllers.kernels.prediction.COMPILED`` answers the same on compiled loops.
    """

    closer: Callable[[ArrayLike, ArrayLike, ArrayLike, ArrayLike, float], bool]
    beyond: Callable[[ArrayLike, ArrayLike, ArrayLike, ArrayLike, ArrayLike, float], bool]


def _closer(p: ArrayLike, phi: ArrayLike, lengths: ArrayLike, widths: ArrayLike,
            bound: float) -> bool:
    return not bool(np.all(pairs_within(p, phi, lengths, widths, bound)[2] >= bound))


def _beyond(p: ArrayLike, phi: ArrayLike, lengths: ArrayLike, widths: ArrayLike,
            links: ArrayLike, bound: float) -> bool:
    return bool(np.any(link_distances(p, phi, lengths, widths, links) >= bound))


#: The bisections' tests on the numpy signed distances.
NUMPY = Separation(_closer, _beyond)


def _threshold(test: Callable[[float], bool], lo: float, hi: float) -> tuple[float, float]:
    """Bracket ``(lo, hi)`` of the scale where a monotone ``test`` turns from False to True.

    ``test(s)`` must be False below some scale and True from it on; ``lo`` (>= 0) must not
    exceed that scale and ``hi`` (> ``lo``) is a first guess above it, doubled until ``test``
    holds. Then bisects until ``hi - lo <= SCALE_RTOL hi``. ``hi = inf`` when ``test`` never
    holds below the float range.
    """
    while not test(hi):
        lo, hi = hi, 2.0 * hi
        if not np.isfinite(hi):
            return lo, float("inf")
    while hi - lo > SCALE_RTOL * hi:
        mid = 0.5 * (lo + hi)
        if test(mid):
            hi = mid
        else:
            lo = mid
    return lo, hi


def _inner_radius(lengths: ArrayLike, widths: ArrayLike) -> NDArray[np.float64]:
    """Radius of the largest circle inside each box: ``min(l, w) / 2``."""
    return 0.5 * np.minimum(np.asarray(lengths, float), np.asarray(widths, float))


def scale_needed(
    beta: ArrayLike, rotation: float, phi: ArrayLike, lengths: ArrayLike, widths: ArrayLike,
    R_a: float, separation: Separation = NUMPY,
) -> tuple[float, Pair | None]:
    """Least scale ``s`` at which the boxes at ``s exp(i rotation) beta`` are ``R_a`` apart.

    Monotone, so bisection finds it: with headings fixed, the signed distance of two boxes is
    the signed distance of their centre offset ``x`` from the Minkowski difference ``K`` of
    the boxes, a convex octagon symmetric about 0 (docs/paper.md §2). Here
    ``x = s exp(i rotation) (beta_i - beta_j)`` runs along a ray from 0 as ``s`` grows. Inside
    ``K`` the depth ``min_k (h_k - |x . n_k|)`` over its edge normals never grows along that
    ray; outside, the distance from a convex set containing the ray's origin never shrinks.
    So every pair's distance, and the least of them, is non-decreasing in ``s``.

    Parameters
    ----------
    beta : array_like of complex, (n,)
        Desired formation.
    rotation : float
        ``arg w1`` (rad), kept.
    phi, lengths, widths : array_like of float, (n,)
        Headings, lengths, widths.
    R_a : float
        Distance every pair must reach (> 0).
    separation : Separation
        What tests a scale (:data:`NUMPY`, or its compiled twin: the same answers).

    Returns
    -------
    scale : float
        The least ``|w1|``, to relative precision ``SCALE_RTOL`` (from above).
    pair : tuple of int or None
        The pair that clears ``R_a`` last: the closest at the lower end of the final bracket.
    """
    shape = np.exp(1j * rotation) * np.asarray(beta, np.complex128).ravel()
    if shape.size < 2:
        return 0.0, None

    def apart(s: float) -> bool:
        return not separation.closer(s * shape, phi, lengths, widths, R_a)

    # Boxes hold their inner circles and sit inside their bounding circles, so
    # |c_i - c_j| - r_i - r_j <= sd_ij <= |c_i - c_j| - inner_i - inner_j. The nearest pair of
    # beta (a, b) needs s |beta_a - beta_b| >= R_a + inner_a + inner_b, and every pair is
    # apart once s |beta_a - beta_b| >= R_a + 2 max r: a bracket of ratio at most
    # (R_a + 2 max r) / (R_a + 2 min inner), where only nearby pairs come within R_a.
    a, b = _nearest_pair(shape)
    gap = abs(shape[a] - shape[b])
    inner = _inner_radius(lengths, widths)
    reach = R_a + 2.0 * float(np.max(bounding_radius(lengths, widths)))
    lo, hi = _threshold(apart, (R_a + inner[a] + inner[b]) / gap, reach / gap)
    return float(hi), least_distance(lo * shape, phi, lengths, widths)[1]


def scale_limit(
    beta: ArrayLike, rotation: float, phi: ArrayLike, lengths: ArrayLike, widths: ArrayLike,
    links: ArrayLike, R_m: float, separation: Separation = NUMPY,
) -> float:
    """Largest scale ``s`` at which every link of ``s exp(i rotation) beta`` is below ``R_m``.

    Monotone for the reason given in :func:`scale_needed`. Same parameters, plus ``links``
    ``(K, 2)`` and ``R_m``. Returns ``inf`` without links, to relative precision
    ``SCALE_RTOL`` (from below) otherwise.
    """
    links = np.asarray(links, np.int64).reshape(-1, 2)
    if not len(links):
        return float("inf")
    shape = np.exp(1j * rotation) * np.asarray(beta, np.complex128).ravel()

    def broken(s: float) -> bool:
        return separation.beyond(s * shape, phi, lengths, widths, links, R_m)

    # As in scale_needed: a link breaks only once s |beta_i - beta_j| >= R_m + inner_i +
    # inner_j, and surely once s |beta_i - beta_j| >= R_m + r_i + r_j.
    span = np.abs(shape[links[:, 0]] - shape[links[:, 1]])
    inner, outer = _inner_radius(lengths, widths), bounding_radius(lengths, widths)
    lo = float(np.min((R_m + inner[links[:, 0]] + inner[links[:, 1]]) / span))
    hi = float(np.min((R_m + outer[links[:, 0]] + outer[links[:, 1]]) / span))
    return float(_threshold(broken, lo, hi)[0])


def predict(
    law: FormationLaw,
    p0: ArrayLike, v0: ArrayLike, pt0: ArrayLike, vt0: ArrayLike,
    phi0: ArrayLike, lengths: ArrayLike, widths: ArrayLike, links: ArrayLike,
    R_a: float, R_m: float,
    leader_positions: ArrayLike | None = None,
    leader_velocities: ArrayLike | None = None,
    obstacles: Rectangles | None = None,
    final_time: float = 0.0,
    separation: Separation = NUMPY,
) -> Prediction:
    """Place every box at its predicted final pose and check it against ``R_a``, ``R_m`` and
    the obstacles.

    Parameters
    ----------
    law : FormationLaw
        The formation law.
    p0, v0, pt0, vt0 : array_like of complex, (n,)
        Initial ``p, v, p~, v~``.
    phi0, lengths, widths : array_like of float, (n,)
        Headings (also the final ones), lengths, widths.
    links : array_like of int, (K, 2)
        Maintained links ``i < j``.
    R_a, R_m : float
        Avoidance and maintenance radii.
    leader_positions, leader_velocities : array_like of complex, optional
        Leader-follower mode: see :func:`final_positions`.
    obstacles : Rectangles, optional
        Static obstacles (none by default).
    final_time : float
        End of the run (s): the leaderless formation has drifted by ``vbar final_time``
        relative to the obstacles then (leader-follower: ``leader_positions`` are already
        the final ones).
    separation : Separation
        What tests the scales of :func:`scale_needed` and :func:`scale_limit`.

    Returns
    -------
    Prediction
    """
    phi = np.array(phi0, float).ravel()  # a copy: it is frozen below
    links = np.asarray(links, np.int64).reshape(-1, 2)
    p, w1, w2, vbar = final_positions(law, p0, v0, pt0, vt0, leader_positions,
                                      leader_velocities)
    # One pass over the pairs for the least distance and the pairs within R_a.
    i, j, sd = pairs_within(p, phi, lengths, widths,
                            max(R_a, _least_bound(p, phi, lengths, widths)))
    least, pair = _least(i, j, sd)
    close = int(np.count_nonzero(sd <= R_a))
    link_pair: Pair | None = None
    link_max: float | None = None
    if len(links):
        sd = link_distances(p, phi, lengths, widths, links)
        k = int(np.argmax(sd))
        link_max, link_pair = float(sd[k]), (int(links[k, 0]), int(links[k, 1]))
    drift = vbar * final_time if not law.leaders.size else 0j
    obs_d, obs_pair = obstacle_distance(p + drift, phi, lengths, widths,
                                        obstacles if obstacles is not None else Rectangles(),
                                        R_a)
    rotation = float(np.angle(w1))
    needed, needed_pair = scale_needed(law.beta, rotation, phi, lengths, widths, R_a,
                                       separation)
    limit = scale_limit(law.beta, rotation, phi, lengths, widths, links, R_m, separation)
    spec = law.spectrum
    rate = min(settling_rate(law.alpha, spec.sigma_low), settling_rate(law.alpha, spec.sigma_max))
    p.setflags(write=False)
    phi.setflags(write=False)
    return Prediction(
        leaderless=not law.leaders.size, p=p, phi=phi, w1=w1, w2=w2, vbar=vbar,
        R_a=float(R_a), R_m=float(R_m), least_distance=least, least_pair=pair,
        close_pairs=int(close), max_link_distance=link_max, max_link_pair=link_pair,
        scale_needed=needed, scale_pair=needed_pair, scale_limit=limit,
        obstacle_distance=obs_d, obstacle_pair=obs_pair, sigma_low=spec.sigma_low, decay_rate=rate,
        initial_error=float(fit_formation(p0, law.beta)[2]),
    )
