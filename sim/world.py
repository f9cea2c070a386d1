"""The pymunk world: one dynamic box per agent, static boxes for obstacles, and the audit.

pymunk is the independent judge of "no collision": its own collision detection records every
contact (``begin`` events), and its own point queries measure clearance. Neither uses the
geometry of ``controllers/``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymunk
import pymunk.batch as batch

from controllers.composite import Rectangles
from controllers.geometry import box_vertices

AGENT = 1
OBSTACLE = 2
_AGENT_CATEGORY = 0b01
_OBSTACLE_CATEGORY = 0b10
_AGENTS_ONLY = pymunk.ShapeFilter(mask=_AGENT_CATEGORY)
# pymunk.batch reads and writes every body in one C call: per-body Python access cost
# 1.1-2.2 us per body and dominated the loop. Records follow chipmunk's iteration order.
_STATE = batch.BodyFields.POSITION | batch.BodyFields.ANGLE | batch.BodyFields.VELOCITY
_STATE_LAYOUT = batch.get_body_layout(_STATE)
_FORCE_LAYOUT = batch.get_body_layout(batch.BodyFields.FORCE)
_POS = _STATE_LAYOUT[batch.BodyFields.POSITION][0]  # column of x (y follows)
_ANG = _STATE_LAYOUT[batch.BodyFields.ANGLE][0]
_VEL = _STATE_LAYOUT[batch.BodyFields.VELOCITY][0]
_FX = _FORCE_LAYOUT[batch.BodyFields.FORCE][0]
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


@dataclass(frozen=True)
class Clearance:
    """Vertex point queries of one instant, reduced to one row per pair.

    ``i``/``j`` agent pairs (i < j) and ``d`` the minimum over both boxes' vertices of
    pymunk's signed point-to-shape distance; ``oi``/``ok``/``od`` the same for agents
    against obstacles. For disjoint convex boxes this is the exact distance (SPEC §2); only
    pairs closer than the query radius appear. When ``exhaustive`` is False a row is an
    upper bound and only the minimum over all rows is exact (see ``World.clearance``).
    """

    i: np.ndarray
    j: np.ndarray
    d: np.ndarray
    oi: np.ndarray
    ok: np.ndarray
    od: np.ndarray
    exhaustive: bool = True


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
    """

    def __init__(self, p0: np.ndarray, phi0: np.ndarray, v0: np.ndarray,
                 lengths: np.ndarray, widths: np.ndarray, masses: np.ndarray,
                 obstacles: Rectangles) -> None:
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.damping = 1.0
        self.lengths = np.asarray(lengths, float)
        self.widths = np.asarray(widths, float)
        self.masses = np.asarray(masses, float)
        self.time = 0.0
        self.contacts: list[Contact] = []
        self.bodies: list[pymunk.Body] = []
        self._shape_key: dict[pymunk.Shape, tuple[bool, int]] = {}  # shape -> (obstacle?, id)
        self._filters: list[pymunk.ShapeFilter] = []
        for k in range(len(self.masses)):
            m, size = float(self.masses[k]), (float(self.lengths[k]), float(self.widths[k]))
            body = pymunk.Body(m, pymunk.moment_for_box(m, size))
            body.position = (float(p0[k].real), float(p0[k].imag))
            body.angle = float(phi0[k])
            body.velocity = (float(v0[k].real), float(v0[k].imag))
            shape = pymunk.Poly.create_box(body, size)
            shape.collision_type = AGENT
            shape.friction = 0.0
            shape.elasticity = 0.0
            # Each agent its own group: queries from its own vertices skip its own shape.
            shape.filter = pymunk.ShapeFilter(group=k + 1, categories=_AGENT_CATEGORY)
            self._filters.append(shape.filter)
            self.space.add(body, shape)
            self.bodies.append(body)
            self._shape_key[shape] = (False, k)
        for k in range(len(obstacles)):
            body = pymunk.Body(body_type=pymunk.Body.STATIC)
            body.position = (float(obstacles.c[k].real), float(obstacles.c[k].imag))
            body.angle = float(obstacles.phi[k])
            shape = pymunk.Poly.create_box(body, (float(obstacles.l[k]), float(obstacles.w[k])))
            shape.collision_type = OBSTACLE
            shape.friction = 0.0
            shape.filter = pymunk.ShapeFilter(categories=_OBSTACLE_CATEGORY)
            self.space.add(body, shape)
            self._shape_key[shape] = (True, k)
        self._obstacle_vertices = [
            [(z.real, z.imag) for z in row] for row in
            box_vertices(obstacles.c, obstacles.phi, obstacles.l, obstacles.w).tolist()]
        # Exactly one handler per counted category: wildcard handlers would stack and
        # double-count (TOOLCHAIN.md).
        self.space.on_collision(AGENT, AGENT, begin=self._begin, data=AGENT_AGENT)
        self.space.on_collision(AGENT, OBSTACLE, begin=self._begin, data=AGENT_OBSTACLE)
        self.space.reindex_static()
        self._rows = self._batch_order()
        self._state_buf = batch.Buffer()

    @property
    def n(self) -> int:
        return len(self.bodies)

    def _begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, kind: int) -> None:
        a, b = arbiter.shapes
        i, j = self._shape_key[a][1], self._shape_key[b][1]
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
        self.contacts.append(Contact(self.time, kind, i, j, point, depth))

    def _batch_order(self) -> np.ndarray:
        """Row of each agent in pymunk.batch records (chipmunk's body iteration order)."""
        buf = batch.Buffer()
        batch.get_space_bodies(self.space, batch.BodyFields.BODY_ID, buf)
        ids = np.frombuffer(buf.int_buf(), dtype=np.uintp)
        row = {int(body_id): r for r, body_id in enumerate(ids)}
        self._records = len(ids)  # agents and the obstacles' static bodies
        return np.array([row[b.id] for b in self.bodies], np.int64)

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Poses read back from the bodies: centres (complex), headings, velocities."""
        self._state_buf.clear()
        batch.get_space_bodies(self.space, _STATE, self._state_buf)
        rec = np.frombuffer(self._state_buf.float_buf(), float).reshape(
            -1, _STATE_LAYOUT.float_stride)[self._rows]
        p = rec[:, _POS] + 1j * rec[:, _POS + 1]
        return p, rec[:, _ANG].copy(), rec[:, _VEL] + 1j * rec[:, _VEL + 1]

    def step(self, accel: np.ndarray, dt: float, substeps: int) -> None:
        """Hold ``accel`` (complex, per agent) for ``dt``, over ``substeps`` physics steps.

        pymunk clears forces after every ``space.step``, so the force F = m a is set again
        before each substep (zero-order hold); static bodies get 0.
        """
        force = self.masses * accel
        rec = np.zeros((self._records, _FORCE_LAYOUT.float_stride))
        rec[self._rows, _FX] = force.real
        rec[self._rows, _FX + 1] = force.imag
        buf = batch.Buffer()
        buf.set_float_buf(rec.ravel())
        h = dt / substeps
        for _ in range(substeps):
            batch.set_space_bodies(self.space, batch.BodyFields.FORCE, buf)
            self.space.step(h)
            self.time += h

    def clearance(self, p: np.ndarray, phi: np.ndarray, radius: float,
                  exhaustive: bool = True) -> Clearance:
        """Clearance measured by pymunk: point queries at every box vertex.

        ``p``, ``phi`` are the poses just read by ``state()`` (they only place the query
        points; every distance is pymunk's).

        A query from a vertex of agent i returns the other shapes within ``radius`` with
        pymunk's signed distance (negative inside); obstacle vertices are queried against
        agents. For disjoint convex boxes the closest pair always has a vertex at one end,
        so the minimum over both boxes' vertices is the pair's exact clearance.

        ``exhaustive=False`` asks each vertex for its nearest shape only: about 3x cheaper
        in a crowd, and the smallest clearance over all pairs is still exact, but a pair's
        row is then an upper bound (its closest vertex may be nearer to a third box).
        """
        verts = box_vertices(p, phi, self.lengths, self.widths).tolist()
        space, key = self.space, self._shape_key
        if exhaustive:
            query = space.point_query
        else:
            def query(z: tuple[float, float], r: float, flt: pymunk.ShapeFilter) -> list:
                hit = space.point_query_nearest(z, r, flt)
                return [] if hit is None else [hit]
        qa: list[int] = []
        qb: list[int] = []
        qd: list[float] = []
        qobs: list[bool] = []
        for k, (row, flt) in enumerate(zip(verts, self._filters, strict=True)):
            for z in row:
                for info in query((z.real, z.imag), radius, flt):
                    is_obs, j = key[info.shape]
                    qa.append(k)
                    qb.append(j)
                    qd.append(info.distance)
                    qobs.append(is_obs)
        for k, row in enumerate(self._obstacle_vertices):
            for z in row:
                for info in query(z, radius, _AGENTS_ONLY):
                    qa.append(key[info.shape][1])
                    qb.append(k)
                    qd.append(info.distance)
                    qobs.append(True)
        a = np.asarray(qa, np.int64)
        b = np.asarray(qb, np.int64)
        d = np.asarray(qd, float)
        obs = np.asarray(qobs, bool)
        ag = ~obs
        lo, hi = np.minimum(a[ag], b[ag]), np.maximum(a[ag], b[ag])
        i, j, dd = _min_per_key(lo, hi, d[ag], self.n)
        oi, ok, od = _min_per_key(a[obs], b[obs], d[obs], max(len(self._obstacle_vertices), 1))
        return Clearance(i, j, dd, oi, ok, od, exhaustive)


def _min_per_key(a: np.ndarray, b: np.ndarray, d: np.ndarray, base: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum of ``d`` per distinct (a, b), keys sorted."""
    if len(d) == 0:
        e = np.zeros(0, np.int64)
        return e, e.copy(), np.zeros(0)
    key = a * base + b
    order = np.lexsort((d, key))
    key, d = key[order], d[order]
    first = np.r_[True, key[1:] != key[:-1]]
    key = key[first]
    return key // base, key % base, d[first]
