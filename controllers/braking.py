"""The braking-distance barrier of the ``cbf`` filter (``barrier: braking``), sampled under
the hold rectform applies (docs/controllers.md, "The braking barrier").

For a pair at signed distance ``d`` closing at ``v = max(0, -d')`` (``d' = n . dv``, headings
held fixed), planned with each side braking at ``s a_i`` along the normal (``a = s (a_i +
a_j)``; ``s a_i`` against an obstacle; ``s`` the filter's ``brake_share``, the share of its
bound an agent budgets for each pair), the barrier is::

    h = d - D - S(v),    S(v) = v^2 / (2 a) + delta v,    delta = dt / m

``S`` is the distance the pair closes while braking at ``a`` from ``v`` under the hold
(``m`` pymunk substeps of ``delta`` per control step, positions moved with the velocities a
substep starts from): the left Riemann sum of the closing speed, at most the continuous
``v^2 / (2 a)`` plus ``delta v``. ``h >= 0`` holds only states from which braking at ``a`` stops
the pair before ``D`` (an inner approximation of the viable set), and ``S`` obeys
``S(v) >= closed over one step + S(v+)``, so braking at ``a`` keeps ``h >= 0`` step after
step.

The filter asks the next sample to stay in the safe set and every substep position before it
to stay clear of ``D``. With ``w = n . (u_i - u_j)`` held over the step, the hold map gives
the pair's relative motion along ``n``::

    d_s >= d + s delta d' + c_s (s delta)^2 w,    d'_+ = d' + dt w,    c_s = (s - 1) / (2 s)

(``>=``: the signed distance to the convex Minkowski sum is convex in the relative position,
so its linearisation is a lower bound). Both conditions are monotone in ``w``, so each is
``w >= b``, one row ``n . (u_i - u_j) >= b`` per pair, affine in ``u`` as the QP needs;
:func:`least_closing` gives ``b``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from controllers.dynamics import hold_coefficient

__all__ = ["brake_bound", "entry_speed", "least_closing", "stopping_distance"]


def brake_bound(u_max: float, sides: int, accel_limit: float | None) -> float:
    """The deceleration an agent can give in any direction: the inradius of the polygon
    that stands for ``|u| <= u_max``, ``u_max cos(pi / sides)``, and the actuators'
    saturation ``accel_limit`` (m/s^2) when there is one."""
    bound = u_max * math.cos(math.pi / sides)
    return bound if accel_limit is None else min(bound, accel_limit)


def stopping_distance(speed: NDArray[np.float64] | float, a: NDArray[np.float64] | float,
                      dt: float, substeps: int) -> NDArray[np.float64]:
    """``S(v) = v^2 / (2 a) + delta v``: at most the distance a pair closing at ``speed``
    (m/s) closes while braking at ``a`` (m/s^2) under the hold (module docstring)."""
    v = np.maximum(np.asarray(speed, float), 0.0)
    return np.asarray(v * v / (2.0 * np.asarray(a, float)) + (dt / substeps) * v)


def entry_speed(room: float, a: float, dt: float, substeps: int) -> float:
    """The largest closing speed ``v`` with ``S(v) <= room``: a pair entering the sensing
    radius ``room`` beyond ``D`` faster than this starts outside the safe set."""
    delta = dt / substeps
    return a * (math.sqrt(delta * delta + 2.0 * max(room, 0.0) / a) - delta)


def least_closing(d: NDArray[np.float64], rate: NDArray[np.float64], clear: float,
                  a: NDArray[np.float64] | float, dt: float, substeps: int,
                  most: NDArray[np.float64] | float | None = None) -> NDArray[np.float64]:
    """The least ``w = n . (u_i - u_j)`` held over the next step that keeps every substep
    position at least ``clear`` apart and the next sample inside ``h >= 0`` (module
    docstring), at most ``most`` (default ``a``): braking at ``a`` is enough wherever
    ``h >= 0``; outside, the pair is asked for up to ``most``, its whole bound.

    Parameters
    ----------
    d, rate : ndarray of float, (P,)
        Signed distances (m) and their rates ``d' = n . dv`` (m/s).
    clear : float
        ``D``, the smallest allowed signed distance (m).
    a : float or ndarray of float, (P,)
        The braking the barrier plans with for the pair (m/s^2).
    dt : float
        Control period (s).
    substeps : int
        pymunk substeps per control step.
    most : float or ndarray of float, (P,), optional
        The most the pair can brake with (m/s^2), ``>= a``; None = ``a``.
    """
    a = np.broadcast_to(np.asarray(a, float), d.shape)
    m, delta = substeps, dt / substeps
    coef = [hold_coefficient(s) for s in range(1, m + 1)]  # c_s of the hold map
    c = coef[-1]
    q = c * dt + delta
    # the next sample: with x = -d'_+ >= 0, d_+ - D - S(x) = k - q x - x^2 / (2 a)
    k = d - clear + dt * rate * (1.0 - c)
    x = a * (np.sqrt(q * q + 2.0 * np.maximum(k, 0.0) / a) - q)
    w = (-x - rate) / dt
    # k < 0: even stopping at the sample is too late; then it must open, d_+ >= D
    with np.errstate(divide="ignore"):
        late = (clear - d - dt * rate) / (c * dt * dt) if c > 0 else np.full(d.shape, np.inf)
    w = np.where(k >= 0.0, w, late)
    # every substep s = 2..m (the first moves with the velocity of the sample alone)
    for s in range(2, m + 1):
        t = s * delta
        w = np.maximum(w, (clear - d - t * rate) / (coef[s - 1] * t * t))
    # outside the safe set the row asks for what the next sample needs, up to the most the
    # pair can give along the normal (feasible for the pair alone; from inside, w = a is
    # enough, module docstring)
    return np.asarray(np.minimum(w, a if most is None else most))
