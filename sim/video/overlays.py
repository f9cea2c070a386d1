"""What is drawn over the world, in screen space: the HUD (top left), the legend (bottom
left), the scale bar (bottom right) and, when the camera follows, a minimap (top right).

Each is a layer like those of :mod:`sim.video.layers` (a callable taking the frame's
:class:`~sim.video.layers.View`). Text is composed on opaque panels, each blitted once.
"""

from __future__ import annotations

import math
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
from sim.video.text import Text

if TYPE_CHECKING:
    from pygame import Surface

__all__ = ["Hud", "Legend", "Minimap", "ScaleBar"]


def _fmt_len(x: float) -> str:
    if x >= 1:
        return f"{x:g} m"
    return f"{x * 100:g} cm"


def _pad(u: float) -> int:
    """Margin of every panel, and between the panels and the frame's edge."""
    return round(8 * u)


def _panel(pg: Any, size: tuple[int, int], edge: bool = True) -> Surface:
    surf = pg.Surface(size)
    surf.fill(PANEL)
    if edge:
        pg.draw.rect(surf, PANEL_EDGE, surf.get_rect(), 1)
    return surf


class Hud:
    """The scene's name, the time and the frame's ``hud`` lines, top left.

    The panel only grows (no jitter as the numbers change width); :meth:`reset` shrinks it.
    """

    def __init__(self, text: Text) -> None:
        self._text = text
        self._w = 0

    def reset(self) -> None:
        """Let the panel shrink again (a new run)."""
        self._w = 0

    def __call__(self, v: View) -> None:
        txt, pad = self._text, _pad(v.u)
        lines = [txt.line(v.scene.name, TEXT, txt.title),
                 txt.line(f"t = {v.frame.t:.2f} s", TEXT)]
        for k, val in v.frame.hud.items():
            lines.append(txt.line(f"{k}: {val}", TEXT))
        if v.frame.alert is not None:
            lines.append(txt.line(v.frame.alert, ALERT))
        hw = self._w = max(self._w, max(s.get_width() for s in lines) + 2 * pad)
        hh = sum(s.get_height() for s in lines) + 2 * pad
        panel = _panel(v.pg, (hw, hh))
        y = pad
        for s in lines:
            panel.blit(s, (pad, y))
            y += s.get_height()
        v.surf.blit(panel, (pad, pad))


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
    """What each mark means, bottom left, drawn once per scene and level of detail.

    ``show[detailed]`` is False when that level of detail's legend would cover much of a
    small frame (thumbnails) or when it was not asked for.
    """

    def __init__(self, pg: Any, scene: Scene, colour: RGB, text: Text, u: float,
                 size: tuple[int, int], show: bool = True) -> None:
        self.surfaces = {detailed: self._make(pg, scene, colour, text, u, detailed)
                         for detailed in (True, False)}
        W, H = size
        self.show = {k: show and s.get_height() <= 0.45 * H and s.get_width() <= 0.4 * W
                     for k, s in self.surfaces.items()}

    @staticmethod
    def _make(pg: Any, sc: Scene, c0: RGB, text: Text, u: float, detailed: bool) -> Surface:
        f = text.small
        lh = f.get_linesize() + round(3 * u)
        sw = round(30 * u)  # swatch width
        items = _legend_items(sc, detailed)
        pad = _pad(u)
        tw = max(f.size(s)[0] for _, s in items)
        leg = _panel(pg, (pad * 3 + sw + tw, pad * 2 + lh * len(items) - round(3 * u)))
        for k, (kind, label) in enumerate(items):
            y = pad + k * lh
            _swatch(pg, leg, kind, (pad, pad + sw), y + lh // 2 - round(2 * u), c0, u)
            leg.blit(f.render(label, TEXT), (pad + sw + pad, y))
        return leg

    def __call__(self, v: View) -> None:
        if self.show[v.detailed]:
            surface = self.surfaces[v.detailed]
            pad = _pad(v.u)
            v.surf.blit(surface, (pad, v.cam.size[1] - pad - surface.get_height()))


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
    """A bar one grid step long, labelled, bottom right."""

    def __init__(self, text: Text) -> None:
        self._text = text

    def __call__(self, v: View) -> None:
        pg, u = v.pg, v.u
        W, H = v.cam.size
        pad = _pad(u)
        step = grid_step(v.cam.scale, u)
        px = step * v.cam.scale
        x1, y1 = W - 2 * pad, H - 2 * pad
        x0 = x1 - px
        lbl = self._text.line(f"{_fmt_len(step)}  (grid)", TEXT, self._text.small)
        bw = max(px, lbl.get_width()) + 2 * pad
        bh = lbl.get_height() + round(14 * u) + pad
        panel = _panel(pg, (round(bw), round(bh)), edge=False)
        px0, py0 = x1 + pad - bw, y1 + pad - bh
        panel.blit(lbl, (round(x1 - lbl.get_width() - px0),
                         round(y1 - round(7 * u) - lbl.get_height() - py0)))
        v.surf.blit(panel, (px0, py0))
        lw = max(2, round(3 * u))
        pg.draw.line(v.surf, TEXT, (x0, y1), (x1, y1), lw)
        for x in (x0, x1):
            pg.draw.line(v.surf, TEXT, (x, y1 - round(5 * u)), (x, y1 + lw // 2),
                         max(1, lw - 1))


class Minimap:
    """The whole bounds box with the obstacles, the view's outline and a dot per agent, top
    right; only while the camera follows the formation (made on first use)."""

    def __init__(self, scene: Scene, shapes: Shapes) -> None:
        self._bounds = scene.bounds
        self._obstacles = shapes.obstacles
        self._made: tuple[Surface, Callable[[np.ndarray], np.ndarray]] | None = None

    def _make(self, pg: Any, size: tuple[int, int]) -> tuple[
            Surface, Callable[[np.ndarray], np.ndarray]]:
        W, H = size
        b = self._bounds
        mw = round(0.2 * W)
        mh = max(20, round(mw * (b[3] - b[1]) / (b[2] - b[0])))
        if mh > 0.3 * H:
            mh = round(0.3 * H)
            mw = max(20, round(mh * (b[2] - b[0]) / (b[3] - b[1])))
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
        W, H = v.cam.size
        if self._made is None:
            self._made = self._make(pg, (W, H))
        mini, to_mini = self._made
        pad = _pad(v.u)
        ox, oy = W - pad - mini.get_width(), pad
        surf.blit(mini, (ox, oy))
        corners = v.cam.screen_to_world(np.array([[0, 0], [W, 0], [W, H], [0, H]], float))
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
