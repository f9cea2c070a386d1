"""Compiled code reads and writes chipmunk's bodies in place: the offsets hold the fields
pymunk's accessors see (and a wrong one is refused on import, naming the field), the state
read in place is pymunk's bit for bit, the rotation chipmunk keeps is numpy's
``exp(1j angle)`` bit for bit, a placement in place leaves the bodies as pymunk's setters
do, bit for bit, the forces the world writes are the bodies' forces, and a closed world
refuses to step or read rather than reach freed bodies."""

from __future__ import annotations

import numpy as np
import pymunk
import pytest
from numba import njit
from pymunk import batch
from pymunk._chipmunk import ffi

from controllers.sensing import Rectangles
from sim.world import cpbody
from sim.world.space import _STATE, World, _batch_ids, _rows_of


@njit
def _read(bodies: np.ndarray, offset: int) -> np.ndarray:
    out = np.empty(len(bodies))
    for k in range(len(bodies)):
        out[k] = cpbody.words(bodies[k])[offset]
    return out


def _turning(n: int, seed: int = 0) -> tuple[pymunk.Space, list[pymunk.Body]]:
    rng = np.random.default_rng(seed)
    space, bodies = pymunk.Space(), []
    for k in range(n):
        body = pymunk.Body(1.0, 0.1)
        body.position = (float(k % 50), float(k // 50))  # 1 m apart: no contact
        body.angle = float(rng.uniform(-100.0, 100.0))
        body.angular_velocity = float(7.0 * rng.standard_normal())
        body.velocity = tuple(rng.standard_normal(2))
        space.add(body, pymunk.Poly.create_box(body, (0.2, 0.1)))
        bodies.append(body)
    for _ in range(5):
        space.step(0.01)
    return space, bodies


def test_the_offsets_hold_what_pymunk_reads() -> None:
    _, bodies = _turning(50)
    at = cpbody.addresses(bodies)
    np.testing.assert_array_equal(_read(at, cpbody.ANGLE), [b.angle for b in bodies])
    np.testing.assert_array_equal(_read(at, cpbody.ANGULAR_VELOCITY),
                                  [b.angular_velocity for b in bodies])
    np.testing.assert_array_equal(_read(at, cpbody.VELOCITY), [b.velocity.x for b in bodies])
    np.testing.assert_array_equal(_read(at, cpbody.VELOCITY + 1),
                                  [b.velocity.y for b in bodies])


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint64)  # -0.0 and 0.0 differ here


def test_the_state_read_in_place_is_pymunks_bit_for_bit() -> None:
    _, bodies = _turning(500, seed=2)
    bodies[0].position, bodies[1].position = (0.0, -0.0), (-0.0, 0.0)  # signed zeros
    bodies[2].velocity = (-0.0, 0.0)
    (p, v), (phi, omega) = cpbody.read_state(cpbody.addresses(bodies))
    x, y = (np.array([getattr(b.position, c) for b in bodies]) for c in "xy")
    vx, vy = (np.array([getattr(b.velocity, c) for b in bodies]) for c in "xy")
    np.testing.assert_array_equal(_bits(p), _bits(x + 1j * y))  # as numpy forms them
    np.testing.assert_array_equal(_bits(phi), _bits(np.array([b.angle for b in bodies])))
    np.testing.assert_array_equal(_bits(v), _bits(vx + 1j * vy))
    np.testing.assert_array_equal(_bits(omega),
                                  _bits(np.array([b.angular_velocity for b in bodies])))


def test_chipmunks_rotation_is_numpys_exp_of_the_angle_bit_for_bit() -> None:
    _, bodies = _turning(2000, seed=1)
    at = cpbody.addresses(bodies)
    heading = np.exp(1j * np.array([b.angle for b in bodies]))
    np.testing.assert_array_equal(_read(at, cpbody.ROTATION), heading.real)
    np.testing.assert_array_equal(_read(at, cpbody.ROTATION + 1), heading.imag)


def _words(bodies: list[pymunk.Body]) -> np.ndarray:
    """Every double of each body's ``cpBody`` after the two function pointers, as bits."""
    return np.array([_bits(np.frombuffer(ffi.buffer(ffi.cast("double *", b._body), 8 * 23),
                                         float)[2:]) for b in bodies])


def test_a_placement_in_place_leaves_the_bodies_as_pymunks_setters_do() -> None:
    spaces = [_turning(300, seed=4) for _ in range(2)]  # twins, in motion and turning
    for _, bodies in spaces:
        for b in bodies[:100]:  # an offset centre of gravity: the setters' full formula
            b.center_of_gravity = (0.0625, -0.03125)
    rng = np.random.default_rng(5)
    p = 40.0 * (rng.standard_normal(300) + 1j * rng.standard_normal(300))
    p[:4] = [0.0, complex(-0.0, 0.0), complex(0.0, -0.0), complex(-0.0, -0.0)]
    phi = rng.uniform(-50.0, 50.0, 300)
    phi[4:6] = 0.0, -0.0
    (space, by_setters), (_, in_place) = spaces
    rows = _rows_of(_batch_ids(space), by_setters)  # the batch's rows, in chipmunk's order
    layout = batch.get_body_layout(_STATE)
    records = np.zeros((300, layout.float_stride))  # at rest
    x, angle = layout[batch.BodyFields.POSITION][0], layout[batch.BodyFields.ANGLE][0]
    records[rows, x], records[rows, x + 1], records[rows, angle] = p.real, p.imag, phi
    buf = batch.Buffer()
    buf.set_float_buf(records.ravel())
    batch.set_space_bodies(space, _STATE, buf)
    cpbody.place(cpbody.addresses(in_place), p, phi)
    np.testing.assert_array_equal(_words(in_place), _words(by_setters))
    moved = p.copy()
    moved[7] += 1e-12  # negative control: the comparison sees one placement differ
    cpbody.place(cpbody.addresses(in_place), moved, phi)
    assert not np.array_equal(_words(in_place), _words(by_setters))


def test_a_wrong_offset_is_refused_naming_the_field(monkeypatch: pytest.MonkeyPatch) -> None:
    cpbody.check_layout()  # the installed pymunk's layout
    monkeypatch.setattr(cpbody, "TORQUE", cpbody.TORQUE + 1)
    with pytest.raises(cpbody.LayoutError, match=r"torque at word 17 \(set -6.25"):
        cpbody.check_layout()


def test_apply_gives_each_body_its_force_and_torque_alone() -> None:
    _, bodies = _turning(4)
    before = [(b.position, b.velocity, b.angle, b.angular_velocity) for b in bodies]
    force = np.array([1.0 - 2.0j, 0.5, -3j, 4.0 + 4.0j])
    torque = np.array([0.25, -1.0, 0.0, 2.0])
    cpbody.apply(cpbody.addresses(bodies), force, torque)
    assert [complex(*b.force) for b in bodies] == list(force)
    assert [b.torque for b in bodies] == list(torque)
    assert [(b.position, b.velocity, b.angle, b.angular_velocity) for b in bodies] == before


def test_a_closed_world_refuses_to_step_or_read() -> None:
    world = World(np.array([0j, 3 + 0j]), np.zeros(2), np.zeros(2, complex), np.full(2, 0.6),
                  np.full(2, 0.3), np.ones(2), Rectangles(), clearance_radius=0.5)
    world.step(np.ones(2, complex), 0.01, 2)
    world.close()
    with pytest.raises(RuntimeError, match="the world is closed"):
        world.step(np.ones(2, complex), 0.01, 2)
    with pytest.raises(RuntimeError, match="the world is closed"):
        world.state()
