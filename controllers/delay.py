"""Message-latency margins of eq. (4): continuous ``tau*`` and sampled ``k* dt``
(docs/robustness.md, "Latency margin").

Every message an agent hears (``conj(s_ji) p~_j`` and ``v~_j``) is ``tau`` old; its own
states and sensed positions are current. With ``v~`` as an input (it is a cascade), the
``[p, v, p~]`` loop of eq. (4) has the characteristic matrix::

    Delta(lam) = (lam^2 + lam)(lam + alpha) I + (conj(D) - exp(-lam tau) S^H) L_s     (eq. 4)

with ``D = diag(sum_j s_ij)``, ``S = [s_ij]`` (so ``L_s = D - S`` and the undelayed
``conj(D) - S^H = L_s^H``). ``Delta(0) = L_s^H L_s`` has the kernel ``span{1, beta}`` for
every ``tau``: with ``R`` an orthonormal basis of its complement (leader-follower: the
followers' coordinates, where ``L_ff`` is nonsingular), ``L_s = L_s R R^H`` and Sylvester's
determinant identity give ``det Delta = a^2 det(a I + C - w B)``, ``a = (lam^2+lam)(lam+alpha)``,
``C = R^H conj(D) L_s R``, ``B = R^H S^H L_s R``, ``w = exp(-lam tau)``. The factor ``a^2``
holds the double root at 0, which never moves; the reduced matrix has none there.

A root crosses the imaginary axis at ``lam = i omega`` when ``mu = a(i omega)`` is an
eigenvalue of ``w B - C`` with ``|w| = 1``. :func:`delay_margin` sweeps ``w = exp(i theta)``
outward from ``theta = 0`` both ways, finds every crossing (``theta_c``, ``omega_c``) and
turns each into its first delay ``tau = theta' / |omega|`` (``theta'`` the phase lag in
``[0, 2 pi)``, signs of ``omega`` both swept: the coefficients are complex).

The sampled map is the one rectform runs: ``p~`` and ``v~`` advance by Euler over ``dt``;
the acceleration is held over ``dt`` while pymunk takes ``m`` substeps of ``h = dt / m``,
each moving the positions with the velocities it starts from, then the velocities
(chipmunk's order: ``p += v h; v += a h``), so ``p+ = p + dt v + c dt^2 u``,
``v+ = v + dt u``, ``c = (m - 1) / (2 m)`` (:class:`controllers.dynamics.HoldMap`); a
message sent at step ``j`` is read at step ``j + k``. With
``z = 1 + dt y`` the same ``mu`` gives ``y^3 + (1 + alpha) y^2 + (alpha - c dt mu) y = mu``,
and a crossing (``theta_c``, ``phi_c = arg z``) destabilises the map from
``k > theta' / |phi_c|`` on: winding numbers on the torus ``(z, w)`` show that the count of
roots inside the unit circle changes only when such a crossing enters, while the line
``z = -1`` carries no root (checked: ``|mu(-1)| > |B| + |C|``).

The ``v~`` consensus with delayed neighbours and a current self term,
``dv~_i = sum_j a_ij (v~_j(t - tau) - v~_i(t))``, is stable for every ``tau`` apart from its
consensus mode: for ``Re lam >= 0``, ``lam != 0``, ``|lam + d_i| > d_i = sum_j a_ij`` (strict
diagonal dominance). Sampled, it holds for every ``k`` when ``dt max_i d_i < 1``.

Pure numpy; scipy is not needed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from controllers.dynamics import hold_coefficient
from controllers.formation import FormationLaw

__all__ = [
    "DelayMargin",
    "consensus_delay_independent",
    "delay_margin",
    "latency_steps",
    "reduced_basis",
    "reduced_pair",
]

#: Samples of ``theta`` per half turn of the sweep (more: finer; doubled locally when the
#: crossings found in a cell do not add up to its change of count).
SWEEP_SAMPLES = 256
_SPLITS = 6  # local halvings of a cell at most
_SECANT = 8  # secant steps per crossing at most
_PRUNE = 1.05  # a crossing whose interpolated delay exceeds the best by more is not refined


def latency_steps(latency: float, dt: float) -> int:
    """Control steps a message of ``latency`` seconds waits: the nearest whole number of
    steps, halves rounded up (``floor(latency / dt + 1/2)``), the simulator's rule.

    So the latencies the sampled margin ``k* dt`` admits are those below ``(k* + 1/2) dt``.

    Raises
    ------
    ValueError
        Negative or non-finite latency, or a non-positive ``dt``.
    """
    if not (math.isfinite(latency) and latency >= 0):
        raise ValueError(f"latency = {latency!r} must be a finite number of seconds >= 0")
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r} must be a positive time step (s)")
    return math.floor(latency / dt + 0.5)


@dataclass(frozen=True)
class DelayMargin:
    """Predicted message-latency margin of eq. (4).

    Attributes
    ----------
    continuous : float
        ``tau*`` (s): the first delay at which a root reaches the imaginary axis (``inf``:
        none, stable for every delay).
    frequency : float
        ``omega`` (rad/s) of that crossing (``nan`` without one).
    sampled : float or None
        ``k* dt`` (s), the largest latency of whole steps for which the sampled map is
        stable at every smaller latency; None when ``dt`` was not given or the undelayed
        map is already unstable (:attr:`note` says which).
    steps : int or None
        ``k*`` (``-1`` when the undelayed sampled map is unstable).
    dt : float or None
        Control period of the sampled map (s).
    substeps : int
        Physics substeps per control step it models.
    note : str
        Why :attr:`sampled` is None, else empty.
    """

    continuous: float
    frequency: float
    sampled: float | None
    steps: int | None
    dt: float | None
    substeps: int
    note: str = ""

    def as_dict(self) -> dict[str, float | int | str | None]:
        """summary.json's ``prediction.delay_margin``: seconds, None for "no margin"
        (stable for every latency, or not computed: :attr:`note`)."""
        def finite(x: float | None) -> float | None:
            return x if x is not None and math.isfinite(x) else None

        return {"continuous": finite(self.continuous), "sampled": finite(self.sampled),
                "steps": self.steps, "dt": self.dt, "substeps": self.substeps,
                "frequency": finite(self.frequency), "rounding": "floor(latency / dt + 1/2)",
                "note": self.note}


def reduced_basis(law: FormationLaw) -> NDArray[np.complex128]:
    """``R``, ``(n, m)``: orthonormal basis of the complement of ``span{1, beta}``
    (leaderless, ``m = n - 2``) or the followers' coordinates (leader-follower)."""
    n = law.n
    if law.leaders.size:
        return np.eye(n, dtype=np.complex128)[:, law.followers]
    q = np.linalg.qr(np.column_stack([np.ones(n), law.beta]), mode="complete")[0]
    return np.ascontiguousarray(q[:, 2:])


def reduced_pair(law: FormationLaw) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """``(C, B) = (R^H conj(D) L_s R, R^H S^H L_s R)`` of the reduced characteristic matrix
    ``a I + C - exp(-lam tau) B`` (module docstring)."""
    L = np.asarray(law.L_s)
    d = np.diag(L)
    R = reduced_basis(law)
    LR = L @ R
    Rh = R.conj().T
    C = Rh @ (d.conj()[:, None] * LR)
    B = Rh @ (np.diag(d) - L).conj().T @ LR
    return C, B


def consensus_delay_independent(law: FormationLaw, dt: float | None = None) -> bool:
    """Whether the ``v~`` consensus stays stable for every message delay.

    Continuous (``dt`` None): always (diagonal dominance, module docstring). Sampled with
    Euler over ``dt``: when ``dt max_i sum_j a_ij < 1``.
    """
    if dt is None:
        return True
    degree = np.bincount(law.comm[:, 0], weights=law.a, minlength=law.n)
    return bool(dt * degree.max(initial=0.0) < 1.0)


@dataclass(frozen=True)
class _Model:
    """The scalar root problems of one law: continuous ``a(lam) = mu`` and sampled."""

    alpha: float
    dt: float | None
    c: float

    def roots(self, mu: NDArray[np.complex128]) -> tuple[NDArray[np.complex128],
                                                         NDArray[np.complex128] | None]:
        """Roots ``lam`` (continuous) and ``z`` (sampled, None without ``dt``), ``(m, 3)``."""
        lam = _cubic_roots(np.full(mu.shape, self.alpha, complex), mu, self.alpha)
        if self.dt is None:
            return lam, None
        y = _cubic_roots(self.alpha - self.c * self.dt * mu, mu, self.alpha)
        return lam, 1.0 + self.dt * y


def _cubic_roots(linear: NDArray[np.complex128], mu: NDArray[np.complex128],
                 alpha: float) -> NDArray[np.complex128]:
    """Roots of ``x^3 + (1 + alpha) x^2 + linear x - mu`` per entry, by companion matrices."""
    comp = np.zeros((mu.size, 3, 3), np.complex128)
    comp[:, 0, 0] = -(1.0 + alpha)
    comp[:, 0, 1] = -linear
    comp[:, 0, 2] = mu
    comp[:, 1, 0] = comp[:, 2, 1] = 1.0
    return np.asarray(np.linalg.eigvals(comp), np.complex128)


@dataclass
class _Sample:
    """The roots at one ``theta``: continuous ``lam``, then (with ``dt``) sampled ``z``,
    each flat ``(3 m,)``."""

    theta: float
    roots: list[NDArray[np.complex128]]


class _Sweep:
    """The eigenvalues of ``exp(i theta) B - C`` and their roots, sample by sample."""

    def __init__(self, C: NDArray[np.complex128], B: NDArray[np.complex128],
                 model: _Model) -> None:
        self.C, self.B, self.model = C, B, model

    def sample(self, theta: float) -> _Sample:
        mu = np.linalg.eigvals(np.exp(1j * theta) * self.B - self.C)
        lam, z = self.model.roots(mu)
        return _Sample(theta, [lam.ravel()] + ([] if z is None else [z.ravel()]))


def _distance(kind: int, roots: NDArray[np.complex128]) -> NDArray[np.float64]:
    """Signed distance to instability: ``Re lam`` (kind 0) or ``|z| - 1`` (kind 1)."""
    return np.real(roots) if kind == 0 else np.abs(roots) - 1.0


def _dist(kind: int, r: complex) -> float:
    """:func:`_distance` of one root."""
    return float(_distance(kind, np.asarray(r)))


Bracket = tuple[float, complex, float, complex]


def _crossings(sweep: _Sweep, kind: int, a: _Sample, b: _Sample, depth: int = 0
               ) -> list[Bracket]:
    """Brackets ``(theta_a, root_a, theta_b, root_b)`` of the crossings of the boundary
    between samples ``a`` and ``b``.

    Each root at ``a`` is matched to its nearest root at ``b``; a sign change of the
    distance to the boundary is a crossing. When two crossings share a root or they do not
    add up to the change of the unstable count (roots too close to match), the cell is
    halved.
    """
    ra, rb = a.roots[kind], b.roots[kind]
    fa, fb = _distance(kind, ra), _distance(kind, rb)
    nearest = np.argmin(np.abs(ra[:, None] - rb[None, :]), axis=1)
    flips = np.flatnonzero((fa > 0) != (fb[nearest] > 0))
    net = np.count_nonzero(fb[nearest[flips]] > 0) - np.count_nonzero(fa[flips] > 0)
    # two flips onto one root, or flips that miss the change of count: roots too close
    matched = np.unique(nearest[flips]).size == flips.size
    change = np.count_nonzero(fb > 0) - np.count_nonzero(fa > 0)
    if (not matched or net != change) and depth < _SPLITS:
        mid = sweep.sample(0.5 * (a.theta + b.theta))
        return (_crossings(sweep, kind, a, mid, depth + 1)
                + _crossings(sweep, kind, mid, b, depth + 1))
    return [(a.theta, complex(ra[q]), b.theta, complex(rb[nearest[q]])) for q in flips]


def _interpolated(kind: int, bracket: Bracket) -> tuple[float, complex]:
    """The crossing of the straight line between the bracket's ends."""
    ta, ra, tb, rb = bracket
    fa, fb = _dist(kind, ra), _dist(kind, rb)
    t = fa / (fa - fb)
    return ta + t * (tb - ta), ra + t * (rb - ra)


def _refine(sweep: _Sweep, kind: int, bracket: Bracket) -> tuple[float, complex]:
    """Regula falsi (Illinois) on the distance of one tracked root to the boundary."""
    ta, ra, tb, rb = bracket
    fa, fb = _dist(kind, ra), _dist(kind, rb)
    side = 0
    for _ in range(_SECANT):
        t = fa / (fa - fb)
        theta = ta + t * (tb - ta)
        guess = ra + t * (rb - ra)
        roots = sweep.sample(theta).roots[kind]
        r = complex(roots[np.argmin(np.abs(roots - guess))])
        f = _dist(kind, r)
        if abs(f) <= 1e-12 or abs(tb - ta) <= 1e-12:
            return theta, r
        if (f > 0) == (fa > 0):
            ta, ra, fa = theta, r, f
            fb = fb / 2 if side == -1 else fb
            side = -1
        else:
            tb, rb, fb = theta, r, f
            fa = fa / 2 if side == 1 else fa
            side = 1
    return _interpolated(kind, (ta, ra, tb, rb))


def _delay(kind: int, theta: float, root: complex) -> float:
    """First delay of a crossing: seconds (continuous) or steps (sampled, real-valued)."""
    f = root.imag if kind == 0 else math.atan2(root.imag, root.real)
    return _first_delay(theta, f)


def _first_delay(theta: float, frequency: float) -> float:
    """The least ``x > 0`` with ``exp(-i frequency x) = exp(i theta)``: ``theta' / |f|``."""
    lag = (-theta if frequency > 0 else theta) % (2.0 * math.pi)
    return lag / abs(frequency) if frequency else math.inf


def _reach(model: _Model, radius: float) -> tuple[float, float]:
    """Largest ``|omega|`` and ``|arg z|`` a crossing can have when ``|mu| <= radius``."""
    al = model.alpha
    # |a(i w)|^2 = t (1 + t)(alpha^2 + t), t = w^2, grows with t: its root at radius^2
    t = np.roots([1.0, 1.0 + al**2, al**2, -(radius**2)])
    omega = math.sqrt(max(float(r.real) for r in t if abs(r.imag) < 1e-9 * (1 + abs(r))))
    if model.dt is None:
        return omega, 0.0
    phi = np.linspace(0.0, math.pi, 1 << 16)
    y = (np.exp(1j * phi) - 1.0) / model.dt
    size = np.abs(y * (y + 1.0) * (y + al)) / np.abs(1.0 + model.c * model.dt * y)
    inside = np.flatnonzero(size <= 1.05 * radius)
    return omega, float(phi[min(inside[-1] + 1, phi.size - 1)])


def delay_margin(law: FormationLaw, dt: float | None = None, substeps: int = 1, *,
                 samples: int = SWEEP_SAMPLES) -> DelayMargin:
    """Continuous ``tau*`` and, with ``dt``, sampled ``k* dt`` of eq. (4) (module docstring).

    Parameters
    ----------
    law : FormationLaw
        The law (leaderless or leader-follower).
    dt : float, optional
        Control period; with it the sampled margin of the map rectform runs.
    substeps : int
        pymunk substeps per control step (the exact hold of the acceleration).
    samples : int
        Sweep samples of ``theta`` per half turn (:data:`SWEEP_SAMPLES`).

    Returns
    -------
    DelayMargin
    """
    if dt is not None and not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r} must be a positive time step (s)")
    c = hold_coefficient(substeps)  # the sampled map (controllers.dynamics.HoldMap)
    C, B = reduced_pair(law)
    model = _Model(law.alpha, dt, c)
    radius = float(np.linalg.norm(B, 2) + np.linalg.norm(C, 2))
    omega_max, phi_max = _reach(model, radius)
    sweep = _Sweep(C, B, model)
    start = sweep.sample(0.0)
    note = _sampled_note(law, model, start, radius)
    kinds = (0,) if note or dt is None else (0, 1)
    found = _sweep_out(sweep, start, kinds, (omega_max, phi_max), samples)
    best: list[tuple[float, complex]] = []
    for kind in (0, 1):
        # the interpolated delays are close: refine those that may come first
        cands = found[kind]
        least = min((x for x, _ in cands), default=math.inf)
        refined = [(_delay(kind, *r), r[1]) for r in
                   (_refine(sweep, kind, br) for x, br in cands if x <= _PRUNE * least)]
        best.append(min(refined, key=lambda x: x[0], default=(math.inf, complex(math.nan))))
    unstable0 = bool(np.any(start.roots[0].real > 0))
    tau = 0.0 if unstable0 else float(best[0][0])
    freq = float(best[0][1].imag) if math.isfinite(tau) else math.nan
    if dt is None:
        return DelayMargin(tau, freq, None, None, None, substeps)
    if note:
        undelayed_unstable = bool(np.any(np.abs(start.roots[1]) >= 1.0))
        return DelayMargin(tau, freq, None, -1 if undelayed_unstable else None, dt, substeps,
                           note)
    k_real = best[1][0]
    steps = math.ceil(k_real) - 1 if math.isfinite(k_real) else None
    sampled = round(steps * dt, 12) if steps is not None else math.inf
    return DelayMargin(tau, freq, sampled, steps, dt, substeps)


def _sweep_out(sweep: _Sweep, start: _Sample, kinds: tuple[int, ...],
               reach: tuple[float, float], samples: int
               ) -> tuple[list[tuple[float, Bracket]], list[tuple[float, Bracket]]]:
    """Every crossing bracket of each kind with its interpolated first delay, sweeping
    ``theta`` from 0 both ways until no crossing beyond can come first.

    A crossing at ``|theta'| >= covered`` has a delay of at least ``covered / reach``.
    """
    found: tuple[list[tuple[float, Bracket]], list[tuple[float, Bracket]]] = ([], [])
    step = math.pi / samples
    prev = [start, start]  # the last samples upward and downward
    for k in range(1, samples + 1):
        for side, sign in ((0, 1.0), (1, -1.0)):
            nxt = sweep.sample(sign * k * step)
            for kind in kinds:
                found[kind].extend((_delay(kind, *_interpolated(kind, br)), br)
                                   for br in _crossings(sweep, kind, prev[side], nxt))
            prev[side] = nxt
        least = [min((x for x, _ in found[kind]), default=math.inf) for kind in (0, 1)]
        if all(k * step >= _PRUNE * least[kind] * reach[kind] for kind in kinds):
            break
    return found


def _sampled_note(law: FormationLaw, model: _Model, start: _Sample, radius: float) -> str:
    """Why the sampled margin cannot be computed ("" when it can)."""
    if model.dt is None:
        return ""
    if not consensus_delay_independent(law, model.dt):
        return ("dt * max_i sum_j a_ij >= 1: the sampled v~ consensus is not delay-independent, "
                "so the margin of the p loop alone would not bound the map's")
    if np.any(np.abs(start.roots[1]) >= 1.0):
        return "the sampled map is unstable without delay at this dt"
    y = -2.0 / model.dt  # z = -1
    mu_nyquist = y * (y + 1.0) * (y + model.alpha) / (1.0 + model.c * model.dt * y)
    if abs(mu_nyquist) <= radius:
        return "dt too coarse: z = -1 may carry roots, the crossing count does not apply"
    return ""
