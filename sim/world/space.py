"""The pymunk world: one dynamic box per agent, static boxes for obstacles, and the audit.

pymunk is the independent judge of "no collision": its own collision detection records every
contact (``begin`` events) and, in a second space of rounded copies of the boxes, measures
the clearance of every close pair. Neither uses the geometry of ``controllers/``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pymunk
import pymunk.batch as batch
from pymunk._chipmunk import lib

from controllers.composite import Rectangles
from sim.world.cpbody import addresses, apply, place, read_state
from sim.world.dynamics import Actuation, Dynamics, Fleet, State
from sim.world.dynamics.double_integrator import DoubleIntegrator
from sim.world.records import Transfer, code_table, measure
from sim.world.substeps import SPACE_STEP, address, hold

AGENT = 1
OBSTACLE = 2
# The world's bodies and the audit's copies are read and written in place every step
# (sim.world.cpbody); pymunk.batch, one C call for every body or arbiter, brings back the
# audit's pairs and copies motion between worlds (every field a step integrates). Records
# follow chipmunk's iteration order.
_STATE = (batch.BodyFields.POSITION | batch.BodyFields.ANGLE | batch.BodyFields.VELOCITY
          | batch.BodyFields.ANGULAR_VELOCITY)
# Layout strides are pymunk properties that sum over the fields on every read: read once.
_STATE_STRIDE = batch.get_body_layout(_STATE).float_stride
_NEAR = (batch.ArbiterFields.BODY_A_ID | batch.ArbiterFields.BODY_B_ID
         | batch.ArbiterFields.CONTACT_COUNT | batch.ArbiterFields.DISTANCE_1
         | batch.ArbiterFields.DISTANCE_2)
_NEAR_LAYOUT = batch.get_arbiter_layout(_NEAR)
_NEAR_INT_STRIDE, _NEAR_FLOAT_STRIDE = _NEAR_LAYOUT.int_stride, _NEAR_LAYOUT.float_stride
_BODY_A = _NEAR_LAYOUT[batch.ArbiterFields.BODY_A_ID][0]
_BODY_B = _NEAR_LAYOUT[batch.ArbiterFields.BODY_B_ID][0]
assert _BODY_B == _BODY_A + 1  # audit_pairs reads both ids from _BODY_A on
_COUNT = _NEAR_LAYOUT[batch.ArbiterFields.CONTACT_COUNT][0]
_D1 = _NEAR_LAYOUT[batch.ArbiterFields.DISTANCE_1][0]
_D2 = _NEAR_LAYOUT[batch.ArbiterFields.DISTANCE_2][0]
AGENT_AGENT = 0
AGENT_OBSTACLE = 1


@dataclass(frozen=True)
class Contact:
    """A pymunk ``begin`` event: two shapes started touching at time ``t``.

    ``kind`` is ``AGENT_AGENT`` (``j`` an agent) or ``AGENT_OBSTACLE`` (``j`` an obstacle).
    ``depth`` is pymunk's reported penetration (positive = overlapping) at the first point.
    """

    t: float
    kind: int
    i: int
    j: int
    point: complex
    depth: float


@dataclass(slots=True)
class Clearance:
    """pymunk's clearance of every pair closer than the audit radius, at one instant.

    ``i``/``j`` agent pairs (i < j) and ``d`` their clearance; ``oi``/``ok``/``od`` agents
    against obstacles. Rows are sorted by pair. For disjoint boxes ``d`` is the exact
    distance; for overlapping ones minus the penetration depth (docs/paper.md §2).
    Slotted, not frozen, as :class:`controllers.sensing.Near`: one is made every control
    step.
    """

    i: np.ndarray
    j: np.ndarray
    d: np.ndarray
    oi: np.ndarray
    ok: np.ndarray
    od: np.ndarray


class World:
    """Agents as dynamic pymunk boxes in a gravity-free, damping-free space.

    Parameters
    ----------
    p0, phi0, v0 : (n,) arrays
        Initial centres (complex), headings and velocities (complex).
    lengths, widths, masses : (n,) arrays
        Box sizes along body x and y, and masses (moment from ``moment_for_box``).
    obstacles : Rectangles
        Static boxes.
    clearance_radius : float
        :meth:`clearance` measures every pair closer than this.
    dynamics : callable
        Makes the dynamics model from the :class:`~sim.world.dynamics.Fleet` (a
        :class:`~sim.world.dynamics.Dynamics` subclass; default the double integrator).
    contacts : bool
        False puts every box in one pymunk group, whose shapes never collide: the boxes
        pass through each other and the obstacles, and no contact is recorded (the
        benchmark's reference run, docs/benchmark.md).
    """

    def __init__(self, p0: np.ndarray, phi0: np.ndarray, v0: np.ndarray,
                 lengths: np.ndarray, widths: np.ndarray, masses: np.ndarray,
                 obstacles: Rectangles, *, clearance_radius: float,
                 dynamics: Callable[[Fleet], Dynamics] = DoubleIntegrator,
                 contacts: bool = True) -> None:
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.damping = 1.0
        self.lengths = np.asarray(lengths, float)
        self.widths = np.asarray(widths, float)
        self.masses = np.asarray(masses, float)
        self.time = 0.0
        self.contacts: list[Contact] = []
        agent_shapes, obstacle_shapes = _add_boxes(
            self.space, p0, phi0, v0, self.lengths, self.widths, self.masses, obstacles)
        self.bodies = [s.body for s in agent_shapes if s.body is not None]
        self._shape_key: dict[pymunk.Shape, int] = {}  # shape -> agent or obstacle index
        for kind, shapes in ((AGENT, agent_shapes), (OBSTACLE, obstacle_shapes)):
            for k, shape in enumerate(shapes):
                shape.collision_type = kind
                self._shape_key[shape] = k
                if not contacts:
                    shape.filter = pymunk.ShapeFilter(group=1)
        # Exactly one handler per counted category: wildcard handlers would stack and
        # double-count (pymunk 7 behaviour).
        self.space.on_collision(AGENT, AGENT, begin=self._begin, data=AGENT_AGENT)
        self.space.on_collision(AGENT, OBSTACLE, begin=self._begin, data=AGENT_OBSTACLE)
        ids = _batch_ids(self.space)
        self._rows = _rows_of(ids, self.bodies)
        self.dynamics = dynamics(Fleet(self.masses, np.array([b.moment for b in self.bodies]),
                                       self.lengths, self.widths))
        self._actuation = Actuation(len(self.bodies))
        self._addresses = addresses(self.bodies)
        self._hook = self.dynamics.substep
        self._bodies = _Bodies(self) if self._hook is not None else None
        if self.dynamics.applies_wrench and self._hook is None:
            raise TypeError(f"{type(self.dynamics).__name__} applies its wrench in a substep "
                            "hook but has none")
        self._write = not self.dynamics.applies_wrench
        self._stepped = self._closed = False
        self._space_at = address(self.space)
        self._substep = np.zeros(1, np.int64)  # hold()'s substep running (_now)
        self._h = 0.0
        self._probe = _ClearanceProbe(p0, phi0, self.lengths, self.widths, obstacles,
                                      clearance_radius)

    @property
    def n(self) -> int:
        return len(self.bodies)

    def close(self) -> None:
        """Remove every body and shape from both spaces (chipmunk frees them); the world
        cannot step after this. Recorded contacts stay."""
        for space in (self.space, self._probe.space):
            space.remove(*space.shapes, *space.bodies)
        self.bodies = []
        self._closed = True

    def _begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, kind: int) -> None:
        a, b = arbiter.shapes
        i, j = self._shape_key[a], self._shape_key[b]
        if kind == AGENT_AGENT and i > j:
            i, j = j, i
        if kind == AGENT_OBSTACLE and a.collision_type == OBSTACLE:
            i, j = j, i
        points = arbiter.contact_point_set.points
        if points:
            pt = points[0].point_a
            point, depth = complex(pt.x, pt.y), -float(points[0].distance)
        else:
            point, depth = complex(np.nan, np.nan), 0.0
        self.contacts.append(Contact(self._now(), kind, i, j, point, depth))

    def _now(self) -> float:
        """The time of the substep chipmunk is stepping: inside :func:`sim.world.substeps.hold`
        the world's time has not moved since the step began, so the ``h`` of each substep
        before this one is added to it, in the order the Python loop adds them."""
        t = self.time
        for _ in range(int(self._substep[0])):
            t += self._h
        return t

    def state(self) -> State:
        """The state read from the bodies in place (:mod:`sim.world.cpbody`): centres
        (complex), headings, velocities (complex), angular velocities."""
        if self._closed:
            raise RuntimeError("the world is closed: its bodies are gone")
        pv, angles = read_state(self._addresses)
        return State(pv[0], angles[0], pv[1], angles[1])

    def step(self, command: np.ndarray, dt: float, substeps: int) -> None:
        """Hold ``command`` (per agent, of the model's command space) for ``dt``, over
        ``substeps`` physics steps.

        The model writes the forces (and torques) once, and again before each substep if it
        has a substep hook. chipmunk clears forces after every step, so they are written
        into the bodies, in place (:mod:`sim.world.cpbody`), before each substep (zero-order
        hold), by the world or, for a model that ``applies_wrench``, by its hook. Held
        forces take one compiled call for all the substeps (:mod:`sim.world.substeps`), as
        does a model's own compiled loop (``Dynamics.run_substeps``).
        """
        if self._closed:  # a hook would reach the freed bodies
            raise RuntimeError("the world is closed: it cannot step")
        out = self._actuation
        self.dynamics.command(command, out)
        hook, bodies, write = self._hook, self._bodies, self._write
        h = dt / substeps
        force, torque, bodies_at = out.force, out.torque, self._addresses
        if self._stepped:  # one compiled call: held forces, or the model's own loop
            self._h = h
            if hook is None:
                hold(SPACE_STEP, self._space_at, bodies_at, force, torque, h, substeps,
                     self._substep)
                ran = True
            else:
                assert bodies is not None
                ran = self.dynamics.run_substeps(self._space_at, h, substeps, bodies,
                                                 self._substep)
            if ran:
                self._substep[0] = 0
                for _ in range(substeps):
                    self.time += h
                return
        space, cp_step = self.space._space, lib.cpSpaceStep
        for _ in range(substeps):
            if hook is not None:
                assert bodies is not None
                hook(h, bodies, out)
            if write:
                apply(bodies_at, force, torque)
            # Through pymunk the first time (its checks of the bodies just added), straight
            # into chipmunk afterwards: nothing is added or removed during a world's steps,
            # and no post-step callback is registered.
            if self._stepped:
                cp_step(space, h)
            else:
                self.space.step(h)
                self._stepped = True
            self.time += h

    def take_motion(self, other: World) -> None:
        """Give the agents the poses and velocities (linear, angular) of ``other``'s agents.

        ``other`` holds the same agents (``rectform bench`` times a bare pymunk step of the
        bodies in the motion the closed loop gave them).
        """
        mine, theirs = batch.Buffer(), batch.Buffer()
        batch.get_space_bodies(self.space, _STATE, mine)
        batch.get_space_bodies(other.space, _STATE, theirs)
        stride = _STATE_STRIDE
        rec = np.frombuffer(mine.float_buf(), float).reshape(-1, stride).copy()
        rec[self._rows] = np.frombuffer(theirs.float_buf(), float).reshape(-1, stride)[other._rows]
        buf = batch.Buffer()
        buf.set_float_buf(rec.ravel())
        batch.set_space_bodies(self.space, _STATE, buf)

    def clearance(self, p: np.ndarray, phi: np.ndarray) -> Clearance:
        """pymunk's clearance of every pair closer than ``clearance_radius``.

        ``p``, ``phi`` are the poses just read by :meth:`state`; they only place the rounded
        copies (see :class:`_ClearanceProbe`), every distance is chipmunk's.
        """
        return self._probe.measure(p, phi)


class _Bodies:
    """A world's agents as a substep hook reaches them (:class:`~sim.world.dynamics.Bodies`):
    the state read in place, or the bodies' addresses for a compiled pass."""

    def __init__(self, world: World) -> None:
        self.read = world.state
        self.addresses = world._addresses


def _add_boxes(space: pymunk.Space, p0: np.ndarray, phi0: np.ndarray, v0: np.ndarray,
               lengths: np.ndarray, widths: np.ndarray, masses: np.ndarray,
               obstacles: Rectangles, radius: float = 0.0
               ) -> tuple[list[pymunk.Poly], list[pymunk.Poly]]:
    """One dynamic box per agent and one static box (own body) per obstacle, frictionless.

    ``radius`` rounds the corners (pymunk's ``Poly`` radius). Returns the agents' shapes
    and the obstacles' shapes, in index order.
    """
    shapes, obstacle_shapes = [], []
    for k in range(len(masses)):
        m, size = float(masses[k]), (float(lengths[k]), float(widths[k]))
        body = pymunk.Body(m, pymunk.moment_for_box(m, size))
        body.position = (float(p0[k].real), float(p0[k].imag))
        body.angle = float(phi0[k])
        body.velocity = (float(v0[k].real), float(v0[k].imag))
        shape = pymunk.Poly.create_box(body, size, radius=radius)
        shape.friction = 0.0
        shape.elasticity = 0.0
        space.add(body, shape)
        shapes.append(shape)
    for k in range(len(obstacles)):
        body = pymunk.Body(body_type=pymunk.Body.STATIC)
        body.position = (float(obstacles.c[k].real), float(obstacles.c[k].imag))
        body.angle = float(obstacles.phi[k])
        shape = pymunk.Poly.create_box(body, (float(obstacles.l[k]), float(obstacles.w[k])),
                                       radius=radius)
        shape.friction = 0.0
        space.add(body, shape)
        obstacle_shapes.append(shape)
    space.reindex_static()
    return shapes, obstacle_shapes


def _batch_ids(space: pymunk.Space) -> np.ndarray:
    """Body ids in pymunk.batch record order (chipmunk's body iteration order)."""
    buf = batch.Buffer()
    batch.get_space_bodies(space, batch.BodyFields.BODY_ID, buf)
    return np.frombuffer(buf.int_buf(), dtype=np.uintp).copy()


def _rows_of(ids: np.ndarray, bodies: list[pymunk.Body]) -> np.ndarray:
    """Each body's row in pymunk.batch records whose body ids are ``ids``."""
    row = {int(body_id): r for r, body_id in enumerate(ids)}
    return np.array([row[b.id] for b in bodies], np.int64)


class _ClearanceProbe:
    """pymunk's own collision detection as a distance sensor.

    A second space holds a copy of every box with its corners rounded by ``h = radius / 2``.
    Two copies touch exactly when the boxes are closer than ``radius``, and chipmunk's
    narrow phase (GJK, or EPA when the boxes overlap) reports each touching pair with
    ``distance = clearance - 2 h``. Every control step the copies are placed at the agents'
    poses with zero velocity, in place (:func:`sim.world.cpbody.place`: what pymunk's
    setters would leave, bit for bit), and the space is stepped once; all pairs come back
    through pymunk's batch callback, the placement, the step, the transfer and the decode in
    one compiled call (:func:`sim.world.records.measure`), so the audit costs no Python per
    pair.

    Nothing in this space moves: ``collision_slop = inf`` turns position correction off,
    and the solver's impulses only reach velocities, which the next placement zeroes.
    ``collision_persistence = 1`` drops every pair that did not touch in this step. The
    space never lets bodies sleep (pymunk's default), which the placement in place needs.
    """

    def __init__(self, p0: np.ndarray, phi0: np.ndarray, lengths: np.ndarray,
                 widths: np.ndarray, obstacles: Rectangles, radius: float) -> None:
        if not radius > 0:
            raise ValueError(f"clearance radius must be > 0, got {radius!r}")
        self.h = 0.5 * float(radius)
        n = len(lengths)
        self.space = pymunk.Space()
        self.space.collision_slop = math.inf
        self.space.collision_persistence = 1
        self.space.iterations = 1
        agents, obstacle_shapes = _add_boxes(self.space, p0, phi0, np.zeros(n, complex),
                                             lengths, widths, np.ones(n), obstacles, self.h)
        assert self.space.sleep_time_threshold == math.inf
        ids = _batch_ids(self.space)
        copies = [s.body for s in agents if s.body is not None]
        rows = _rows_of(ids, copies)
        obstacle_rows = _rows_of(ids, [s.body for s in obstacle_shapes if s.body is not None])
        # Body id -> code: agent k -> k, obstacle k -> n + k.
        code = np.empty(len(ids), np.int64)
        code[rows] = np.arange(n)
        code[obstacle_rows] = n + np.arange(len(obstacle_rows))
        self._table, self._codes = code_table(ids, code)
        self._n, self._k = n, len(obstacle_shapes)
        self._copies = copies  # alive as long as the probe: their addresses are read
        self._addresses = addresses(copies)
        self._near = Transfer(self.space, _NEAR)
        self._layout = np.array([_NEAR_INT_STRIDE, _NEAR_FLOAT_STRIDE, _BODY_A, _COUNT, _D1,
                                 _D2, n, self._k], np.int64)
        self._stepped = False

    def measure(self, p: np.ndarray, phi: np.ndarray) -> Clearance:
        """Place the copies at ``p``, ``phi`` and collect every touching pair."""
        p, phi = np.asarray(p, np.complex128), np.asarray(phi, float)
        first = not self._stepped
        if first:  # through pymunk the first time: its checks of the bodies just added
            place(self._addresses, p, phi)
            self.space.step(1.0)  # nothing moves: only collision detection
            self._stepped = True
        rows, d, P = measure(self._near.calls, self._layout, self._addresses, p, phi,
                             not first, self._table, self._codes, 2.0 * self.h)
        Q = len(d) - P
        return Clearance(rows[:P], rows[P:2 * P], d[:P], rows[2 * P:2 * P + Q],
                         rows[2 * P + Q:], d[P:])
