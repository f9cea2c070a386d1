"""The compiled kernels compute what the numpy reference computes.

Random states (separated, touching, overlapping, coincident boxes), every broad-phase
path (all pairs, the neighbour list, obstacles tested all or through the k-d tree),
leader-follower mode and the terms switched off; each compares every output of one step.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from controllers.composite import CompositeController, Diagnostics, Rectangles
from controllers.formation import FormationLaw, Heard
from controllers.kernels import CompiledController, barrier
from controllers.kernels import controller as compiled
from controllers.sensing import Near
from sim.pipeline.bench import GAINS, grid_controller

TOL = 1e-12


def _pair(ref: CompositeController, **gains: object
          ) -> tuple[CompositeController, CompositeController]:
    g = dataclasses.replace(ref.gains, **gains)  # type: ignore[arg-type]
    a = CompositeController(ref.law, g, ref.lengths, ref.widths, ref.obstacles, ref.links,
                            report_radius=ref.cutoff)
    b = CompiledController(ref.law, g, ref.lengths, ref.widths, ref.obstacles, ref.links,
                           report_radius=ref.cutoff)
    for c in (a, b):
        c.reset(ref.p_tilde.copy(), ref.v_tilde.copy())
    return a, b


def _differences(d1: Diagnostics, d2: Diagnostics) -> list[str]:
    """Fields of two Diagnostics that differ: pair sets exactly, values beyond TOL."""
    bad = []
    for f in dataclasses.fields(Diagnostics):
        x, y = np.asarray(getattr(d1, f.name)), np.asarray(getattr(d2, f.name))
        if x.shape != y.shape or (x.dtype.kind in "iub" and not np.array_equal(x, y)):
            bad.append(f.name)
        elif x.dtype.kind in "fc" and not np.allclose(x, y, rtol=TOL, atol=TOL):
            bad.append(f.name)
    return bad


def _compare(ref: CompositeController, p: np.ndarray, phi: np.ndarray, v: np.ndarray,
             leader_ref: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
             **gains: object) -> list[str]:
    a, b = _pair(ref, **gains)
    u1, d1 = a.step(p, phi, v, 0.01, leader_ref)
    u2, d2 = b.step(p, phi, v, 0.01, leader_ref)
    bad = _differences(d1, d2)
    for name, x, y in (("a", u1, u2), ("p_tilde", a.p_tilde, b.p_tilde),
                       ("v_tilde", a.v_tilde, b.v_tilde)):
        if not np.allclose(x, y, rtol=TOL, atol=TOL):
            bad.append(name)
    return bad


def _jitter(n: int, seed: int, spread: float, turn: float
            ) -> tuple[CompositeController, np.ndarray, np.ndarray, np.ndarray]:
    ctrl, p, phi = grid_controller(n, seed)
    rng = np.random.default_rng(seed)
    p = p + spread * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    phi = phi + turn * rng.standard_normal(n)
    v = 0.3 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    return ctrl, p, phi, v


@pytest.mark.parametrize("n", [3, 10, compiled.ALL_PAIRS_MAX + 12])
@pytest.mark.parametrize("seed", range(4))
def test_random_states_match_the_reference(n: int, seed: int) -> None:
    # 0.2 m of noise on a unit grid of 0.6 x 0.3 boxes: separated, close and overlapping
    # pairs; the larger size takes the neighbour-list path.
    ctrl, p, phi, v = _jitter(n, seed, 0.2, 0.6)
    assert _compare(ctrl, p, phi, v) == []


def test_touching_overlapping_and_coincident_boxes_match() -> None:
    # Axis-aligned boxes exactly side by side (SAT ties, sd = 0), one inside another, and
    # two bit-identical boxes: the tie-breaking paths of the signed distance.
    p = np.array([0, 0.6, 0.6 + 0.3j, 0.6 + 0.3j, 2.0, 2.1 + 0.05j, 3.0, 3.0], complex)
    phi = np.array([0, 0, 0, 0, 0.3, 0.3, 1.0, 1.0])
    n = len(p)
    beta = np.arange(n) + 0j
    sensing = np.array([(i, (i + o) % n) for i in range(n) for o in (1, 2)])
    law = FormationLaw.build(beta, sensing, rng=np.random.default_rng(0))
    links = np.unique(np.sort(sensing, axis=1), axis=0)
    ref = CompositeController(law, GAINS, np.full(n, 0.6), np.full(n, 0.3), links=links,
                              report_radius=GAINS.R_a)
    ref.reset(v_tilde0=np.full(n, 0.3 + 0j))
    _, diag = ref.step(p, phi, np.zeros(n, complex), 0.01)
    assert (diag.pair_d == 0).any() and (diag.pair_d < 0).any()
    assert _compare(ref, p, phi, np.zeros(n, complex)) == []


@pytest.mark.parametrize("obstacles", [2, 40])
def test_obstacles_match(obstacles: int) -> None:
    # 2 obstacles x 150 agents: every pair tested in the kernel; 40: the k-d tree's pairs.
    n = 150 if obstacles == 2 else 120
    ctrl, p, phi, v = _jitter(n, 7, 0.1, 0.3)
    rng = np.random.default_rng(8)
    side = np.sqrt(n)
    obs = Rectangles(side * (rng.random(obstacles) + 1j * rng.random(obstacles)),
                     rng.uniform(0, np.pi, obstacles), rng.uniform(0.3, 1.5, obstacles),
                     rng.uniform(0.2, 0.5, obstacles))
    ref = CompositeController(ctrl.law, GAINS, ctrl.lengths, ctrl.widths, obs, ctrl.links,
                              report_radius=1.0)
    ref.reset(v_tilde0=ctrl.v_tilde)
    _, diag = ref.step(p, phi, v, 0.01)
    assert (diag.obs_d < GAINS.R_a).any()
    assert (n * obstacles > compiled.ALL_OBSTACLE_PAIRS_MAX) == (obstacles == 40)
    assert _compare(ref, p, phi, v) == []
    assert _compare(ref, p, phi, v, obstacle_avoidance=False) == []
    # the agent-obstacle terms off: G as if no obstacle stood there, and it differs
    a, _ = _pair(ref, obstacle_avoidance=False)
    bare = CompositeController(ctrl.law, GAINS, ctrl.lengths, ctrl.widths, links=ctrl.links,
                               report_radius=1.0)
    bare.reset(v_tilde0=ctrl.v_tilde)
    G_off = a.step(p, phi, v, 0.01)[1].G
    assert np.array_equal(G_off, bare.step(p, phi, v, 0.01)[1].G)
    assert not np.array_equal(G_off, diag.G)


def test_leader_follower_and_switched_off_terms_match() -> None:
    ctrl, p, phi, v = _jitter(12, 3, 0.15, 0.4)
    lead = [0, 5]
    law = FormationLaw.build(ctrl.law.beta, ctrl.law.sensing, leaders=lead,
                             rng=np.random.default_rng(1))
    ref = CompositeController(law, GAINS, ctrl.lengths, ctrl.widths, links=ctrl.links)
    ref.reset(v_tilde0=ctrl.v_tilde)
    leader_ref = (p[lead] + 0.1, np.full(2, 0.2 + 0.1j), np.full(2, 0.01j))
    assert _compare(ref, p, phi, v, leader_ref) == []
    assert _compare(ref, p, phi, v, leader_ref, avoidance=False) == []
    assert _compare(ref, p, phi, v, leader_ref, maintenance=False) == []
    # Stretched links: the maintenance term is active.
    far = 2.4 * p
    assert _compare(ref, far, phi, v, leader_ref) == []


def _pure_sign_differences(ref: CompositeController, p: np.ndarray, phi: np.ndarray,
                           v: np.ndarray, **gains: object) -> tuple[list[str], int]:
    """:func:`_compare` at eps = 0 (the paper's pure sgn), where summation order may flip
    the sign of a G or zeta that is zero up to rounding: the switched terms are compared
    on the agents whose G (zeta) is exactly 0 in both or above 1e-9 of the largest |G|
    (|zeta|), the rest exactly. Returns the differing fields and the agents compared."""
    a, b = _pair(ref, eps=0.0, **gains)
    u1, d1 = a.step(p, phi, v, 0.01)
    u2, d2 = b.step(p, phi, v, 0.01)
    bad = [f for f in _differences(d1, d2) if f not in ("u_c", "u_a")]
    settled = np.ones(len(p), bool)
    for term, field in (("u_c", "G"), ("u_a", "zeta")):
        g1, g2 = getattr(d1, field), getattr(d2, field)
        scale = float(np.abs(g1).max(initial=0.0))
        ok = ((g1 == 0) & (g2 == 0)) | (np.abs(g1) > 1e-9 * scale)
        settled &= ok
        x, y = getattr(d1, term)[ok], getattr(d2, term)[ok]
        if not np.allclose(x, y, rtol=TOL, atol=TOL):
            bad.append(term)
    for name, x, y in (("a", u1, u2), ("p_tilde", a.p_tilde, b.p_tilde),
                       ("v_tilde", a.v_tilde, b.v_tilde)):
        if not np.allclose(x[settled], y[settled], rtol=TOL, atol=TOL):
            bad.append(name)
    return bad, int(settled.sum())


@pytest.mark.parametrize("seed", range(4))
def test_pure_sign_at_eps_zero_matches_the_reference(seed: int) -> None:
    n = compiled.ALL_PAIRS_MAX + 12
    ctrl, p, phi, v = _jitter(n, seed, 0.2, 0.6)
    a, _ = _pair(ctrl, eps=0.0)
    _, diag = a.step(p, phi, v, 0.01)
    assert (np.abs(diag.G) > 0).sum() > n // 4  # the avoidance term acts on many agents
    bad, compared = _pure_sign_differences(ctrl, p, phi, v)
    assert bad == [] and compared >= n - 2
    # stretched links: the maintenance term's pure sign
    far = 2.4 * p
    _, diag = a.step(far, phi, v, 0.01)
    assert (np.abs(diag.zeta) > 0).any()
    bad, compared = _pure_sign_differences(ctrl, far, phi, v)
    assert bad == [] and compared >= n - 2


def test_pure_sign_comparison_catches_a_different_law() -> None:
    # Negative control of the eps = 0 comparison: mu3 changed by one part in 10^9.
    ctrl, p, phi, v = _jitter(10, 0, 0.2, 0.6)
    a, _ = _pair(ctrl, eps=0.0)
    _, b = _pair(ctrl, eps=0.0, mu3=GAINS.mu3 * (1 + 1e-9))
    _, d1 = a.step(p, phi, v, 0.01)
    _, d2 = b.step(p, phi, v, 0.01)
    assert "u_c" in _differences(d1, d2)


def test_a_different_law_is_caught() -> None:
    # Negative control: the comparison sees a gain changed by one part in 10^9.
    ctrl, p, phi, v = _jitter(10, 0, 0.2, 0.6)
    a, _ = _pair(ctrl)
    _, b = _pair(ctrl, mu3=GAINS.mu3 * (1 + 1e-9))
    _, d1 = a.step(p, phi, v, 0.01)
    _, d2 = b.step(p, phi, v, 0.01)
    assert "u_c" in _differences(d1, d2)


def test_bad_gains_raise_the_reference_errors() -> None:
    ctrl, _, _, _ = _jitter(4, 0, 0.0, 0.0)
    bad = dataclasses.replace(GAINS, mu1=100.0)
    for cls in (CompositeController, CompiledController):
        with pytest.raises(ValueError, match="mu1"):
            c = cls(ctrl.law, bad, ctrl.lengths, ctrl.widths, links=ctrl.links)
            c.reset()
            c.step(np.arange(4) * 5.0 + 0j, np.zeros(4), np.zeros(4, complex), 0.01)


def test_non_finite_poses_raise() -> None:
    ctrl, p, phi, v = _jitter(5, 0, 0.0, 0.0)
    _, b = _pair(ctrl)
    p[2] = np.nan
    with pytest.raises(ValueError, match="finite"):
        b.step(p, phi, v, 0.01)



def _bits(x: object) -> np.ndarray:
    return np.ascontiguousarray(x).view(np.uint8)


def _step_bits(ctrl: CompositeController, p: np.ndarray, phi: np.ndarray, v: np.ndarray,
               exact: bool) -> list[np.ndarray]:
    """Every output of one compiled step as bytes: heard exact (None) or the same values
    passed as a :class:`~controllers.formation.Heard`."""
    _, b = _pair(ctrl)
    law = b.law
    heard = None if exact else Heard(p[law.sensing[:, 1]] - p[law.sensing[:, 0]],
                                     b.p_tilde[law.sensing[:, 0]], b.v_tilde[law.comm[:, 1]])
    a, d = b.control(b.proximity(p, phi), p, v, 0.01, heard=heard)
    return [_bits(a), _bits(b.p_tilde), _bits(b.v_tilde),
            *(_bits(getattr(d, f.name)) for f in dataclasses.fields(Diagnostics))]


@pytest.mark.parametrize("seed", range(4))
def test_the_kernels_own_derivatives_and_heard_values_are_the_passed_ones_bit_for_bit(
        seed: int, monkeypatch: pytest.MonkeyPatch) -> None:
    # With numpy at its baseline the law kernel derives Theta' and Lambda' and forms the
    # exact heard values itself; passed in (numpy's calls, an explicit Heard) they must give
    # the same bytes. Stretched links and close pairs: both barriers act.
    if not barrier.LIBM:
        pytest.skip("numpy's dispatch is free here: the kernel does not derive")
    ctrl, p, phi, v = _jitter(12, seed, 0.2, 0.6)
    p = p * np.linspace(1.0, 2.4, len(p))
    inside = _step_bits(ctrl, p, phi, v, exact=True)
    monkeypatch.setattr(barrier, "LIBM", False)
    passed = _step_bits(ctrl, p, phi, v, exact=False)
    assert all(np.array_equal(x, y) for x, y in zip(inside, passed, strict=True))
    # The comparison sees one ulp of one derivative (the negative control).
    real = barrier.dtheta
    monkeypatch.setattr(barrier, "dtheta", lambda d, *g: (
        None if (x := real(d, *g)) is None else np.nextafter(x, np.inf)))
    nudged = _step_bits(ctrl, p, phi, v, exact=False)
    assert not all(np.array_equal(x, y) for x, y in zip(inside, nudged, strict=True))


def _case(name: str) -> tuple[CompositeController, np.ndarray, np.ndarray, np.ndarray,
                              tuple[np.ndarray, np.ndarray, np.ndarray] | None]:
    """A controller and a state for each broad-phase path and mode of the one-call step."""
    n = {"neighbour list": compiled.ALL_PAIRS_MAX + 12, "obstacles": 120}.get(name, 12)
    ctrl, p, phi, v = _jitter(n, 5, 0.2, 0.6)
    p = p * np.linspace(1.0, 2.4, n)  # stretched links too: both barriers act
    g = dataclasses.replace(GAINS, avoidance=name != "avoidance off",
                            obstacle_avoidance=name != "obstacle terms off")
    law, obs, leader_ref = ctrl.law, Rectangles(), None
    if name == "leaders":
        law = FormationLaw.build(law.beta, law.sensing, leaders=[0, 5],
                                 rng=np.random.default_rng(1))
        leader_ref = (p[[0, 5]] + 0.1, np.full(2, 0.2 + 0.1j), np.full(2, 0.01j))
    if name in ("obstacles", "obstacle terms off"):
        rng = np.random.default_rng(8)
        k = 40  # 40 x 120 pairs: the candidates come from the k-d tree
        side = float(np.abs(p).max())
        obs = Rectangles(side * (rng.random(k) + 1j * rng.random(k)), rng.uniform(0, 3, k),
                         rng.uniform(0.3, 1.5, k), rng.uniform(0.2, 0.5, k))
    ref = CompositeController(law, g, ctrl.lengths, ctrl.widths, obs, ctrl.links,
                              report_radius=1.0)
    ref.reset(v_tilde0=ctrl.v_tilde)
    return ref, p, phi, v, leader_ref


def _outputs(c: CompositeController, a: np.ndarray, d: Diagnostics) -> list[np.ndarray]:
    return [_bits(a), _bits(c.p_tilde), _bits(c.v_tilde),
            *(_bits(getattr(d, f.name)) for f in dataclasses.fields(Diagnostics))]


@pytest.mark.parametrize("name", ["grid", "neighbour list", "obstacles", "obstacle terms off",
                                  "leaders", "avoidance off"])
def test_the_one_call_step_is_proximity_then_control_bit_for_bit(name: str) -> None:
    # CompiledController.step runs near and the law in one compiled call, its constants
    # packed; it must return the very bytes of the two calls a run makes.
    if not barrier.LIBM:
        pytest.skip("numpy's dispatch is free here: step makes the two calls")
    ref, p, phi, v, leader_ref = _case(name)
    _, one = _pair(ref)
    _, two = _pair(ref)
    for k in range(3):  # p~, v~ carried from step to step
        x = one.step(p + 0.01 * k, phi, v, 0.01, leader_ref)
        y = CompositeController.step(two, p + 0.01 * k, phi, v, 0.01, leader_ref)
        assert all(np.array_equal(s, t) for s, t in
                   zip(_outputs(one, *x), _outputs(two, *y), strict=True)), (name, k)
    if name == "grid":  # the comparison sees one ulp of p~ (the negative control)
        two.p_tilde[3] = np.nextafter(two.p_tilde[3].real, np.inf) + 1j * two.p_tilde[3].imag
        x, y = one.step(p, phi, v, 0.01), CompositeController.step(two, p, phi, v, 0.01)
        assert not all(np.array_equal(s, t) for s, t in
                       zip(_outputs(one, *x), _outputs(two, *y), strict=True))
    diag = one.step(p, phi, v, 0.01, leader_ref)[1]
    near = one.proximity(p, phi)  # Diagnostics.near: the distances the step used
    assert all(np.array_equal(_bits(getattr(diag.near, f.name)), _bits(getattr(near, f.name)))
               for f in dataclasses.fields(Near))
    assert (np.abs(diag.G) > 0).any() == (name != "avoidance off")
    assert (np.abs(diag.zeta) > 0).any()
    if name == "obstacles":
        assert (diag.obs_d < GAINS.R_a).any()
