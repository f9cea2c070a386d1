"""What is drawn beside the world, in screen space: a column at the left of the frame (the
:class:`Layout`) holds the HUD (top), the minimap when the camera follows (under it), the
legend and the scale bar (bottom). The world is drawn only right of the column
(:attr:`sim.video.camera.Camera.view`), so no panel ever covers an agent or an obstacle,
however the fleet moves: the column is outside the world, not over a part of it that happens
to be empty.

Each panel is a layer like those of :mod:`sim.video.layers` (a callable taking the frame's
:class:`~sim.video.layers.View`) that asks the layout for its place. Text is composed on
opaque panels, each blitted once.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.video.camera import grid_step
from sim.video.colours import (
    ALERT,
    ARROW,
    BACKGROUND,
    CONTACT,
    DEVIATION_DECADES,
    LINK_LOST,
    LINK_NEAR,
    LINK_OK,
    OBSTACLE,
    OBSTACLE_EDGE,
    PANEL,
    PANEL_EDGE,
    RGB,
    TEXT,
    TEXT_DIM,
    TRAIL_BUCKETS,
    deviation_colours,
    mix,
    trail_colour,
)
from sim.video.layers import View
from sim.video.scene import Scene
from sim.video.shapes import Shapes
from sim.video.text import Font, Text

if TYPE_CHECKING:
    from pygame import Surface

__all__ = ["HUD_SAMPLE", "Hud", "Layout", "Legend", "Minimap", "ScaleBar", "column_width"]

#: A typical HUD line: the column is at least this wide in the regular font (longer lines
#: wrap onto the next).
HUD_SAMPLE = "formation error: 1.23e-45"


def _fmt_len(x: float) -> str:
    if x >= 1:
        return f"{x:g} m"
    return f"{x * 100:g} cm"


def _pad(u: float) -> int:
    """Margin of every panel, and between the panels and the frame's edge."""
    return round(8 * u)


def column_width(text: Text, u: float, width: int, legend: int = 0) -> int:
    """Width (px) of the panel column of a frame ``width`` px wide whose legend (0: none)
    is ``legend`` px wide: room for the legend or :data:`HUD_SAMPLE`, at most 40 % of the
    frame."""
    inner = max(legend, text.regular.size(HUD_SAMPLE)[0] + 2 * _pad(u))
    return min(inner + 2 * _pad(u), round(0.4 * width))


class Layout:
    """The panel column ``(0, 0, width, H)`` at the left of a frame of ``size``; the world is
    drawn in the rest, :attr:`world`. As a layer it paints the column; the panels after it
    then ask for their place, stacked from the top (:meth:`top`) or from the bottom
    (:meth:`bottom`): a panel that would overlap one already placed is left out of that frame
    (the HUD is placed first and always drawn). ``placed`` maps each panel drawn in the frame
    to its rectangle ``(x0, y0, x1, y1)``.
    """

    def __init__(self, size: tuple[int, int], width: int, u: float) -> None:
        W, H = size
        self.width = width
        self.world = (width, 0, W - width, H)
        self._h = H
        self._pad = _pad(u)
        self._top = self._bottom = 0
        self.placed: dict[str, tuple[int, int, int, int]] = {}

    def __call__(self, v: View) -> None:
        self.placed = {}
        self._top, self._bottom = self._pad, self._h - self._pad
        r = v.pg.Rect(0, 0, self.width, self._h)
        v.surf.fill(PANEL, r)
        v.pg.draw.line(v.surf, PANEL_EDGE, (self.width - 1, 0), (self.width - 1, self._h - 1))

    @property
    def inner(self) -> int:
        """Width of a panel in the column."""
        return self.width - 2 * self._pad

    def _take(self, key: str, y: int, size: tuple[int, int]) -> tuple[int, int] | None:
        r = (self._pad, y, self._pad + size[0], y + size[1])
        if r[1] < self._top or r[3] > self._bottom:
            return None
        self.placed[key] = r
        return r[0], r[1]

    def top(self, key: str, size: tuple[int, int], force: bool = False) -> tuple[int, int] | None:
        """Place panel ``key`` under the panels at the top; None when it does not fit above
        the bottom ones (``force``: placed anyway, cut at the frame's edge)."""
        at = self._take(key, self._top, size)
        if at is None and force:
            self.placed[key] = (self._pad, self._top, self._pad + size[0], self._top + size[1])
            at = (self._pad, self._top)
        if at is not None:
            self._top += size[1] + self._pad
        return at

    def bottom(self, key: str, size: tuple[int, int]) -> tuple[int, int] | None:
        """Place panel ``key`` over the panels at the bottom; None when it does not fit under
        the top ones."""
        at = self._take(key, self._bottom - size[1], size)
        if at is not None:
            self._bottom -= size[1] + self._pad
        return at


def _wrap(font: Font, line: str, width: int) -> list[str]:
    """``line`` in pieces at most ``width`` px wide where it can be (a word wider than that
    stays whole): a "key: value" line breaks after its key first, the rest after spaces and
    underscores; continued pieces are indented."""
    if font.size(line)[0] <= width:
        return [line]
    key, sep, value = line.partition(": ")
    if sep and font.size(key + ":")[0] <= width:
        return [key + ":", *_wrap(font, "  " + value, width)]
    out: list[str] = []
    cur = line[: len(line) - len(line.lstrip())]  # a continued piece keeps its indent
    for w in re.findall(r"[^ _]+[ _]*", line):
        if cur.strip() and font.size((cur + w).rstrip())[0] > width:
            out.append(cur.rstrip())
            cur = "  " + w
        else:
            cur += w
    out.append(cur.rstrip())
    return out


def _panel(pg: Any, size: tuple[int, int], edge: bool = True) -> Surface:
    surf = pg.Surface(size)
    surf.fill(PANEL)
    if edge:
        pg.draw.rect(surf, PANEL_EDGE, surf.get_rect(), 1)
    return surf


class Hud:
    """The scene's name, the time and the frame's ``hud`` lines, at the top of the column,
    as wide as it (no jitter as the numbers change width); a line too long for it wraps."""

    def __init__(self, text: Text, layout: Layout) -> None:
        self._text = text
        self._layout = layout

    def __call__(self, v: View) -> None:
        txt, pad = self._text, _pad(v.u)
        hw = self._layout.inner
        room = hw - 2 * pad
        lines = [txt.line(s, TEXT, txt.title) for s in _wrap(txt.title, v.scene.name, room)]
        rows = [f"t = {v.frame.t:.2f} s", *(f"{k}: {val}" for k, val in v.frame.hud.items())]
        for row in rows:
            lines += [txt.line(s, TEXT) for s in _wrap(txt.regular, row, room)]
        if v.frame.alert is not None:
            lines += [txt.line(s, ALERT) for s in _wrap(txt.regular, v.frame.alert, room)]
        hh = sum(s.get_height() for s in lines) + 2 * pad
        at = self._layout.top("hud", (hw, hh), force=True)
        assert at is not None  # forced: the HUD is always drawn
        panel = _panel(v.pg, (hw, hh))
        y = pad
        for s in lines:
            panel.blit(s, (pad, y))
            y += s.get_height()
        v.surf.blit(panel, at)


def _legend_items(sc: Scene, detailed: bool = True) -> list[tuple[str, str]]:
    """(swatch kind, label) of each legend line: only what the scene has, and only what is
    drawn at that level of detail (:attr:`sim.video.layers.View.detailed`: a swarm at low
    zoom has no heading marks, trails, links or sensing arrows)."""
    if detailed:
        items: list[tuple[str, str]] = [("agent", "agent (box, heading mark)")]
    elif sc.deviation_scale > 0:
        hi = sc.deviation_scale
        items = [("deviation", f"agent: off the fitted formation by "
                  f"{_fmt_len(hi / 10**DEVIATION_DECADES)} to {_fmt_len(hi)} (log)")]
    else:
        items = [("box", "agent (box)")]
    if sc.leaders.size:
        items.append(("leader", "leader"))
    if detailed and len(sc.projection):
        items.append(("point", "driven point (ahead of the centre)"))
    if detailed:
        items.append(("trail", f"trail (last {sc.trail_seconds:g} s)"))
    if detailed and sc.sensing.size:
        items.append(("arrow", "sensing: i senses j, arrow j -> i"))
    if detailed and sc.links.size:
        items += [("link_ok", f"link d <= r_m = {sc.r_m:g} m"),
                  ("link_near", "link r_m < d < R_m (amber -> red)"),
                  ("link_lost", f"link d >= R_m = {sc.R_m:g} m (lost)")]
    items.append(("avoid", f"avoidance active: d < R_a = {sc.R_a:g} m"))
    if sc.obstacles_c.size:
        items.append(("obstacle", "obstacle"))
    items.append(("contact", "contact reported by pymunk"))
    return items


def _arrow(pg: Any, surf: Surface, a: tuple[float, float], b: tuple[float, float],
           colour: RGB, u: float) -> None:
    """Anti-aliased arrow a -> b (pixel coordinates), head at b."""
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    L = math.hypot(dx, dy)
    if L < 1.0:
        return
    head = min(9.0 * u, 0.6 * L)
    ux, uy = dx / L, dy / L
    bw = 0.45 * head
    sx, sy = bx - ux * head * 0.8, by - uy * head * 0.8
    pg.draw.aaline(surf, colour, (ax, ay), (sx, sy), max(1, round(1.4 * u)))
    tri = [(bx, by), (bx - ux * head - uy * bw, by - uy * head + ux * bw),
           (bx - ux * head + uy * bw, by - uy * head - ux * bw)]
    pg.draw.polygon(surf, colour, tri)
    pg.draw.aalines(surf, colour, True, tri)


class Legend:
    """What each mark means, at the bottom of the column over the scale bar, drawn once per
    scene and level of detail.

    ``show[detailed]`` is False when that level of detail's legend would take much of a
    small frame (thumbnails) or when it was not asked for; :attr:`width` is the widest
    legend shown (0: none), for :func:`column_width`. It is left out of a frame whose HUD
    and minimap leave it no room.
    """

    layout: Layout | None = None  # set by the renderer once the column is sized

    def __init__(self, pg: Any, scene: Scene, colour: RGB, text: Text, u: float,
                 size: tuple[int, int], show: bool = True) -> None:
        # every level's labels wrap to the detailed legend's widest (one column width)
        room = max(text.small.size(s)[0] for _, s in _legend_items(scene, True))
        self.surfaces = {detailed: self._make(pg, scene, colour, text, u, detailed, room)
                         for detailed in (True, False)}
        W, H = size
        self.show = {k: show and s.get_height() <= 0.45 * H and s.get_width() <= 0.36 * W
                     for k, s in self.surfaces.items()}
        self.width = max((s.get_width() for k, s in self.surfaces.items() if self.show[k]),
                         default=0)

    @staticmethod
    def _make(pg: Any, sc: Scene, c0: RGB, text: Text, u: float, detailed: bool,
              room: int) -> Surface:
        f = text.small
        lh = f.get_linesize() + round(3 * u)
        sw = round(30 * u)  # swatch width
        items = [(kind, _wrap(f, label, room)) for kind, label in _legend_items(sc, detailed)]
        pad = _pad(u)
        tw = max(f.size(s)[0] for _, lines in items for s in lines)
        rows = sum(len(lines) for _, lines in items)
        leg = _panel(pg, (pad * 3 + sw + tw, pad * 2 + lh * rows - round(3 * u)))
        y = pad
        for kind, lines in items:
            _swatch(pg, leg, kind, (pad, pad + sw), y + lh // 2 - round(2 * u), c0, u)
            for line in lines:
                leg.blit(f.render(line, TEXT), (pad + sw + pad, y))
                y += lh
        return leg

    def __call__(self, v: View) -> None:
        if self.show[v.detailed] and self.layout is not None:
            surface = self.surfaces[v.detailed]
            at = self.layout.bottom("legend", surface.get_size())
            if at is not None:
                v.surf.blit(surface, at)


def _swatch(pg: Any, leg: Surface, kind: str, xs: tuple[int, int], cy: int, c0: RGB,
            u: float) -> None:
    """The mark of one legend line, between x0 and x1 around height cy; ``c0`` the colour
    of agent 0."""
    x0, x1 = xs
    sw = x1 - x0
    lw = max(1, round(2 * u))  # the standard line width
    if kind in ("agent", "box", "leader"):
        r = pg.Rect(x0 + round(4 * u), cy - round(5 * u), sw - round(8 * u), round(11 * u))
        pg.draw.rect(leg, c0, r)
        if kind != "box":  # the swarm view's boxes are filled, without edge or heading mark
            pg.draw.rect(leg, (20, 20, 20) if kind == "leader" else mix(c0, (0, 0, 0), 0.45),
                         r, max(1, lw if kind == "leader" else 1))
        if kind == "agent":
            tip = (r.right - round(2 * u), cy)
            pg.draw.polygon(leg, mix(c0, (255, 255, 255), 0.8),
                            [tip, (tip[0] - r.height * 0.7, cy - r.height * 0.35),
                             (tip[0] - r.height * 0.7, cy + r.height * 0.35)])
    elif kind == "point":  # as Agents draws it: a dark dot on the box
        r = pg.Rect(x0 + round(4 * u), cy - round(5 * u), sw - round(8 * u), round(11 * u))
        pg.draw.rect(leg, c0, r)
        pg.draw.circle(leg, (20, 20, 24), (r.centerx + round(4 * u), cy), max(2, round(2 * u)))
    elif kind == "deviation":  # the colour scale, light (near) to dark (far)
        steps = np.logspace(-DEVIATION_DECADES, 0.0, sw)
        for x, c in enumerate(deviation_colours(steps, 1.0)):
            pg.draw.line(leg, tuple(int(k) for k in c), (x0 + x, cy - round(5 * u)),
                         (x0 + x, cy + round(5 * u)))
    elif kind == "trail":
        B = TRAIL_BUCKETS
        for b in range(B):
            pg.draw.line(leg, trail_colour(c0, b), (x0 + b * sw / B, cy),
                         (x0 + (b + 1) * sw / B, cy), lw)
    elif kind == "arrow":
        _arrow(pg, leg, (x0, cy), (x1, cy), ARROW, u)
    elif kind.startswith("link"):
        col = {"link_ok": LINK_OK, "link_lost": LINK_LOST}.get(kind, LINK_NEAR)
        pg.draw.line(leg, mix(col, BACKGROUND, 0.25), (x0, cy), (x1, cy), lw * 2)
    elif kind == "avoid":
        r = pg.Rect(x0, cy - round(6 * u), sw, round(13 * u))
        pg.draw.rect(leg, mix(BACKGROUND, c0, 0.12), r, 0, round(5 * u))
        pg.draw.rect(leg, mix(BACKGROUND, c0, 0.45), r, 1, round(5 * u))
    elif kind == "obstacle":
        r = pg.Rect(x0 + round(3 * u), cy - round(6 * u), sw - round(6 * u), round(12 * u))
        pg.draw.rect(leg, OBSTACLE, r)
        pg.draw.rect(leg, OBSTACLE_EDGE, r, 1)
    elif kind == "contact":
        pg.draw.circle(leg, CONTACT, ((x0 + x1) // 2, cy), round(6 * u), max(1, lw))
        pg.draw.circle(leg, CONTACT, ((x0 + x1) // 2, cy), max(1, round(2 * u)))


class ScaleBar:
    """A bar one grid step long, labelled, at the bottom of the column."""

    def __init__(self, text: Text, layout: Layout) -> None:
        self._text = text
        self._layout = layout

    def __call__(self, v: View) -> None:
        pg, u = v.pg, v.u
        pad = _pad(u)
        step = grid_step(v.cam.scale, u)
        px = step * v.cam.scale
        lbl = self._text.line(f"{_fmt_len(step)}  (grid)", TEXT, self._text.small)
        bw = self._layout.inner
        bh = lbl.get_height() + round(14 * u) + pad
        at = self._layout.bottom("scale", (bw, bh))
        if at is None:
            return
        px0, py0 = at
        x1, y1 = px0 + bw - pad, py0 + bh - pad  # the bar's right end
        x0 = x1 - px
        panel = _panel(pg, (bw, bh), edge=False)
        panel.blit(lbl, (round(x1 - lbl.get_width() - px0),
                         round(y1 - round(7 * u) - lbl.get_height() - py0)))
        v.surf.blit(panel, (px0, py0))
        lw = max(2, round(3 * u))
        pg.draw.line(v.surf, TEXT, (x0, y1), (x1, y1), lw)
        for x in (x0, x1):
            pg.draw.line(v.surf, TEXT, (x, y1 - round(5 * u)), (x, y1 + lw // 2),
                         max(1, lw - 1))


class Minimap:
    """The whole bounds box with the obstacles, the view's outline and a dot per agent, in
    the column under the HUD; only while the camera follows the formation (made on first
    use, as wide as the column and at most 30 % of the frame's height)."""

    def __init__(self, scene: Scene, shapes: Shapes, layout: Layout) -> None:
        self._bounds = scene.bounds
        self._obstacles = shapes.obstacles
        self._layout = layout
        self._made: tuple[Surface, Callable[[np.ndarray], np.ndarray]] | None = None

    def _make(self, pg: Any, H: int) -> tuple[Surface, Callable[[np.ndarray], np.ndarray]]:
        b = self._bounds
        mw = self._layout.inner
        mh = max(20, round(mw * (b[3] - b[1]) / (b[2] - b[0])))
        if mh > 0.3 * H:
            mh = round(0.3 * H)
        s = min((mw - 8) / (b[2] - b[0]), (mh - 8) / (b[3] - b[1]))
        off = complex(mw / 2, mh / 2)
        mid = complex((b[0] + b[2]) / 2, (b[1] + b[3]) / 2)

        def to_mini(z: np.ndarray) -> np.ndarray:
            z = np.asarray(z, complex)
            q = off + s * (z - mid).conjugate()
            return np.stack([q.real, q.imag], -1)

        surf = _panel(pg, (mw, mh))
        for poly in self._obstacles:
            pg.draw.polygon(surf, OBSTACLE, to_mini(poly).tolist())
        return surf, to_mini

    def __call__(self, v: View) -> None:
        if v.cam.mode != "follow":
            return
        pg, surf = v.pg, v.surf
        if self._made is None:
            self._made = self._make(pg, v.cam.size[1])
        mini, to_mini = self._made
        at = self._layout.top("minimap", mini.get_size())
        if at is None:
            return
        ox, oy = at
        surf.blit(mini, (ox, oy))
        x, y, w, h = v.cam.view
        corners = v.cam.screen_to_world(np.array([[x, y], [x + w, y], [x + w, y + h],
                                                  [x, y + h]], float))
        o = np.array([ox, oy], float)
        view = to_mini(corners) + o
        clip = surf.get_clip()
        surf.set_clip(pg.Rect(ox, oy, mini.get_width(), mini.get_height()))
        pg.draw.lines(surf, TEXT_DIM, True, view.tolist(), 1)
        for (x, y), c, g in zip((to_mini(v.frame.p) + o).tolist(), v.palette.fill,
                                v.ok.tolist(), strict=True):
            if g:
                pg.draw.circle(surf, c, (x, y), max(1.5, 2 * v.u))
        surf.set_clip(clip)
