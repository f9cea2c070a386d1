"""The unicycle model in pymunk: boxes move only along their heading (no lateral slip
without a contact), coast on circles, keep their wheels within the limit, and the law on
the projected point makes its acceleration the commanded one up to O(h)."""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import pytest

from controllers.dynamics import projected_point
from controllers.sensing import Rectangles
from sim.world.dynamics.unicycle import Unicycle, project
from sim.world.space import World


def _limits(n: int, **given: float) -> dict[str, np.ndarray]:
    figures = {"projection": 0.1, "wheel_radius": 0.05, "wheel_base": 0.3,
               "max_wheel_speed": math.inf, "max_speed": math.inf,
               "max_angular_speed": math.inf, "max_force": math.inf, "max_torque": math.inf}
    return {k: np.full(n, given.get(k, v)) for k, v in figures.items()}


def _world(n: int = 4, v0: np.ndarray | None = None, phi0: np.ndarray | None = None,
           **given: float) -> World:
    p0 = 10.0 * np.arange(n) + 0j  # far apart: no contact
    phi = np.linspace(0.0, 2.0, n) if phi0 is None else phi0
    v = np.zeros(n, complex) if v0 is None else v0
    return World(p0, phi, v, np.full(n, 0.6), np.full(n, 0.3), np.full(n, 2.0), Rectangles(),
                 clearance_radius=0.5, dynamics=partial(Unicycle, limits=_limits(n, **given)))


def _point(world: World) -> tuple[np.ndarray, np.ndarray]:
    s = world.state()
    model = world.dynamics
    assert isinstance(model, Unicycle)
    return projected_point(s.p, np.exp(1j * s.phi), s.v, s.omega, model.d)


def test_no_lateral_slip_without_contact() -> None:
    world = _world()
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(200):
        before = world.state()
        world.step(rng.standard_normal(4) + 1j * rng.standard_normal(4), 0.01, 1)
        after = world.state()
        # one substep moves each centre with the velocity the hook left: along the heading
        # it started from
        dp = (after.p - before.p) * np.exp(-1j * before.phi)
        speed = np.abs(dp) / 0.01
        lateral = np.abs(dp.imag) / 0.01
        moving = speed > 1e-3
        worst = max(worst, float((lateral[moving] / speed[moving]).max(initial=0.0)))
    assert worst < 1e-6
    assert world.dynamics.summary()["max_lateral_slip"] < 1e-9  # m/s, measured by the hook


def test_a_coasting_robot_traces_the_inscribed_polygon_of_its_circle() -> None:
    v, omega, substeps, dt = 0.5, 2.0, 10, 0.01
    h = dt / substeps
    world = _world(1, v0=np.array([v + 0j]), phi0=np.zeros(1), max_force=1e-300,
                   max_torque=1e-300)
    world.bodies[0].angular_velocity = omega
    x0 = world.state().p[0]
    steps = 400  # 4 s: more than a turn (pi s)
    path = [x0]
    for _ in range(steps):
        world.step(np.zeros(1, complex), dt, substeps)
        path.append(world.state().p[0])
    pts = np.array(path)
    # substeps of length v h turning by omega h: a regular polygon of circumradius
    # v h / (2 sin(omega h / 2)) about x0 + v h / (1 - e^{i omega h})
    alpha = omega * h
    centre = x0 + v * h / (1.0 - np.exp(1j * alpha))
    inscribed = v * h / (2.0 * math.sin(0.5 * alpha))
    np.testing.assert_allclose(np.abs(pts - centre), inscribed, rtol=1e-9)
    assert abs(inscribed / (v / omega) - 1.0) <= alpha ** 2 / 24 * (1.0 + alpha ** 2)  # + O(h^4)
    # the period: each substep turns the chord by omega h, so a turn takes 2 pi / omega
    angle = np.unwrap(np.angle((pts - centre) / (x0 - centre)))
    rate = np.polyfit(dt * np.arange(len(pts)), angle, 1)[0]
    assert abs(2.0 * math.pi / rate - 2.0 * math.pi / omega) < 1e-9
    assert abs(world.state().v[0]) == pytest.approx(v, rel=1e-12)  # the speed is kept


def test_wheel_speeds_never_exceed_their_limit() -> None:
    limit = 8.0
    world = _world(max_wheel_speed=limit)
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(300):
        before = world.state()
        world.step(20.0 * (rng.standard_normal(4) + 1j * rng.standard_normal(4)), 0.01, 1)
        after = world.state()
        forward = ((after.p - before.p) * np.exp(-1j * before.phi)).real / 0.01
        omega = (after.phi - before.phi) / 0.01
        wheel = np.maximum(np.abs(forward + 0.15 * omega), np.abs(forward - 0.15 * omega)) / 0.05
        worst = max(worst, float(wheel.max()))
    summary = world.dynamics.summary()
    assert worst <= limit * (1 + 1e-9)
    assert summary["wheel_saturated"]["agent_substeps"] > 0  # the limit acted, and was counted
    assert summary["max_wheel_speed_reached"] <= limit * (1 + 1e-12)


def _acceleration_error(substeps: int) -> float:
    """Largest |mean p'' over a control step - a| of the projected point under a held a."""
    phi0 = np.array([0.0, 1.0])
    world = _world(2, v0=np.array([0.3, -0.2]) * np.exp(1j * phi0), phi0=phi0)
    for body, w in zip(world.bodies, (1.5, -1.0), strict=True):
        body.angular_velocity = w
    a = np.array([0.4 + 0.3j, -0.5 + 0.2j])
    dt, worst = 0.02, 0.0
    _, v = _point(world)
    for _ in range(25):
        world.step(a, dt, substeps)
        _, v_next = _point(world)
        worst = max(worst, float(np.abs((v_next - v) / dt - a).max()))
        v = v_next
    return worst


@pytest.mark.parametrize("substeps", [8, 16])
def test_the_projected_point_accelerates_as_commanded_to_first_order(substeps: int) -> None:
    coarse, fine = _acceleration_error(substeps), _acceleration_error(2 * substeps)
    assert coarse > 1e-6  # not exact: the wrench is held within a substep
    assert 1.8 < coarse / fine < 2.2  # halving the substep halves the error


def test_the_compiled_projection_is_the_numpy_form_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    n = 20000
    p = 10.0 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    phi = 4.0 * rng.standard_normal(n)
    v = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    omega = 3.0 * rng.standard_normal(n)
    d = rng.uniform(0.01, 0.2, n)
    # The signed zeros a fleet at rest starts from, and headings on the axes.
    phi[:100], phi[100:200], phi[200:300], phi[300:400] = 0.0, -0.0, math.pi / 2, math.pi
    omega[:50], omega[50:150] = 0.0, -0.0
    v[:30], v[30:60], p[:20], p[20:40] = 0.0, complex(-0.0, -0.0), 0.0, complex(-0.0, -0.0)
    expected = projected_point(p, np.exp(1j * phi), v, omega, d)
    for got, want in zip(project(p, phi, v, omega, d), expected, strict=True):
        assert np.array_equal(got.view(np.int64), want.view(np.int64))
    moved = project(p, phi + 1e-12, v, omega, d)[0]  # negative control: the bits do move
    assert not np.array_equal(moved.view(np.int64), expected[0].view(np.int64))
