"""The CBF safety filter: its QP solves, its constraints, and what it keeps apart."""

from __future__ import annotations

import daqp  # the test extra's reference QP solver
import numpy as np
import pytest
from scipy.optimize import linprog

from controllers.cbf import CbfController, barrier_rows
from controllers.composite import SafetyGains
from controllers.filtering import (
    PairRows,
    Rows,
    filter_centralized,
    filter_decentralized,
    speed_polygon,
    split_pairs,
)
from controllers.formation import FormationLaw
from controllers.geometry import signed_distance
from controllers.paper import NominalController
from controllers.protocol import Controller, Sensor, Task
from controllers.qp import solve_dense, solve_planar

GAINS = SafetyGains(r_a=0.1, R_a=0.6, mu1=4.0392, mu3=5.0, r_m=4.5, R_m=6.0, mu2=0.099633,
                    mu4=1.0, eps=0.2)


def random_qps(seed: int, k: int, m: int) -> tuple[np.ndarray, ...]:
    """k planar QPs with 1..m unit-normal rows (padded), some with hard rows."""
    rng = np.random.default_rng(seed)
    u0 = 2 * (rng.standard_normal(k) + 1j * rng.standard_normal(k))
    a = np.exp(1j * rng.uniform(0, 2 * np.pi, (k, m)))
    b = rng.standard_normal((k, m))
    pad = np.arange(m)[None] >= rng.integers(1, m + 1, k)[:, None]
    soft = rng.random((k, m)) < 0.8
    b[~soft] = -rng.uniform(0.5, 2.0, np.count_nonzero(~soft))  # hard rows admit u = 0
    a[pad], b[pad], soft[pad] = 0, -np.inf, True
    return u0, a, b, soft, pad


def daqp_solve(u0: complex, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    A = np.column_stack([a.real, a.imag])
    x, _, flag, _ = daqp.solve(np.eye(2), -np.array([u0.real, u0.imag]), A,
                               np.full(len(b), 1e30), b, primal_tol=1e-12)
    return None if flag != 1 else complex(x[0], x[1])


def test_planar_qp_matches_daqp_on_feasible_and_infeasible_cases():
    u0, a, b, soft, pad = random_qps(0, 1000, 7)
    sol = solve_planar(u0, a, b, soft)
    assert 50 < sol.infeasible.sum() < 950  # both kinds are exercised
    for k in range(len(u0)):
        row = ~pad[k]
        # infeasible: the library solves the relaxed QP of the least-violation rule
        rb = np.where(soft[k, row], b[k, row] - sol.slack[k], b[k, row])
        ref = daqp_solve(u0[k], a[k, row], rb)
        if sol.infeasible[k]:
            assert sol.slack[k] > 0
            assert daqp_solve(u0[k], a[k, row], b[k, row]) is None  # truly infeasible
        else:
            assert sol.slack[k] == 0
        assert ref is not None
        assert abs(sol.u[k] - ref) < 1e-9, k


def test_least_violation_relaxation_is_the_smallest_that_admits_a_point():
    u0, a, b, soft, pad = random_qps(1, 400, 6)
    sol = solve_planar(u0, a, b, soft)
    checked = 0
    for k in np.flatnonzero(sol.infeasible):
        row = ~pad[k]
        ak, bk, sk = a[k, row], b[k, row], soft[k, row]
        # independent LP (interior point): min s s.t. a.u + s >= b (soft), a.u >= b (hard)
        A = np.column_stack([ak.real, ak.imag, sk.astype(float)])
        res = linprog([0, 0, 1], A_ub=-A, b_ub=-bk, bounds=[(None, None)] * 2 + [(0, None)],
                      method="highs-ipm")
        assert abs(sol.slack[k] - res.x[2]) < 1e-6
        lhs = ak.real * sol.u[k].real + ak.imag * sol.u[k].imag
        assert np.all(lhs[sk] >= bk[sk] - sol.slack[k] - 1e-9)
        assert np.all(lhs[~sk] >= bk[~sk] - 1e-9)  # hard rows are never relaxed
        checked += 1
    assert checked > 10


def three_agents(heading: float = 0.0) -> Task:
    """Two leaders (0, 1) and a follower that senses both."""
    law = FormationLaw.build(np.array([0, 1, 0.5 + 1j]), [(2, 0), (2, 1)], leaders=[0, 1])
    return Task(law, GAINS, np.full(3, 0.6), np.full(3, 0.3), dt=0.01, report_radius=0.6)


def grid_task(n: int) -> tuple[Task, np.ndarray, np.ndarray]:
    cols = int(np.ceil(np.sqrt(n)))
    k = np.arange(n)
    beta = (k % cols) + 1j * (k // cols)
    sensing = np.array([(i, (i + o) % n) for i in range(n) for o in (1, 2)])
    law = FormationLaw.build(beta, sensing, rng=np.random.default_rng(0))
    task = Task(law, GAINS, np.full(n, 0.6), np.full(n, 0.3), dt=0.01, report_radius=0.6,
                v_tilde0=np.full(n, 0.3 + 0j))
    rng = np.random.default_rng(1)
    p = beta + 0.05 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    return task, p, 0.3 * rng.standard_normal(n)


def test_decentralized_halves_sum_to_the_pairwise_constraint():
    task, p, phi = grid_task(25)
    rng = np.random.default_rng(2)
    obs = Sensor(task).observe(0.0, p, phi, 0.2 * (rng.standard_normal(25)
                                                  + 1j * rng.standard_normal(25)))
    pairs = barrier_rows(obs, 0.1, 0.1, 4.0, 4.0, 0.6)
    rows = split_pairs(pairs)
    m = len(pairs.i)
    assert m > 20
    np.testing.assert_array_equal(rows.owner, np.concatenate([pairs.i, pairs.j]))
    np.testing.assert_array_equal(rows.a[:m], -rows.a[m:])
    np.testing.assert_array_equal(rows.a[:m], pairs.n)
    np.testing.assert_allclose(rows.b[:m] + rows.b[m:], pairs.b, rtol=1e-15)
    # any u meeting both halves meets the pairwise constraint
    u = 3 * (rng.standard_normal(25) + 1j * rng.standard_normal(25))
    f = filter_decentralized(u, rows)
    assert f.solved > 5 and f.failed == 0
    d = f.u[pairs.i] - f.u[pairs.j]
    assert np.all(pairs.n.real * d.real + pairs.n.imag * d.imag >= pairs.b - 1e-9)


def test_filter_leaves_the_nominal_input_untouched_when_no_constraint_binds():
    task, p, phi = grid_task(16)
    p = 3 * p  # 3 m apart: every h is large, nothing binds
    nominal, cbf = NominalController(), CbfController(u_max=50.0)
    nominal.reset(task)
    cbf.reset(task)
    sensor = Sensor(task)
    obs = sensor.observe(0.0, p, phi, np.zeros(16, complex), nominal.broadcast())
    a_nom, _ = nominal.step(obs)
    a, report = cbf.step(obs)
    assert a.tobytes() == a_nom.tobytes()
    assert report.counts["qp_filtered"] == 0 and report.counts["qp_solved"] == 0
    assert not report.active.any()


def test_speed_polygon_bounds_the_acceleration_and_keeps_u_inside():
    u = 5 * np.exp(1j * np.linspace(0, 2 * np.pi, 50, endpoint=False))
    rows = speed_polygon(50, 2.0, 16)
    f = filter_decentralized(u, rows)
    assert np.all(np.abs(f.u) <= 2.0 + 1e-12)
    assert np.all(np.abs(f.u) >= 2.0 * np.cos(np.pi / 16) - 1e-12)
    inside = 1.5 * np.exp(1j * np.arange(50))
    assert filter_decentralized(inside, rows).u.tobytes() == inside.tobytes()


def head_on(ctrl: Controller, steps: int = 600, offset: float = 0.05
            ) -> tuple[float, float, dict[str, int]]:
    """Leaders tracking straight lines through each other (pure-numpy double integrator,
    exact zero-order hold): least sd of the pair, peak |u|, summed counts."""
    task = three_agents()
    ctrl.reset(task)
    sensor = Sensor(task)
    p = np.array([-2.0 + offset * 1j, 2.0, 4j])
    v, phi = np.zeros(3, complex), np.array([0.0, 0.0, 0.0])
    least, peak, counts = np.inf, 0.0, {}
    for k in range(steps):
        t = k * task.dt
        vr = np.array([0.5, -0.5], complex)
        ref = (np.array([-2.0 + offset * 1j, 2.0]) + vr * t, vr, np.zeros(2, complex))
        a, report = ctrl.step(sensor.observe(t, p, phi, v, ctrl.broadcast(), ref))
        for key, x in report.counts.items():
            counts[key] = counts.get(key, 0) + x
        peak = max(peak, float(np.abs(a).max()))
        p, v = p + task.dt * v + 0.5 * task.dt**2 * a, v + task.dt * a
        sd, _ = signed_distance(p[0], 0.0, 0.6, 0.3, p[1], 0.0, 0.6, 0.3)
        least = min(least, float(sd))
    return least, peak, counts


def test_nominal_law_collides_head_on():
    least, _, counts = head_on(NominalController())
    assert least < 0  # the boxes overlap: the negative control of the next test
    assert counts["avoid_violations"] > 0


@pytest.mark.parametrize("options", [{}, {"mode": "centralized"}, {"u_max": 3.0},
                                     {"a1": 5.0, "a2": 5.0, "r_safe": 0.05}])
def test_cbf_keeps_a_head_on_pair_apart(options):
    ctrl = CbfController(**options)
    least, peak, counts = head_on(ctrl)
    r_safe = options.get("r_safe", GAINS.r_a)
    assert least > 0
    assert least > r_safe - 1e-3  # h >= 0 up to the zero-order hold
    assert counts["qp_filtered"] > 0 and counts["qp_infeasible"] == 0
    assert counts["qp_active"] > 0  # a changed input sits on a row
    if "u_max" in options:
        assert peak <= options["u_max"] + 1e-12


def test_centralized_qp_is_feasible_and_no_costlier_than_the_decentralized_one():
    # The halves imply the pairwise rows, so the decentralized answer is feasible for the
    # centralized QP: its optimum costs no more.
    task, p, phi = grid_task(36)
    rng = np.random.default_rng(5)
    v = 0.2 * (rng.standard_normal(36) + 1j * rng.standard_normal(36))
    obs = Sensor(task).observe(0.0, p, phi, v)
    u_nom = 2 * (rng.standard_normal(36) + 1j * rng.standard_normal(36))
    pairs = barrier_rows(obs, 0.1, 0.1, 4.0, 4.0, 0.6)
    own = speed_polygon(36, 20.0, 16)
    dec = filter_decentralized(u_nom, Rows.concat(split_pairs(pairs), own))
    cen = filter_centralized(u_nom, pairs, own)
    assert cen.solved > 0 and cen.failed == 0 and dec.failed == 0
    d = cen.u[pairs.i] - cen.u[pairs.j]
    assert np.all(pairs.n.real * d.real + pairs.n.imag * d.imag >= pairs.b - 1e-7)
    assert np.all(np.abs(cen.u) <= 20.0 + 1e-7)
    assert np.sum(np.abs(cen.u - u_nom) ** 2) <= np.sum(np.abs(dec.u - u_nom) ** 2) + 1e-9


def test_squeezed_agent_is_counted_infeasible_and_gets_the_least_violation():
    # Agents 0, 1, 2 left to right, 0 and 2 closing in on 1: its two halves ask for a push
    # to the right (away from 0) and one to the left (away from 2), 0.5 m/s^2 each.
    n = 3
    none = Rows(np.zeros(0, np.int64), np.zeros(0, complex), np.zeros(0), np.zeros(0, bool))
    pairs = PairRows(np.array([0, 1]), np.array([1, 2]), np.array([-1 + 0j, -1 + 0j]),
                     np.array([1.0, 1.0]), none, np.zeros(0, np.int64))
    f = filter_decentralized(np.zeros(n, complex), split_pairs(pairs))
    assert f.infeasible.tolist() == [False, True, False] and f.failed == 1
    assert f.slack[1] == pytest.approx(0.5) and abs(f.u[1]) < 1e-9  # both relaxed to 0
    np.testing.assert_allclose(f.u[[0, 2]], [-0.5, 0.5], atol=1e-12)
    # A limit too weak to brake: every agent is infeasible, the limit is kept.
    own = speed_polygon(n, 0.2, 8)  # a vertex at angles 0 and pi
    f = filter_decentralized(np.zeros(n, complex), Rows.concat(split_pairs(pairs), own))
    assert f.infeasible.tolist() == [True, True, True] and f.failed == 3
    np.testing.assert_allclose(f.slack, [0.3, 0.5, 0.3], atol=1e-9)
    np.testing.assert_allclose(f.u, [-0.2, 0.0, 0.2], atol=1e-9)


def test_dropped_curvature_term_is_never_negative():
    # d^2 sd / dt^2 along p_a + t dv, headings fixed, is dv^T H dv: 0 where the closest
    # features are a vertex and an edge, (|dv|^2 - (n.dv)^2) / sd where they are two
    # vertices; never negative. A stencil that straddles the boundary of two such regions
    # (a few in a thousand) lands between the two values.
    rng = np.random.default_rng(6)
    m = 4000
    ca = 2.5 * (rng.standard_normal(m) + 1j * rng.standard_normal(m))
    pa, pb = rng.uniform(0, np.pi, m), rng.uniform(0, np.pi, m)
    la, wa, lb, wb = (rng.uniform(0.2, 1.5, m) for _ in range(4))
    dv = np.exp(1j * rng.uniform(0, 2 * np.pi, m))
    sd0, nv = signed_distance(ca, pa, la, wa, 0, pb, lb, wb)
    keep = sd0 > 0.2
    h = 1e-3
    sd_p = signed_distance(ca + h * dv, pa, la, wa, 0, pb, lb, wb)[0]
    sd_m = signed_distance(ca - h * dv, pa, la, wa, 0, pb, lb, wb)[0]
    curv = ((sd_p - 2 * sd0 + sd_m) / h**2)[keep]
    ndv = (nv.conj() * dv).real[keep]
    vertex = (1 - ndv**2) / sd0[keep]
    assert curv.min() > -1e-7
    assert np.all(curv <= vertex + 1e-3)
    edge = np.abs(curv) < 1e-3
    corner = np.abs(curv - vertex) < 1e-3 * (1 + vertex)
    assert edge.sum() > 1000 and (corner & ~edge).sum() > 1000  # both kinds occur
    assert (~(edge | corner)).sum() < 0.005 * keep.sum()


@pytest.mark.parametrize(("options", "message"), [
    ({"a1": 0}, "cbf option a1 = 0: must be a number > 0"),
    ({"a2": float("nan")}, "cbf option a2 = nan"),
    ({"r_safe": -1}, "cbf option r_safe = -1: must be a distance >= 0"),
    ({"u_max": 0}, "cbf option u_max = 0"),
    ({"u_max_sides": 2}, "cbf option u_max_sides = 2: must be an integer >= 3"),
    ({"mode": "global"}, "cbf option mode = 'global': must be one of decentralized, "),
    ({"gain": 1}, r"cbf options \['gain'\]: unknown option"),
])
def test_cbf_options_are_checked(options, message):
    with pytest.raises(ValueError, match=message):
        CbfController(**options)


def test_cbf_safe_distance_must_be_inside_the_sensing_radius():
    with pytest.raises(ValueError, match=r"cbf option r_safe = 0\.7 must be below the sensing"):
        CbfController(r_safe=0.7).reset(three_agents())


def test_centralized_mode_without_daqp_says_what_to_install(monkeypatch):
    import controllers.cbf as cbf

    monkeypatch.setattr(cbf, "find_spec", lambda name: None)
    with pytest.raises(ValueError, match=r"needs the daqp package: pip install 'rectform\[qp\]'"):
        CbfController(mode="centralized")
    CbfController()  # the default mode needs no QP library


def test_dense_qp_statuses_are_named_by_daqp_exit_flag(monkeypatch):
    A = np.array([[1.0, 0.0], [-1.0, 0.0]])
    soft = np.ones(2, bool)
    x, s, status = solve_dense(np.zeros(2), A, np.array([0.5, -1.0]), soft)
    assert status == "optimal" and s == 0.0 and x[0] == pytest.approx(0.5)
    # x >= 1 and x <= -1: infeasible, relaxed by 1 to x = 0
    x, s, status = solve_dense(np.zeros(2), A, np.array([1.0, 1.0]), soft)
    assert status == "infeasible" and s == pytest.approx(1.0) and abs(x[0]) < 1e-9
    # a feasible QP that DAQP gives up on is not called infeasible
    real = daqp.solve
    flags = iter([-2, 1])

    def cycling(*args, **kwargs):
        x, f, _, info = real(*args, **kwargs)
        return x, f, next(flags), info

    monkeypatch.setattr(daqp, "solve", cycling)
    x, s, status = solve_dense(np.zeros(2), A, np.array([0.5, -1.0]), soft)
    assert status == "cycling" and s == 0.0 and x[0] == pytest.approx(0.5)


def test_centralized_filter_counts_each_status_apart(monkeypatch):
    # Group {0, 1}: u0 - u1 >= 1 and u1 - u0 >= 1, infeasible. Group {3, 4}: feasible,
    # but DAQP is made to stop at its iteration limit on it.
    none = Rows(np.zeros(0, np.int64), np.zeros(0, complex), np.zeros(0), np.zeros(0, bool))
    pairs = PairRows(np.array([0, 0, 3]), np.array([1, 1, 4]),
                     np.array([1 + 0j, -1 + 0j, 1 + 0j]), np.array([1.0, 1.0, 1.0]), none,
                     np.zeros(0, np.int64))
    real = daqp.solve
    forced = iter([None, None, -4])  # the two solves of group {0, 1} as DAQP answers them

    def solve(*args, **kwargs):
        x, f, flag, info = real(*args, **kwargs)
        flag_now = next(forced, None)
        return x, f, flag if flag_now is None else flag_now, info

    monkeypatch.setattr(daqp, "solve", solve)
    f = filter_centralized(np.zeros(6, complex), pairs, none)
    assert f.failed == 2 and f.statuses == {"infeasible": 1, "iteration_limit": 1}
    assert f.infeasible.tolist() == [True, True, False, True, True, False]
    monkeypatch.setattr(daqp, "solve", real)  # negative control: as DAQP really answers
    f = filter_centralized(np.zeros(6, complex), pairs, none)
    assert f.failed == 1 and f.statuses == {"infeasible": 1}


def test_cbf_sensing_radius_is_its_own_option_not_the_audit_radius():
    # Two agents 1 m apart (sd 0.4 m), closing at 2 m/s; R_a = 0.6, observed out to 2 m.
    law = FormationLaw.build(np.array([0, 1, 0.5 + 1j]), [(2, 0), (2, 1)], leaders=[0, 1])
    task = Task(law, GAINS, np.full(3, 0.6), np.full(3, 0.3), dt=0.01, report_radius=2.0)
    p = np.array([0, 1.0 + 0.0j, 0.5 + 3j])
    v = np.array([1.0, -1.0, 0.0], complex)
    far = np.array([0, 2.0 + 0.0j, 0.5 + 3j])  # sd 1.4 m: beyond R_a, within 1.5 m

    def filtered(ctrl: CbfController, pos: np.ndarray) -> int:
        ctrl.reset(task)
        sensor = Sensor(task)
        ref = (pos[:2], v[:2], np.zeros(2, complex))  # the leaders on their references
        obs = sensor.observe(0.0, pos, np.zeros(3), v, ctrl.broadcast(), ref)
        return ctrl.step(obs)[1].counts["qp_solved"]

    assert CbfController().sensing_radius(task) == GAINS.R_a
    assert filtered(CbfController(), far) == 0  # the audit radius adds no barrier row
    assert filtered(CbfController(sensing_radius=1.5), far) == 2  # both halves
    assert filtered(CbfController(), p) == 2
    with pytest.raises(ValueError, match=r"sensing_radius = 2\.5 m: the task observes"):
        CbfController(sensing_radius=2.5).reset(task)
    with pytest.raises(ValueError, match="cbf option sensing_radius = 0"):
        CbfController(sensing_radius=0)
