"""The drawing layers of a frame, back to front, each a callable taking the frame's :class:`View`.

Background, metre grid, the predicted final formation (faint outlines over the first
``Scene.target_seconds``), faint avoidance regions, fading trails, communication links
(coloured by distance against ``R_m``), obstacles, avoidance-region outlines, sensing arrows
(drawn ``j -> i`` for "i senses j": the direction information flows), agents (rotated boxes
with a heading mark) and contact flashes. Layers that remember earlier frames (trails,
contact flashes) are small classes with ``record`` and ``reset``; the rest are functions.
Everything scales with the frame height (``View.u``, 1 at 720 px).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.video.camera import Camera, grid_step
from sim.video.colours import (
    ARROW,
    BACKGROUND,
    CONTACT,
    GRID,
    GRID_AXIS,
    OBSTACLE,
    OBSTACLE_EDGE,
    RGB,
    TRAIL_BUCKETS,
    AgentPalette,
    deviation_colours,
    link_colours,
    mix,
    mix_rows,
)
from sim.video.scene import Frame, Scene
from sim.video.shapes import Shapes
from sim.video.text import Font

if TYPE_CHECKING:
    from pygame import Surface

__all__ = [
    "CONTACT_FLASH_S",
    "CONTACT_MIN_PX",
    "DETAIL_PX",
    "Agents",
    "ContactFlashes",
    "Layer",
    "Sensing",
    "Trails",
    "View",
    "avoidance_fill",
    "avoidance_outline",
    "background",
    "drawn_boxes",
    "grid",
    "links",
    "obstacles",
    "target",
]

CONTACT_FLASH_S = 0.5  # seconds a contact stays marked
#: Least radius (px at 720p) of a contact's ring, however far the camera is zoomed out (a
#: 20 m wall in view leaves a cart a few pixels wide; its contact must still be seen).
CONTACT_MIN_PX = 10.0
#: Boxes narrower than this on screen (pixels) are drawn filled, without the details.
DETAIL_PX = 3.0


@dataclass(frozen=True, eq=False)
class View:
    """One frame as the layers see it: where to draw, the camera, the scene and the poses.

    ``frame`` has its non-finite or absurd poses replaced (``ok`` False: p nan, phi 0, not
    drawn); ``rot`` = exp(i phi); ``centres`` (n, 2) the agents' centres in pixels; ``avoid``
    the pixel outlines of the active avoidance regions, (agent, points).
    """

    pg: Any
    surf: Surface
    cam: Camera
    u: float
    scene: Scene
    shapes: Shapes
    palette: AgentPalette
    frame: Frame
    ok: np.ndarray
    rot: np.ndarray
    centres: np.ndarray
    avoid: list[tuple[int, list[list[float]]]]

    @property
    def detailed(self) -> bool:
        """Level of detail by zoom: the median box is at least :data:`DETAIL_PX` pixels across
        its short side. Below it a swarm is drawn as filled boxes only (no outlines, heading
        marks, trails, links or sensing arrows: at that density they would cover it)."""
        sc = self.scene
        if sc.n == 0:
            return True
        return bool(np.median(np.minimum(sc.lengths, sc.widths)) * self.cam.scale >= DETAIL_PX)

    @classmethod
    def of(cls, pg: Any, surf: Surface, cam: Camera, u: float, scene: Scene, shapes: Shapes,
           palette: AgentPalette, frame: Frame, ok: np.ndarray) -> View:
        """The view of ``frame`` (already sanitised, see :attr:`frame`) through ``cam``."""
        rot = np.exp(1j * frame.phi)
        avoid = [(int(i), cam.px(frame.p[i] + rot[i] * shapes.avoid[i]).tolist())
                 for i in np.flatnonzero(frame.avoid_active)]
        return cls(pg, surf, cam, u, scene, shapes, palette, frame, ok, rot,
                   cam.px(frame.p), avoid)


Layer = Callable[[View], None]


def drawn_boxes(v: View) -> np.ndarray:
    """(k, 4) pixel rectangles ``x0, y0, x1, y1`` around the part, inside the camera's view,
    of every agent's drawn box (those drawn) and every obstacle: what no panel may cover."""
    boxes = v.cam.world_to_screen(v.frame.p[v.ok, None]
                                  + v.rot[v.ok, None] * v.shapes.box[v.ok])
    both = np.concatenate([boxes.reshape(-1, 4, 2),
                           v.cam.world_to_screen(v.shapes.obstacles).reshape(-1, 4, 2)])
    x, y, w, h = v.cam.view
    lo = np.maximum(both.min(axis=1), [x, y])
    hi = np.minimum(both.max(axis=1), [x + w, y + h])
    keep = np.all(hi > lo, axis=1)  # wholly outside the view: not drawn
    return np.concatenate([lo[keep], hi[keep]], axis=1)


def target(v: View) -> None:
    """The predicted final formation (``Scene.target``): each box's outline where the
    prediction puts it, at the box's current heading, fading out over
    ``Scene.target_seconds``."""
    sc = v.scene
    age = float(v.frame.t) / sc.target_seconds if sc.target_seconds > 0 else 1.0
    if not sc.target.size or age >= 1.0 or not v.detailed:
        return
    outlines = v.cam.px(sc.target[:, None] + v.rot[:, None] * v.shapes.box).tolist()
    fade = 0.55 + 0.45 * age
    for pts, c in zip(outlines, v.palette.fill, strict=True):
        v.pg.draw.aalines(v.surf, mix(c, BACKGROUND, fade), True, pts)


def background(v: View) -> None:
    """The ground colour over the whole frame."""
    v.surf.fill(BACKGROUND)


def grid(v: View) -> None:
    """Grid lines every :func:`sim.video.camera.grid_step` metres, the axes darker."""
    line = v.pg.draw.line
    x0, y0, w, h = v.cam.view
    step = grid_step(v.cam.scale, v.u)
    z0 = v.cam.screen_to_world(np.array([x0, y0 + h], float))
    z1 = v.cam.screen_to_world(np.array([x0 + w, y0], float))
    for k in range(math.ceil(z0.real / step), math.floor(z1.real / step) + 1):
        x = round(float(v.cam.world_to_screen(k * step)[0]))
        line(v.surf, GRID_AXIS if k == 0 else GRID, (x, y0), (x, y0 + h))
    for k in range(math.ceil(z0.imag / step), math.floor(z1.imag / step) + 1):
        y = round(float(v.cam.world_to_screen(1j * k * step)[1]))
        line(v.surf, GRID_AXIS if k == 0 else GRID, (x0, y), (x0 + w, y))


def avoidance_fill(v: View) -> None:
    """The faint region d < R_a around each agent whose avoidance term is active."""
    for i, poly in v.avoid:
        v.pg.draw.polygon(v.surf, v.palette.avoid_fill[i], poly)


def avoidance_outline(v: View) -> None:
    """The outline of each active avoidance region (drawn over links and obstacles)."""
    for i, poly in v.avoid:
        v.pg.draw.aalines(v.surf, v.palette.avoid_edge[i], True, poly)


class Trails:
    """Each agent's path over the last ``scene.trail_seconds``, fading with age."""

    def __init__(self, scene: Scene) -> None:
        self.seconds = scene.trail_seconds
        self._history: deque[tuple[float, np.ndarray]] = deque()

    def record(self, t: float, p: np.ndarray) -> None:
        """Add the positions at time ``t`` (nan: not drawn) and drop the too old."""
        self._history.append((t, p.copy()))
        while self._history and self._history[0][0] < t - self.seconds:
            self._history.popleft()

    def reset(self) -> None:
        """Forget every recorded position."""
        self._history.clear()

    def __call__(self, v: View) -> None:
        if len(self._history) < 2 or v.scene.n == 0 or not v.detailed:
            return
        ts = np.array([h[0] for h in self._history])
        Pw = np.stack([h[1] for h in self._history])  # (T, n) complex, nan = not drawn
        P = v.cam.px(Pw)  # (T, n, 2)
        fin = np.isfinite(Pw)
        T = ts.size
        B = TRAIL_BUCKETS
        # bucket edges by age: oldest bucket 0 .. newest B-1, consecutive buckets share a point
        t_old = ts[-1] - self.seconds
        edges = np.searchsorted(ts, t_old + self.seconds * np.arange(1, B) / B)
        cuts = [0, *edges.tolist(), T - 1]
        w = max(1, round(1.5 * v.u))
        for b in range(B):
            a, e = cuts[b], min(cuts[b + 1] + 1, T)
            if e - a < 2:
                continue
            seg = P[a:e]
            good = fin[a:e].all(axis=0)
            for i in np.flatnonzero(good).tolist():
                self._piece(v, v.palette.trail[i][b], seg[:, i].tolist(), w)

    @staticmethod
    def _piece(v: View, colour: RGB, pts: list[list[float]], w: int) -> None:
        draw = v.pg.draw
        if w > 1:
            draw.lines(v.surf, colour, False, pts, w)
        if len(pts) == 2:
            # pygame-ce 2.5.8's open aalines of exactly 2 points gives edge pixels that vary
            # between processes; aaline's are reproducible
            draw.aaline(v.surf, colour, pts[0], pts[1])
        else:
            draw.aalines(v.surf, colour, False, pts)


def links(v: View) -> None:
    """Maintained links between centres, green -> amber -> red as d goes r_m -> R_m (grey
    when the frame has no distances)."""
    sc = v.scene
    if not sc.links.size or not v.detailed:
        return
    w = max(2, round(4 * v.u))
    if v.frame.link_d.size:
        cols = mix_rows(link_colours(v.frame.link_d, sc.r_m, sc.R_m), BACKGROUND, 0.35)
    else:
        cols = np.tile(mix(GRID_AXIS, BACKGROUND, 0.2), (sc.links.shape[0], 1))
    a = v.centres[sc.links[:, 0]].tolist()
    b = v.centres[sc.links[:, 1]].tolist()
    good = (v.ok[sc.links[:, 0]] & v.ok[sc.links[:, 1]]).tolist()
    for col, pa, pb, g in zip(cols.tolist(), a, b, good, strict=True):
        if g:
            v.pg.draw.aaline(v.surf, col, pa, pb, w)


def obstacles(v: View) -> None:
    """The obstacles, filled, with an anti-aliased edge."""
    for poly in v.cam.px(v.shapes.obstacles):
        pts = poly.tolist()
        v.pg.draw.polygon(v.surf, OBSTACLE, pts)
        v.pg.draw.aalines(v.surf, OBSTACLE_EDGE, True, pts)


class Sensing:
    """Arrows j -> i for "i senses j", from box edge to box edge; the two arrows of a
    bidirectional pair sit side by side."""

    def __init__(self, scene: Scene) -> None:
        sset = {(int(i), int(j)) for i, j in scene.sensing}
        self._bidir = np.array([(j, i) in sset for i, j in scene.sensing], bool)

    def __call__(self, v: View) -> None:
        sc = v.scene
        if not sc.sensing.size or not v.detailed:
            return
        i, j = sc.sensing[:, 0], sc.sensing[:, 1]
        p = v.frame.p
        dz = p[i] - p[j]
        L = np.abs(dz)
        ok = L > 1e-12
        e = np.where(ok, dz / np.where(ok, L, 1.0), 1.0)
        with np.errstate(divide="ignore"):
            uj, ui = e / v.rot[j], e / v.rot[i]
            tj = np.minimum(0.5 * sc.lengths[j] / np.abs(uj.real),
                            0.5 * sc.widths[j] / np.abs(uj.imag))
            ti = np.minimum(0.5 * sc.lengths[i] / np.abs(ui.real),
                            0.5 * sc.widths[i] / np.abs(ui.imag))
        gap = 3.0 * v.u / v.cam.scale  # metres between a box and an arrow end
        ok &= L - tj - ti - 2 * gap > 0  # boxes apart (else no room for an arrow)
        if not ok.any():
            return
        e, tj, ti = e[ok], tj[ok], ti[ok]
        A = v.cam.px(p[j[ok]] + (tj + gap) * e)
        B = v.cam.px(p[i[ok]] - (ti + gap) * e)
        d = B - A
        Ls = np.hypot(d[:, 0], d[:, 1])
        keep = Ls >= 1.0
        A, B, d, Ls = A[keep], B[keep], d[keep], Ls[keep]
        ud = d / Ls[:, None]
        nrm = np.stack([-ud[:, 1], ud[:, 0]], 1)
        # bidirectional pairs: each arrow shifted to its own right, so the two sit side by side
        off = (3.0 * v.u * self._bidir[ok][keep])[:, None] * nrm
        A, B = A + off, B + off
        head = np.minimum(9.0 * v.u, 0.6 * Ls)[:, None]
        S = B - 0.8 * head * ud
        base = B - head * ud
        tri = np.stack([B, base + 0.45 * head * nrm, base - 0.45 * head * nrm], 1)
        lw = max(1, round(1.4 * v.u))
        draw = v.pg.draw
        for a, s, t in zip(A.tolist(), S.tolist(), tri.tolist(), strict=True):
            draw.aaline(v.surf, ARROW, a, s, lw)
            draw.polygon(v.surf, ARROW, t)
            draw.aalines(v.surf, ARROW, True, t)


_FAILED = (20, 20, 24)  # the cross over a failed agent


class Agents:
    """Rotated boxes with a heading mark (a light triangle, or a line when small), leaders
    outlined, failed agents crossed out, each agent's number at its rear when it fits
    (scenes of up to 40), and for robots driven through a projected point, that point."""

    def __init__(self, scene: Scene, palette: AgentPalette, font: Font) -> None:
        n = scene.n
        self._leader = np.zeros(n, bool)
        self._leader[scene.leaders] = True
        self._labels = [font.render(str(i), palette.head[i]) if n <= 40 else None
                        for i in range(n)]

    def __call__(self, v: View) -> None:
        sc, p, rot = v.scene, v.frame.p, v.rot
        boxes = v.cam.px(p[:, None] + rot[:, None] * v.shapes.box).tolist()
        ok = v.ok.tolist()
        draw, pal = v.pg.draw, v.palette
        lw_lead = max(2, round(2.5 * v.u))
        failed = v.frame.failed.tolist()
        if not v.detailed:  # a swarm at this zoom: filled boxes, leaders and failures marked
            fill = _swarm_fill(v)
            for i, pts in enumerate(boxes):
                if ok[i]:
                    draw.polygon(v.surf, fill[i], pts)
                    if self._leader[i]:
                        draw.polygon(v.surf, (20, 20, 24), pts, lw_lead)
                    if failed[i]:
                        draw.line(v.surf, _FAILED, pts[0], pts[2], lw_lead)
                        draw.line(v.surf, _FAILED, pts[1], pts[3], lw_lead)
            return
        s = v.cam.scale
        m = np.minimum(sc.lengths, sc.widths)
        # heading mark: a light triangle in the front half, clear of the centre
        tip = 0.5 * sc.lengths - 0.12 * m
        base = np.maximum(tip - 0.55 * m, 0.15 * sc.lengths)
        hw = 0.28 * sc.widths
        tri_b = np.stack([tip + 0j, base + 1j * hw, base - 1j * hw], 1)
        tris = v.cam.px(p[:, None] + rot[:, None] * tri_b).tolist()
        fronts = v.cam.px(p + rot * 0.5 * sc.lengths).tolist()
        big = (m * s >= 6).tolist()
        rears = v.cam.px(p - rot * 0.25 * sc.lengths).tolist()
        cen = v.centres.tolist()
        points = v.cam.px(p + rot * sc.projection).tolist() if len(sc.projection) else None
        dot = max(2, round(2.0 * v.u))
        for i, pts in enumerate(boxes):
            if not ok[i]:
                continue
            draw.polygon(v.surf, pal.fill[i], pts)
            if self._leader[i]:
                draw.polygon(v.surf, (20, 20, 24), pts, lw_lead)
            draw.aalines(v.surf, pal.edge[i], True, pts)
            if big[i]:
                draw.polygon(v.surf, pal.head[i], tris[i])
                draw.aalines(v.surf, pal.head[i], True, tris[i])
            else:
                draw.aaline(v.surf, pal.edge[i], cen[i], fronts[i])
            if points is not None:  # the point the controller drives
                draw.circle(v.surf, (20, 20, 24), points[i], dot)
            if failed[i]:
                draw.line(v.surf, _FAILED, pts[0], pts[2], lw_lead)
                draw.line(v.surf, _FAILED, pts[1], pts[3], lw_lead)
            lab = self._labels[i]
            if lab is not None:
                tw, th = lab.get_size()
                if 0.25 * sc.lengths[i] * s > 0.5 * tw + 2 and sc.widths[i] * s > th:
                    v.surf.blit(lab, (round(rears[i][0] - tw / 2), round(rears[i][1] - th / 2)))


def _swarm_fill(v: View) -> list[RGB]:
    """The swarm view's box colours: by distance to the fitted formation where the scene and
    the frame have it, else the agents' own."""
    scale, d = v.scene.deviation_scale, v.frame.deviation
    if scale > 0 and d.size == v.scene.n:
        return [(int(r), int(g), int(b)) for r, g, b in deviation_colours(d, scale)]
    return v.palette.fill


class ContactFlashes:
    """A red ring at each new contact, widening and fading over :data:`CONTACT_FLASH_S`
    (at most 300 rings a frame; contacts within 3 px share one)."""

    def __init__(self) -> None:
        self._flashes: deque[tuple[float, np.ndarray]] = deque()

    def record(self, t: float, points: np.ndarray) -> None:
        """Add the contacts that started at ``t`` and drop the faded ones."""
        if points.size:
            self._flashes.append((t, points.copy()))
        while self._flashes and self._flashes[0][0] <= t - CONTACT_FLASH_S:
            self._flashes.popleft()

    def reset(self) -> None:
        """Forget every flash."""
        self._flashes.clear()

    def __call__(self, v: View) -> None:
        if not self._flashes:
            return
        t, u = float(v.frame.t), v.u
        drawn = 0
        for t0, pts in self._flashes:
            age = (t - t0) / CONTACT_FLASH_S
            col = mix(CONTACT, BACKGROUND, 0.75 * age)
            r = (CONTACT_MIN_PX + 9 * age) * u
            xy = np.unique(np.round(v.cam.px(pts) / 3.0), axis=0) * 3.0
            for x, y in xy[: max(0, 300 - drawn)].tolist():
                v.pg.draw.circle(v.surf, col, (x, y), r, max(1, round(2 * u)))
                if age < 0.3:
                    v.pg.draw.circle(v.surf, CONTACT, (x, y), max(3.0, 4.0 * u))
            drawn += len(xy)
