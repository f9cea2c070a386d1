"""Small quadratic programs of safety filters: ``min |u - u_nom|^2`` s.t. ``a_k . u >= b_k``.

Vectors in the plane are complex numbers (docs/paper.md §1): ``a . u = Re(conj(a) u)``.

* :func:`solve_planar` solves many independent 2-variable QPs at once, exactly, in numpy:
  the optimum of a strictly convex QP in the plane has at most two active constraints, so
  it is the cheapest feasible point among the unconstrained optimum, its projection onto
  each constraint line and the intersection of each pair of lines.
* When no point satisfies every constraint, the QP is *infeasible* and the answer is the
  least-violation point (:func:`least_violation`): the smallest uniform relaxation ``s``
  of the soft constraints (``a_k . u >= b_k - s``) that admits a point within the hard ones
  (a linear program: exactly, by its vertices, for the planar QPs; scipy's HiGHS for the
  dense one), then the cheapest point of the relaxed QP. Hard
  constraints (an acceleration limit) contain ``u = 0`` and are never relaxed.
* :func:`solve_dense` is the same for one QP in many variables (a centralized filter), with
  the DAQP active-set solver (optional dependency ``daqp``).

Pure numpy + scipy (+ daqp when asked for): no simulator imports.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from itertools import combinations

import numpy as np
from numpy.typing import NDArray

__all__ = ["DAQP_STATUS", "FEASIBILITY_RTOL", "Solution", "dot", "least_violation", "satisfied",
           "solve_dense", "solve_planar"]

#: A point satisfies ``a . u >= b`` when ``a . u - b >= -FEASIBILITY_RTOL * scale`` with
#: ``scale = 1 + |b| + |a| |u|``: rounding of a candidate on a line leaves ~1e-16 * scale.
FEASIBILITY_RTOL = 1e-12

#: DAQP's exit flags (its ``constants.h``) by the name a report counts them under; any
#: other flag is ``"error"``.
DAQP_STATUS = {2: "soft_optimal", 1: "optimal", -1: "infeasible", -2: "cycling",
               -3: "unbounded", -4: "iteration_limit", -5: "nonconvex",
               -6: "overdetermined"}

# Below this |sin| of the angle between two constraint lines, they do not intersect.
_PARALLEL = 1e-12

# Agents per block of the planar enumeration: its temporaries grow as rows^3 per agent.
_BLOCK = 256


@dataclass(frozen=True)
class Solution:
    """Solutions of a batch of QPs.

    Attributes
    ----------
    u : ndarray of complex, (K,) or (n,)
        The minimiser (of the relaxed QP where infeasible).
    slack : ndarray of float, (K,)
        The relaxation ``s`` of the soft constraints (0 where feasible).
    infeasible : ndarray of bool, (K,)
        No point satisfied every constraint.
    """

    u: NDArray[np.complex128]
    slack: NDArray[np.float64]
    infeasible: NDArray[np.bool_]


@cache
def _pairs(m: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Index pairs ``r < c`` of ``m`` rows."""
    r, c = np.triu_indices(m, 1)
    return r, c


@cache
def _triples(m: int) -> NDArray[np.int64]:
    """Index triples of ``m`` rows, (T, 3)."""
    return np.array(list(combinations(range(m), 3)), np.int64).reshape(-1, 3)


def dot(a: NDArray, u: NDArray) -> NDArray[np.float64]:
    """``a . u`` for complex plane vectors."""
    return a.real * u.real + a.imag * u.imag


def satisfied(a: NDArray, b: NDArray, u: NDArray) -> NDArray[np.bool_]:
    """Rows ``a . u >= b`` satisfied at ``u`` within :data:`FEASIBILITY_RTOL` (padding rows,
    ``b = -inf``, always are)."""
    scale = 1.0 + np.abs(np.where(np.isfinite(b), b, 0.0)) + np.abs(a) * np.abs(u)
    return dot(a, u) - b >= -FEASIBILITY_RTOL * scale


def _candidates(u_nom: NDArray, a: NDArray, b: NDArray) -> NDArray[np.complex128]:
    """Optimum, projections and pairwise vertices, (K, 1 + m + m(m-1)/2); NaN if undefined."""
    m = a.shape[1]
    a2 = np.abs(a) ** 2
    gap = np.maximum(b - dot(a, u_nom[:, None]), 0.0)  # only violated rows move the point
    with np.errstate(divide="ignore", invalid="ignore"):
        proj = u_nom[:, None] + np.where(a2 > 0, gap / a2, np.nan) * a
        r, c = _pairs(m)
        ak, al, bk, bl = a[:, r], a[:, c], b[:, r], b[:, c]
        det = ak.real * al.imag - ak.imag * al.real
        ok = np.abs(det) > _PARALLEL * np.abs(ak) * np.abs(al)
        x = (bk * al.imag - bl * ak.imag) / det
        y = (ak.real * bl - al.real * bk) / det
        vert = np.where(ok, x + 1j * y, np.nan)
    return np.concatenate([u_nom[:, None], proj, vert], axis=1)


def _enumerate(u_nom: NDArray, a: NDArray, b: NDArray
               ) -> tuple[NDArray[np.complex128], NDArray[np.bool_]]:
    """Cheapest feasible candidate per QP and whether one exists (else ``u = NaN``)."""
    cand = _candidates(u_nom, a, b)  # (K, C)
    ok = np.isfinite(cand)
    safe = np.where(ok, cand, 0.0)
    ok &= satisfied(a[:, None, :], b[:, None, :], safe[:, :, None]).all(axis=2)
    cost = np.where(ok, np.abs(safe - u_nom[:, None]) ** 2, np.inf)
    best = np.argmin(cost, axis=1)  # ties: the first candidate (optimum, then projections)
    found: NDArray[np.bool_] = np.asarray(ok.any(axis=1))
    u: NDArray[np.complex128] = np.where(found, safe[np.arange(len(u_nom)), best], np.nan)
    return u, found


def solve_planar(u_nom: NDArray, a: NDArray, b: NDArray, soft: NDArray) -> Solution:
    """Solve ``min |u - u_nom|^2`` s.t. ``a[k, r] . u >= b[k, r]`` for each QP ``k``.

    Parameters
    ----------
    u_nom : ndarray of complex, (K,)
        Nominal inputs.
    a : ndarray of complex, (K, m)
        Constraint normals; padding rows have ``a = 0`` and ``b = -inf``.
    b : ndarray of float, (K, m)
        Right-hand sides.
    soft : ndarray of bool, (K, m)
        Rows relaxed by the least-violation rule when the QP is infeasible; the others are
        hard and must admit ``u = 0``.

    Returns
    -------
    Solution
        Exact minimisers; infeasible QPs get :func:`least_violation`.
    """
    u_nom = np.asarray(u_nom, np.complex128)
    a, b = np.asarray(a, np.complex128), np.asarray(b, float)
    u = np.empty(len(u_nom), np.complex128)
    found = np.empty(len(u_nom), bool)
    for start in range(0, len(u_nom), _BLOCK):
        blk = slice(start, start + _BLOCK)
        u[blk], found[blk] = _enumerate(u_nom[blk], a[blk], b[blk])
    slack = np.zeros(len(u_nom))
    bad = ~found
    if bad.any():
        u[bad], slack[bad] = least_violation(u_nom[bad], a[bad], b[bad], soft[bad])
    return Solution(u, slack, bad)


def least_violation(u_nom: NDArray, a: NDArray, b: NDArray, soft: NDArray
                    ) -> tuple[NDArray[np.complex128], NDArray[np.float64]]:
    """Least-violation points of infeasible planar QPs (arrays as :func:`solve_planar`).

    First the smallest ``s`` with some ``u`` satisfying ``a . u >= b - s`` on the soft rows
    and ``a . u >= b`` on the hard ones (:func:`_planar_relaxation`), measured at that
    point, so the relaxed set is never empty despite rounding. Then the cheapest point of
    the relaxed QP (that point if rounding leaves no candidate). Returns ``(u, s)``.
    """
    x, s = _planar_relaxation(u_nom, a, b, soft)
    u, found = _enumerate(u_nom, a, np.where(soft, b - s[:, None], b))
    return np.where(found, u, x), s


def _planar_relaxation(u_nom: NDArray, a: NDArray, b: NDArray, soft: NDArray
                       ) -> tuple[NDArray[np.complex128], NDArray[np.float64]]:
    """The LP ``min s`` s.t. ``a . u + s >= b`` (soft), ``a . u >= b`` (hard), by vertices.

    In ``(u, s)`` the LP's optimum is a vertex (three active rows: one equation system per
    triple of rows) unless every soft normal is parallel to one line; then it is the line
    midway between two opposite rows, and the point of that line nearest ``u_nom`` is
    taken. The candidate of least violation within the hard rows wins; it is shrunk into
    the hard rows against rounding and its violation measured.
    """
    k, m = a.shape
    valid = np.isfinite(b)
    hard = valid & ~soft
    bz = np.where(valid, b, 0.0)
    g = np.stack([a.real, a.imag, soft.astype(float)], axis=-1)  # (K, m, 3)
    t = _triples(m)
    # a triple of hard rows leaves s out (a zero column, det exactly 0): only triples with
    # a soft row of some QP are solved, the first kept so that an empty answer stays index 0
    live = (valid[:, t].all(axis=2) & (soft & valid)[:, t].any(axis=2)).any(axis=0)
    t = t[live | (np.arange(len(t)) == 0)]
    M, rhs = g[:, t], bz[:, t]  # (K, T, 3, 3), (K, T, 3)
    det = np.linalg.det(M) if len(t) else np.zeros((k, 0))
    ok = (valid[:, t].all(axis=2)
          & (np.abs(det) > _PARALLEL * np.prod(np.linalg.norm(M, axis=3), axis=2)))
    sol = np.linalg.solve(np.where(ok[..., None, None], M, np.eye(3)), rhs[..., None])[..., 0]
    vertex = np.where(ok, sol[..., 0] + 1j * sol[..., 1], np.nan)
    p, q = _pairs(m)
    ap, aq = a[:, p], a[:, q]
    opposite = (soft[:, p] & soft[:, q] & valid[:, p] & valid[:, q]
                & (np.abs(ap + aq) <= _PARALLEL * np.abs(ap)) & (np.abs(ap) > 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        unit = ap / np.abs(ap)
        # a_p . u = b_p - s and -a_p . u = b_q - s: a_p . u = (b_p - b_q) / 2
        along = dot(unit, u_nom[:, None]) - 0.5 * (bz[:, p] - bz[:, q]) / np.abs(ap)
        middle = np.where(opposite, u_nom[:, None] - along * unit, np.nan)
    pts = np.concatenate([vertex, middle], axis=1)  # (K, C)
    fin = np.isfinite(pts)
    safe = np.where(fin, pts, 0.0)
    inside = (satisfied(a[:, None], b[:, None], safe[..., None]) | ~hard[:, None]).all(axis=2)
    viol = np.where(soft[:, None] & valid[:, None],
                    bz[:, None] - dot(a[:, None], safe[..., None]), -np.inf).max(axis=2)
    best = np.argmin(np.where(fin & inside, viol, np.inf), axis=1)
    x = safe[np.arange(k), best]
    # shrink into the hard rows (they contain 0, so b <= 0 there) where rounding left it out
    lhs = dot(a, x[:, None])
    out = hard & (lhs < bz)
    with np.errstate(divide="ignore", invalid="ignore"):
        shrink = np.where(out, bz / lhs, 1.0).min(axis=1, initial=1.0)
    x = x * np.clip(shrink, 0.0, 1.0)
    s = np.where(soft & valid, bz - dot(a, x[:, None]), 0.0).max(axis=1, initial=0.0)
    return x, s


def _relaxation(A: NDArray, b: NDArray, soft: NDArray) -> tuple[NDArray[np.float64], float]:
    """A point of least largest soft violation within the hard rows, and that violation.

    The LP ``min s`` s.t. ``A x + s >= b`` (soft rows), ``A x >= b`` (hard), ``s >= 0``
    (scipy's HiGHS), its point shrunk into the hard rows (they contain 0) against the LP's
    tolerances, and ``s`` measured there.
    """
    nv = A.shape[1]
    c = np.zeros(nv + 1)
    c[-1] = 1.0
    from scipy.optimize import linprog  # imported here: only an infeasible group needs it

    res = linprog(c, A_ub=-np.column_stack([A, soft.astype(float)]), b_ub=-b,
                  bounds=[(None, None)] * nv + [(0, None)], method="highs")
    if res.status != 0:  # hard rows admit x = 0 and s is unbounded above: always solvable
        raise RuntimeError(f"least-violation LP failed: {res.message}")
    x = np.asarray(res.x[:nv], float)
    lhs, bh = A[~soft] @ x, b[~soft]
    out = lhs < bh  # there lhs < bh <= 0: shrink x until a . x = b
    if out.any():
        x = x * float(np.clip(np.min(bh[out] / lhs[out]), 0.0, 1.0))
    return x, float(max(0.0, (b - A @ x)[soft].max(initial=0.0)))


def solve_dense(u_nom: NDArray, A: NDArray, b: NDArray, soft: NDArray) -> tuple[
        NDArray[np.float64], float, str]:
    """One QP ``min |x - u_nom|^2`` s.t. ``A x >= b`` in many real variables (DAQP).

    Parameters
    ----------
    u_nom : ndarray of float, (d,)
        Nominal input (stacked ``x, y`` of every agent of the problem).
    A : ndarray of float, (m, d)
        Constraint rows.
    b : ndarray of float, (m,)
        Right-hand sides.
    soft : ndarray of bool, (m,)
        Rows relaxed by the least-violation rule (as :func:`solve_planar`).

    Returns
    -------
    x : ndarray of float, (d,)
    slack : float
        The relaxation (0 if solved as posed).
    status : str
        What DAQP said of the QP as posed (:data:`DAQP_STATUS`: ``"optimal"``,
        ``"infeasible"``, ``"cycling"``, ``"iteration_limit"``, ...). Any status but
        ``"optimal"`` gets the least-violation point: the relaxed QP's solution, or the
        relaxation's own point where DAQP fails on that too.
    """
    try:
        import daqp
    except ImportError as exc:
        raise ImportError("the centralized CBF filter needs the daqp package: "
                          "pip install 'rectform[qp]' (or pip install daqp)") from exc
    d = len(u_nom)
    H = np.eye(d)
    upper = np.full(len(b), 1e30)

    def qp(rhs: NDArray) -> tuple[NDArray[np.float64], int]:
        x, _, flag, _ = daqp.solve(H, -u_nom, A, upper, rhs, primal_tol=1e-12)
        return np.asarray(x, float), int(flag)

    x, flag = qp(b)
    status = DAQP_STATUS.get(flag, "error")
    if status == "optimal":
        return x, 0.0, status
    x0, s = _relaxation(A, b, soft)
    x, flag = qp(np.where(soft, b - s, b))
    return (x if flag == 1 else x0), s, status
