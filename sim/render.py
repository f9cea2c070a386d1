"""Headless pygame-ce rendering of a run, and a streamed, atomic MP4 writer (issue 4).

``import sim.render`` is cheap: pygame is imported (after setting the SDL dummy drivers)
only when a :class:`Renderer` is constructed, and imageio-ffmpeg only when a
:class:`VideoWriter` gets its first frame.

Drawing, back to front: background, metre grid, faint avoidance regions, fading trails,
communication links (coloured by distance against ``R_m``), obstacles, avoidance-region
outlines, sensing arrows (drawn ``j -> i`` for "i senses j": the direction information
flows), agents (rotated boxes with a heading mark), contact flashes, then the HUD, the
legend, the scale bar and, when the camera follows, a minimap of the whole scene.
Everything scales with the frame height (reference 720 px).
"""

from __future__ import annotations

import math
import os
import queue
import threading
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from sim.io import atomic_path

__all__ = [
    "BACKGROUND",
    "Frame",
    "Renderer",
    "Scene",
    "VideoWriter",
    "agent_colours",
    "link_colour",
    "rounded_box",
]

# ---------------------------------------------------------------------------------------------
# palette

BACKGROUND = (250, 250, 247)
GRID = (228, 228, 222)
GRID_AXIS = (200, 200, 192)
TEXT = (28, 30, 36)
TEXT_DIM = (95, 98, 108)
OBSTACLE = (118, 121, 132)
OBSTACLE_EDGE = (70, 72, 80)
ARROW = (52, 56, 70)
CONTACT = (225, 20, 30)
LINK_OK = (44, 160, 70)
LINK_NEAR = (245, 160, 0)
LINK_LOST = (215, 35, 40)
# Opaque (white at 87 % over the background): per-pixel alpha blits onto the 24-bit frame
# take SDL's slow path, so text is composed on 32-bit panels and each panel blitted once.
PANEL = (254, 254, 254)
PANEL_EDGE = (200, 200, 195)
# Frames are drawn on 24-bit surfaces whose bytes are in the frame's channel order, so a
# surface's buffer is the numpy frame: no conversion blit (1-1.8 ms at 720p; tobytes ~7 ms).
_ORDER_MASKS = {"rgb": (0xFF, 0xFF00, 0xFF0000, 0), "bgr": (0xFF0000, 0xFF00, 0xFF, 0)}

# tab10 without grey, then golden-angle hues
_TAB = np.array([
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
    (140, 86, 75), (227, 119, 194), (188, 189, 34), (23, 190, 207),
], dtype=np.uint8)

CONTACT_FLASH_S = 0.5
_FAR = 30000.0  # pixels: drawing coordinates are clipped to [-_FAR, _FAR]
_WORLD_MAX = 1e9  # metres: agents farther out (or non-finite) are not drawn


def agent_colours(n: int) -> np.ndarray:
    """(n, 3) uint8 distinct colours: tab10 (no grey) first, then golden-angle hues."""
    out = np.empty((n, 3), np.uint8)
    k = min(n, len(_TAB))
    out[:k] = _TAB[:k]
    for i in range(k, n):
        h = (i * 0.618033988749895) % 1.0
        s, v = 0.65 + 0.2 * ((i * 7) % 3) / 2, 0.85 - 0.15 * ((i * 5) % 2)
        out[i] = _hsv(h, s, v)
    return out


def _hsv(h: float, s: float, v: float) -> tuple[int, int, int]:
    i = int(h * 6) % 6
    f = h * 6 - int(h * 6)
    p, q, t = v * (1 - s), v * (1 - f * s), v * (1 - (1 - f) * s)
    r, g, b = [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i]
    return round(r * 255), round(g * 255), round(b * 255)


def _mix(a, b, t: float) -> tuple[int, int, int]:
    """Colour ``a`` moved a fraction ``t`` of the way to ``b``."""
    return (round(a[0] + (b[0] - a[0]) * t), round(a[1] + (b[1] - a[1]) * t),
            round(a[2] + (b[2] - a[2]) * t))


def link_colour(d: float, r_m: float, R_m: float) -> tuple[int, int, int]:
    """Green for d <= r_m, through amber to red at R_m; red beyond (the link is lost)."""
    if not np.isfinite(d) or d >= R_m:
        return LINK_LOST
    if d <= r_m or R_m <= r_m:
        return LINK_OK
    x = (d - r_m) / (R_m - r_m)
    return _mix(LINK_OK, LINK_NEAR, 2 * x) if x < 0.5 else _mix(LINK_NEAR, LINK_LOST, 2 * x - 1)


def _trail_colour(c, b: int, buckets: int) -> tuple[int, int, int]:
    """Trail colour of age bucket b (0 = oldest): fades from the agent colour to the ground."""
    return _mix(c, BACKGROUND, 0.05 + 0.8 * (buckets - 1 - b) / max(buckets - 1, 1))


def link_colours(d: np.ndarray, r_m: float, R_m: float) -> np.ndarray:
    """Vectorised :func:`link_colour`: (k,) distances -> (k, 3) float RGB."""
    d = np.asarray(d, float)
    x = np.clip((d - r_m) / (R_m - r_m), 0.0, 1.0) if R_m > r_m else np.zeros_like(d)
    ok, near, lost = (np.array(c, float) for c in (LINK_OK, LINK_NEAR, LINK_LOST))
    lo = ok + (near - ok) * np.clip(2 * x, 0, 1)[:, None]
    hi = near + (lost - near) * np.clip(2 * x - 1, 0, 1)[:, None]
    out = np.where((x < 0.5)[:, None], lo, hi)
    out[~np.isfinite(d) | (d >= R_m)] = lost
    return out


def _mix_arr(a: np.ndarray, b, t: float) -> np.ndarray:
    """Row-wise :func:`_mix` for (k, 3) colours; returns int (k, 3)."""
    return np.rint(a + (np.asarray(b, float) - a) * t).astype(int)


def rounded_box(length: float, w: float, r: float, per_corner: int = 6) -> np.ndarray:
    """Body-frame outline (complex, CCW) of the box (length, w) grown by a disc of radius r.

    This is the boundary of {q : d(q, box) <= r}, the avoidance region for r = R_a.
    """
    h = length / 2
    corners = [(h, w / 2, 0.0), (-h, w / 2, 0.5 * np.pi),
               (-h, -w / 2, np.pi), (h, -w / 2, 1.5 * np.pi)]
    a = np.linspace(0.0, 0.5 * np.pi, per_corner)
    return np.concatenate([complex(x, y) + r * np.exp(1j * (a0 + a)) for x, y, a0 in corners])


def _box_body(length, w) -> np.ndarray:
    """(..., 4) complex CCW body-frame vertices of boxes (length, w)."""
    ln, w = np.asarray(length, float)[..., None], np.asarray(w, float)[..., None]
    return np.array([0.5, -0.5, -0.5, 0.5]) * ln + 1j * (np.array([0.5, 0.5, -0.5, -0.5]) * w)


# ---------------------------------------------------------------------------------------------
# data passed by the run loop


def _arr(x, dtype, shape_tail=(), name="array") -> np.ndarray:
    a = np.asarray([] if x is None else x, dtype=dtype)
    if a.size == 0:
        a = a.reshape((0, *shape_tail))
    if a.shape[1:] != shape_tail:
        raise ValueError(f"{name}: expected shape (k, {', '.join(map(str, shape_tail))}), "
                         f"got {a.shape}")
    return a


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything about a run that is known before it starts (see docs/design.md).

    ``sensing`` rows (i, j) mean "i senses j" and are drawn as arrows j -> i; ``links`` are
    the maintained (communication) pairs, coloured by their distance against r_m, R_m.
    ``bounds`` (xmin, ymin, xmax, ymax) is the world box the run is expected to cover.
    ``camera``: "fit" shows ``bounds``; "follow" centres on the agents' centroid with the
    formation's bounding disc at ~60 % of the frame's shorter side (zoom held while it is
    within 48-75 %); "auto" follows when the formation's diameter on the first frame is
    under 25 % of the bounds' geometric-mean side (bounds >= 4x the formation), and fits
    otherwise (a fixed view also costs about half the encoder time and bits). ``leaders`` (optional)
    get a dark outline.
    """

    name: str
    lengths: np.ndarray
    widths: np.ndarray
    colours: np.ndarray
    obstacles_c: np.ndarray
    obstacles_phi: np.ndarray
    obstacles_l: np.ndarray
    obstacles_w: np.ndarray
    sensing: np.ndarray
    links: np.ndarray
    r_a: float
    R_a: float
    r_m: float
    R_m: float
    bounds: tuple[float, float, float, float]
    camera: str = "auto"
    trail_seconds: float = 3.0
    leaders: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    def __post_init__(self):
        s = object.__setattr__
        s(self, "lengths", np.asarray(self.lengths, float).reshape(-1))
        s(self, "widths", np.asarray(self.widths, float).reshape(-1))
        n = self.lengths.size
        if self.widths.size != n:
            raise ValueError(f"Scene: {n} lengths but {self.widths.size} widths")
        s(self, "colours", _arr(self.colours, np.uint8, (3,), "Scene.colours"))
        if self.colours.shape[0] != n:
            raise ValueError(f"Scene.colours: {self.colours.shape[0]} colours for {n} agents")
        s(self, "obstacles_c", np.asarray(self.obstacles_c, complex).reshape(-1))
        m = self.obstacles_c.size
        for k in ("obstacles_phi", "obstacles_l", "obstacles_w"):
            v = np.asarray(getattr(self, k), float).reshape(-1)
            if v.size != m:
                raise ValueError(f"Scene.{k}: {v.size} values for {m} obstacles")
            s(self, k, v)
        for k in ("sensing", "links"):
            e = _arr(getattr(self, k), np.int64, (2,), f"Scene.{k}")
            if e.size and (e.min() < 0 or e.max() >= n):
                raise ValueError(f"Scene.{k}: agent index out of range 0..{n - 1}")
            s(self, k, e)
        s(self, "leaders", np.asarray(self.leaders, np.int64).reshape(-1))
        if self.leaders.size and (self.leaders.min() < 0 or self.leaders.max() >= n):
            raise ValueError(f"Scene.leaders: agent index out of range 0..{n - 1}")
        b = tuple(float(v) for v in self.bounds)
        if len(b) != 4 or not (b[2] > b[0] and b[3] > b[1]) or not all(map(math.isfinite, b)):
            raise ValueError(f"Scene.bounds must be (xmin, ymin, xmax, ymax), got {self.bounds}")
        s(self, "bounds", b)
        if self.camera not in ("auto", "fit", "follow"):
            raise ValueError(f"Scene.camera must be 'auto', 'fit' or 'follow', "
                             f"got {self.camera!r}")

    @property
    def n(self) -> int:
        return self.lengths.size


@dataclass(frozen=True, eq=False)
class Frame:
    """The state at one video time."""

    t: float
    p: np.ndarray
    phi: np.ndarray
    link_d: np.ndarray = None  # type: ignore[assignment]
    avoid_active: np.ndarray = None  # type: ignore[assignment]
    contacts: np.ndarray = None  # type: ignore[assignment]
    hud: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self):
        s = object.__setattr__
        s(self, "p", np.asarray(self.p, complex).reshape(-1))
        s(self, "phi", np.asarray(self.phi, float).reshape(-1))
        n = self.p.size
        s(self, "link_d", np.asarray([] if self.link_d is None else self.link_d,
                                     float).reshape(-1))
        aa = np.zeros(n, bool) if self.avoid_active is None else np.asarray(self.avoid_active)
        s(self, "avoid_active", aa.astype(bool).reshape(-1))
        s(self, "contacts", np.asarray([] if self.contacts is None else self.contacts,
                                       complex).reshape(-1))
        if self.phi.size != n or self.avoid_active.size != n:
            raise ValueError(f"Frame: p has {n} agents, phi {self.phi.size}, "
                             f"avoid_active {self.avoid_active.size}")
        if self.hud is None:
            s(self, "hud", {})


# ---------------------------------------------------------------------------------------------
# pygame, lazily

_PG: Any = None


def _pygame():
    """Import and initialise pygame-ce headless (dummy video and audio drivers)."""
    global _PG
    if _PG is None:
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        import pygame
        import pygame.freetype

        pygame.freetype.init()  # only fonts: no display, no mixer (no audio device needed)
        _PG = pygame
    return _PG


class _Font:
    """pygame.freetype with the bundled font, rendering whole lines of constant height.

    freetype hints small sizes far better than pygame.font (readable down to 640x480).
    """

    def __init__(self, pg, size: float):
        self._pg = pg
        self._f = pg.freetype.Font(None, size)
        self._f.origin = True
        self._f.kerning = False
        self._asc = self._f.get_sized_ascender()
        self._h = self._asc - self._f.get_sized_descender() + 1

    def size(self, text: str) -> tuple[int, int]:
        r = self._f.get_rect(text)
        return max(1, r.x + r.width + 1), self._h

    def get_linesize(self) -> int:
        return self._h

    def render(self, text: str, antialias: bool, colour):
        surf = self._pg.Surface(self.size(text), self._pg.SRCALPHA)
        self._f.render_to(surf, (0, self._asc), text, colour)
        return surf


def _nice_step(raw: float) -> float:
    """Smallest 1, 2, 5 x 10^k that is >= raw."""
    k = math.floor(math.log10(raw))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10.0**k >= raw * (1 - 1e-9):
            return m * 10.0**k
    return 10.0 ** (k + 1)


def _fmt_len(x: float) -> str:
    if x >= 1:
        return f"{x:g} m"
    return f"{x * 100:g} cm"


class Renderer:
    """Draws :class:`Frame` s of one :class:`Scene` into (h, w, 3) uint8 arrays.

    Keeps its own state between frames: fading trails, contact flashes and (camera
    "follow") a smoothed camera. Frames must come in time order; a time going backwards
    resets that state.
    """

    def __init__(self, scene: Scene, size: tuple[int, int] = (1280, 720), *,
                 legend: bool = True):
        pg = _pygame()
        self._pg = pg
        self.scene = scene
        self.size = (int(size[0]), int(size[1]))
        W, H = self.size
        if W < 64 or H < 48:
            raise ValueError(f"Renderer: frame size {W}x{H} is too small (min 64x48)")
        self.background = BACKGROUND
        self._frame_surfaces: dict[str, Any] = {}  # per channel order, made when first asked
        self.u = H / 720.0  # scale of fonts and line widths
        u = self.u
        self.lw = max(1, round(2 * u))  # standard line width
        self._font = _Font(pg, max(11.0, 15.0 * u))
        self._font_small = _Font(pg, max(10.0, 12.5 * u))
        self._font_title = _Font(pg, max(13.0, 19.0 * u))
        self._text_cache: dict[tuple, Any] = {}

        n = scene.n
        self._box_body = _box_body(scene.lengths, scene.widths)  # (n, 4)
        self._avoid_body = [rounded_box(lv, wv, scene.R_a) for lv, wv in
                            zip(scene.lengths, scene.widths, strict=True)]
        self._obst = (scene.obstacles_c[:, None]
                      + np.exp(1j * scene.obstacles_phi)[:, None]
                      * _box_body(scene.obstacles_l, scene.obstacles_w))
        cols = [tuple(int(v) for v in c) for c in scene.colours]
        self._col = cols
        self._col_edge = [_mix(c, (0, 0, 0), 0.45) for c in cols]
        self._col_head = [_mix(c, (255, 255, 255), 0.8) for c in cols]
        self._col_avoid_fill = [_mix(BACKGROUND, c, 0.10) for c in cols]
        self._col_avoid_edge = [_mix(BACKGROUND, c, 0.45) for c in cols]
        self._n_trail_buckets = 4
        self._col_trail = [[_trail_colour(c, b, self._n_trail_buckets)
                            for b in range(self._n_trail_buckets)] for c in cols]
        self._leader = np.zeros(n, bool)
        self._leader[scene.leaders] = True
        # bidirectional sensing pairs get their two arrows side by side
        sset = {(int(i), int(j)) for i, j in scene.sensing}
        self._sense_bidir = np.array([(j, i) in sset for i, j in scene.sensing], bool)

        self._history: deque[tuple[float, np.ndarray]] = deque()
        self._contacts: deque[tuple[float, np.ndarray]] = deque()
        self._last_t: float | None = None
        self._fit_c = complex(0.5 * (scene.bounds[0] + scene.bounds[2]),
                              0.5 * (scene.bounds[1] + scene.bounds[3]))
        self._fit_s = self._fit_scale(scene.bounds)
        self._cam_c, self._cam_s = self._fit_c, self._fit_s
        self.mode: str | None = None if scene.camera == "auto" else scene.camera
        self._legend = self._make_legend()
        # the legend is left out where it would cover much of a small frame (thumbnails)
        lw_, lh_ = self._legend.get_size()
        self.show_legend = legend and lh_ <= 0.45 * H and lw_ <= 0.4 * W
        self._labels = [self._font_small.render(str(i), True, self._col_head[i])
                        if n <= 40 else None for i in range(n)]
        self._minimap = None
        self._hud_w = 0
        self._zooming = False
        self._cam_smooth = self._cam_c
        self._closed = False

    # --- camera ---------------------------------------------------------------------------

    def _fit_scale(self, b) -> float:
        W, H = self.size
        margin = 0.05
        return min(W * (1 - 2 * margin) / (b[2] - b[0]), H * (1 - 2 * margin) / (b[3] - b[1]))

    def _formation_radius(self, p: np.ndarray) -> tuple[complex, float]:
        rb = 0.5 * np.hypot(self.scene.lengths, self.scene.widths)
        ok = np.isfinite(p)
        p, rb_all, rb = p[ok], rb, rb[ok]
        if not p.size:  # nothing to follow: keep the camera where it is
            return self._cam_smooth, 0.3 * min(self.size) / self._cam_s
        c = complex(p.mean())
        r = float(np.max(np.abs(p - c) + rb))
        r = max(r, 3.0 * float(rb_all.max()), 1e-6)
        return c, r

    def _update_camera(self, frame: Frame, dt: float | None):
        if self.mode is None:  # "auto": decided once, on the first frame
            _, r = self._formation_radius(frame.p)
            b = self.scene.bounds
            # size-independent: formation diameter against the bounds' geometric-mean side
            frac = 2 * r / math.sqrt((b[2] - b[0]) * (b[3] - b[1]))
            self.mode = "follow" if frac < 0.25 else "fit"
        if self.mode == "fit":
            self._cam_c, self._cam_s = self._fit_c, self._fit_s
            return
        c, r = self._formation_radius(frame.p)
        # the formation's bounding disc fills ~60 % of the shorter side (rotation-invariant)
        s = 0.6 * min(self.size) / (2 * r)
        if dt is None:
            self._cam_smooth, self._cam_s = c, s
            self._zooming = False
        else:
            self._follow_step(c, s, dt)
        # (panning in whole pixels was tried: the agents then jitter against the smooth
        # pan and the H.264 stream grew by 20 %)
        self._cam_c = self._cam_smooth

    def _follow_step(self, c: complex, s: float, dt: float):
        k = 1.0 - math.exp(-max(dt, 0.0) / 0.6)
        self._cam_smooth += k * (c - self._cam_smooth)
        # Zoom with hysteresis: hold the scale while the formation fills 48-75 % of the
        # shorter side, then zoom smoothly to 60 % (a held zoom: less "breathing", and
        # about 8 % fewer H.264 bits than a continuous zoom on the hexagon scenario).
        lr = math.log(s / self._cam_s)
        if self._zooming or abs(lr) > math.log(1.25):
            self._zooming = abs(lr) > 0.02
            self._cam_s *= math.exp(k * lr)

    def world_to_screen(self, z) -> np.ndarray:
        """Complex world point(s) -> (..., 2) float pixel coordinates (x right, y down)."""
        z = np.asarray(z, complex)
        W, H = self.size
        out = np.empty((*z.shape, 2))
        out[..., 0] = 0.5 * W + self._cam_s * (z.real - self._cam_c.real)
        out[..., 1] = 0.5 * H - self._cam_s * (z.imag - self._cam_c.imag)
        return out

    def screen_to_world(self, xy) -> np.ndarray:
        """(..., 2) pixel coordinates -> complex world points (inverse of world_to_screen)."""
        xy = np.asarray(xy, float)
        W, H = self.size
        return (self._cam_c.real + (xy[..., 0] - 0.5 * W) / self._cam_s
                + 1j * (self._cam_c.imag - (xy[..., 1] - 0.5 * H) / self._cam_s))

    def _px(self, z) -> np.ndarray:
        """world_to_screen for drawing: clipped to +-30000 px, non-finite -> far off-screen
        (pygame wants finite, moderately sized coordinates)."""
        xy = self.world_to_screen(z)
        np.clip(xy, -_FAR, _FAR, out=xy)  # +-inf are clipped too
        if np.isnan(xy).any():
            xy[np.isnan(xy)] = -_FAR
        return xy

    @property
    def pixels_per_metre(self) -> float:
        return self._cam_s

    @property
    def grid_step(self) -> float:
        """Grid spacing in metres: the smallest 1-2-5 step at least ~44 px (at 720p) wide."""
        return _nice_step(max(44 * self.u, 18) / self._cam_s)

    # --- text -----------------------------------------------------------------------------

    def _text(self, s: str, colour=TEXT, font=None):
        font = font or self._font
        key = (s, colour, id(font))
        surf = self._text_cache.get(key)
        if surf is None:
            if len(self._text_cache) > 512:
                self._text_cache.clear()
            surf = font.render(s, True, colour)
            self._text_cache[key] = surf
        return surf

    # --- static overlays --------------------------------------------------------------------

    def _make_legend(self):
        pg, sc, u = self._pg, self.scene, self.u
        f = self._font_small
        lh = f.get_linesize() + round(3 * u)
        sw = round(30 * u)  # swatch width
        items: list[tuple[str, str]] = [("agent", "agent (box, heading mark)")]
        if sc.leaders.size:
            items.append(("leader", "leader"))
        items.append(("trail", f"trail (last {sc.trail_seconds:g} s)"))
        if sc.sensing.size:
            items.append(("arrow", "sensing: i senses j, arrow j -> i"))
        if sc.links.size:
            items += [("link_ok", f"link d <= r_m = {sc.r_m:g} m"),
                      ("link_near", "link r_m < d < R_m (amber -> red)"),
                      ("link_lost", f"link d >= R_m = {sc.R_m:g} m (lost)")]
        items.append(("avoid", f"avoidance active: d < R_a = {sc.R_a:g} m"))
        if sc.obstacles_c.size:
            items.append(("obstacle", "obstacle"))
        items.append(("contact", "contact reported by pymunk"))
        pad = round(8 * u)
        tw = max(f.size(s)[0] for _, s in items)
        wpx, hpx = pad * 3 + sw + tw, pad * 2 + lh * len(items) - round(3 * u)
        leg = pg.Surface((wpx, hpx))
        leg.fill(PANEL)
        pg.draw.rect(leg, PANEL_EDGE, leg.get_rect(), 1)
        c0 = self._col[0] if self._col else (31, 119, 180)
        for k, (kind, label) in enumerate(items):
            y = pad + k * lh
            cy = y + lh // 2 - round(2 * u)
            x0, x1 = pad, pad + sw
            if kind in ("agent", "leader"):
                r = pg.Rect(x0 + round(4 * u), cy - round(5 * u), sw - round(8 * u),
                            round(11 * u))
                pg.draw.rect(leg, c0, r)
                pg.draw.rect(leg, (20, 20, 20) if kind == "leader" else _mix(c0, (0, 0, 0),
                                                                              0.45), r,
                             max(1, self.lw if kind == "leader" else 1))
                if kind == "agent":
                    tip = (r.right - round(2 * u), cy)
                    pg.draw.polygon(leg, _mix(c0, (255, 255, 255), 0.8),
                                    [tip, (tip[0] - r.height * 0.7, cy - r.height * 0.35),
                                     (tip[0] - r.height * 0.7, cy + r.height * 0.35)])
            elif kind == "trail":
                for b in range(4):
                    pg.draw.line(leg, _trail_colour(c0, b, 4),
                                 (x0 + b * sw / 4, cy), (x0 + (b + 1) * sw / 4, cy), self.lw)
            elif kind == "arrow":
                self._arrow(leg, (x0, cy), (x1, cy), ARROW)
            elif kind.startswith("link"):
                col = {"link_ok": LINK_OK, "link_lost": LINK_LOST}.get(kind, LINK_NEAR)
                pg.draw.line(leg, _mix(col, BACKGROUND, 0.25), (x0, cy), (x1, cy),
                             self.lw * 2)
            elif kind == "avoid":
                r = pg.Rect(x0, cy - round(6 * u), sw, round(13 * u))
                pg.draw.rect(leg, _mix(BACKGROUND, c0, 0.12), r, 0, round(5 * u))
                pg.draw.rect(leg, _mix(BACKGROUND, c0, 0.45), r, 1, round(5 * u))
            elif kind == "obstacle":
                r = pg.Rect(x0 + round(3 * u), cy - round(6 * u), sw - round(6 * u),
                            round(12 * u))
                pg.draw.rect(leg, OBSTACLE, r)
                pg.draw.rect(leg, OBSTACLE_EDGE, r, 1)
            elif kind == "contact":
                pg.draw.circle(leg, CONTACT, ((x0 + x1) // 2, cy), round(6 * u),
                               max(1, self.lw))
                pg.draw.circle(leg, CONTACT, ((x0 + x1) // 2, cy), max(1, round(2 * u)))
            leg.blit(f.render(label, True, TEXT), (x1 + pad, y))
        return leg

    def _make_minimap(self):
        pg, sc = self._pg, self.scene
        W, H = self.size
        b = sc.bounds
        mw = round(0.2 * W)
        mh = max(20, round(mw * (b[3] - b[1]) / (b[2] - b[0])))
        if mh > 0.3 * H:
            mh = round(0.3 * H)
            mw = max(20, round(mh * (b[2] - b[0]) / (b[3] - b[1])))
        s = min((mw - 8) / (b[2] - b[0]), (mh - 8) / (b[3] - b[1]))
        off = complex(mw / 2, mh / 2)
        mid = complex((b[0] + b[2]) / 2, (b[1] + b[3]) / 2)

        def to_mini(z):
            z = np.asarray(z, complex)
            q = off + s * (z - mid).conjugate()
            return np.stack([q.real, q.imag], -1)

        surf = pg.Surface((mw, mh))
        surf.fill(PANEL)
        pg.draw.rect(surf, PANEL_EDGE, surf.get_rect(), 1)
        for poly in self._obst:
            pg.draw.polygon(surf, OBSTACLE, to_mini(poly).tolist())
        self._minimap = (surf, to_mini)

    # --- primitives -------------------------------------------------------------------------

    def _arrow(self, surf, a, b, colour, head=None):
        """Anti-aliased arrow a -> b (pixel coordinates), head at b."""
        pg = self._pg
        ax, ay = a
        bx, by = b
        dx, dy = bx - ax, by - ay
        L = math.hypot(dx, dy)
        if L < 1.0:
            return
        head = head or 9.0 * self.u
        head = min(head, 0.6 * L)
        ux, uy = dx / L, dy / L
        bw = 0.45 * head
        sx, sy = bx - ux * head * 0.8, by - uy * head * 0.8
        pg.draw.aaline(surf, colour, (ax, ay), (sx, sy), max(1, round(1.4 * self.u)))
        tri = [(bx, by), (bx - ux * head - uy * bw, by - uy * head + ux * bw),
               (bx - ux * head + uy * bw, by - uy * head - ux * bw)]
        pg.draw.polygon(surf, colour, tri)
        pg.draw.aalines(surf, colour, True, tri)

    # --- the frame --------------------------------------------------------------------------

    def draw(self, frame: Frame, order: str = "rgb") -> np.ndarray:
        """Draw one frame; returns a new (h, w, 3) uint8 C-contiguous array.

        ``order`` "rgb" (default) or "bgr": the channel order of the array. The video uses
        "bgr": ffmpeg converts BGR to yuv420p in about 2/3 of the time it takes from RGB.
        """
        if self._closed:
            raise RuntimeError("Renderer.draw after close()")
        if order not in _ORDER_MASKS:
            raise ValueError(f"Renderer.draw: order must be 'rgb' or 'bgr', got {order!r}")
        pg, sc = self._pg, self.scene
        surf = self._frame_surfaces.get(order)
        if surf is None:
            surf = self._frame_surfaces[order] = pg.Surface(self.size, 0, 24,
                                                            _ORDER_MASKS[order])
        n = sc.n
        if frame.p.size != n:
            raise ValueError(f"Frame has {frame.p.size} agents, the scene has {n}")
        if frame.link_d.size not in (0, sc.links.shape[0]):
            raise ValueError(f"Frame.link_d has {frame.link_d.size} values for "
                             f"{sc.links.shape[0]} links")
        t = float(frame.t)
        if self._last_t is not None and t < self._last_t:
            self.reset()
        dt = None if self._last_t is None else t - self._last_t
        self._last_t = t
        # a diverging run may hand over non-finite or absurd poses: those agents are not
        # drawn (the rest is), and the camera ignores them
        ok = np.isfinite(frame.p) & np.isfinite(frame.phi) & (np.abs(frame.p) < _WORLD_MAX)
        self._ok = ok
        if not ok.all():
            frame = replace(frame, p=np.where(ok, frame.p, np.nan),
                            phi=np.where(ok, frame.phi, 0.0),
                            avoid_active=frame.avoid_active & ok)
        if frame.contacts.size and not np.isfinite(frame.contacts).all():
            frame = replace(frame, contacts=frame.contacts[np.isfinite(frame.contacts)])
        self._update_camera(frame, dt)

        # state: trails and contact flashes
        self._history.append((t, frame.p.copy()))
        while self._history and self._history[0][0] < t - sc.trail_seconds:
            self._history.popleft()
        if frame.contacts.size:
            self._contacts.append((t, frame.contacts.copy()))
        while self._contacts and self._contacts[0][0] <= t - CONTACT_FLASH_S:
            self._contacts.popleft()

        rot = np.exp(1j * frame.phi)
        boxes_w = frame.p[:, None] + rot[:, None] * self._box_body  # (n, 4)
        boxes = self._px(boxes_w)
        centres = self._px(frame.p)

        surf.fill(BACKGROUND)
        self._draw_grid(surf)
        act = np.flatnonzero(frame.avoid_active)
        avoid_polys = [self._px(frame.p[i] + rot[i] * self._avoid_body[i]).tolist()
                       for i in act]
        for i, poly in zip(act, avoid_polys, strict=True):
            pg.draw.polygon(surf, self._col_avoid_fill[i], poly)
        self._draw_trails(surf)
        self._draw_links(surf, frame, centres)
        for poly in self._px(self._obst):
            pts = poly.tolist()
            pg.draw.polygon(surf, OBSTACLE, pts)
            pg.draw.aalines(surf, OBSTACLE_EDGE, True, pts)
        for i, poly in zip(act, avoid_polys, strict=True):
            pg.draw.aalines(surf, self._col_avoid_edge[i], True, poly)
        self._draw_sensing(surf, frame, rot, centres)
        self._draw_agents(surf, frame, rot, boxes, centres)
        self._draw_contacts(surf, t)
        self._draw_overlays(surf, frame)

        W, H = self.size
        buf = np.frombuffer(surf.get_buffer(), np.uint8)
        pitch = surf.get_pitch()
        return np.array(buf.reshape(H, pitch)[:, : 3 * W].reshape(H, W, 3))

    def _draw_grid(self, surf):
        pg = self._pg
        W, H = self.size
        step = self.grid_step
        z0 = self.screen_to_world(np.array([0.0, H]))
        z1 = self.screen_to_world(np.array([W, 0.0]))
        s, c = self._cam_s, self._cam_c
        line = pg.draw.line
        for k in range(math.ceil(z0.real / step), math.floor(z1.real / step) + 1):
            x = round(0.5 * W + s * (k * step - c.real))
            line(surf, GRID_AXIS if k == 0 else GRID, (x, 0), (x, H))
        for k in range(math.ceil(z0.imag / step), math.floor(z1.imag / step) + 1):
            y = round(0.5 * H - s * (k * step - c.imag))
            line(surf, GRID_AXIS if k == 0 else GRID, (0, y), (W, y))

    def _draw_trails(self, surf):
        if len(self._history) < 2 or self.scene.n == 0:
            return
        pg = self._pg
        ts = np.array([h[0] for h in self._history])
        Pw = np.stack([h[1] for h in self._history])  # (T, n) complex, nan = not drawn
        P = self._px(Pw)  # (T, n, 2)
        fin = np.isfinite(Pw)
        T = ts.size
        B = self._n_trail_buckets
        # bucket edges by age: oldest bucket 0 .. newest B-1, consecutive buckets share a point
        t_old = ts[-1] - self.scene.trail_seconds
        edges = np.searchsorted(ts, t_old + self.scene.trail_seconds * np.arange(1, B) / B)
        cuts = [0, *edges.tolist(), T - 1]
        w = max(1, round(1.5 * self.u))
        for b in range(B):
            a, e = cuts[b], min(cuts[b + 1] + 1, T)
            if e - a < 2:
                continue
            seg = P[a:e]
            good = fin[a:e].all(axis=0)
            for i in np.flatnonzero(good).tolist():
                pts = seg[:, i].tolist()
                if w > 1:
                    pg.draw.lines(surf, self._col_trail[i][b], False, pts, w)
                if len(pts) == 2:
                    # pygame-ce 2.5.8's open aalines of exactly 2 points gives edge pixels
                    # that vary between processes; aaline's are reproducible
                    pg.draw.aaline(surf, self._col_trail[i][b], pts[0], pts[1])
                else:
                    pg.draw.aalines(surf, self._col_trail[i][b], False, pts)

    def _draw_links(self, surf, frame: Frame, centres):
        sc = self.scene
        if not sc.links.size:
            return
        pg = self._pg
        w = max(2, round(4 * self.u))
        if frame.link_d.size:
            cols = _mix_arr(link_colours(frame.link_d, sc.r_m, sc.R_m), BACKGROUND, 0.35)
        else:
            cols = np.tile(_mix(GRID_AXIS, BACKGROUND, 0.2), (sc.links.shape[0], 1))
        a = centres[sc.links[:, 0]].tolist()
        b = centres[sc.links[:, 1]].tolist()
        good = (self._ok[sc.links[:, 0]] & self._ok[sc.links[:, 1]]).tolist()
        for col, pa, pb, g in zip(cols.tolist(), a, b, good, strict=True):
            if g:
                pg.draw.aaline(surf, col, pa, pb, w)

    def _draw_sensing(self, surf, frame: Frame, rot, centres):
        sc = self.scene
        if not sc.sensing.size:
            return
        pg = self._pg
        i, j = sc.sensing[:, 0], sc.sensing[:, 1]
        dz = frame.p[i] - frame.p[j]
        L = np.abs(dz)
        ok = L > 1e-12
        e = np.where(ok, dz / np.where(ok, L, 1.0), 1.0)
        with np.errstate(divide="ignore"):
            uj, ui = e / rot[j], e / rot[i]
            tj = np.minimum(0.5 * sc.lengths[j] / np.abs(uj.real),
                            0.5 * sc.widths[j] / np.abs(uj.imag))
            ti = np.minimum(0.5 * sc.lengths[i] / np.abs(ui.real),
                            0.5 * sc.widths[i] / np.abs(ui.imag))
        gap = 3.0 * self.u / self._cam_s  # metres between a box and an arrow end
        ok &= L - tj - ti - 2 * gap > 0  # boxes apart (else no room for an arrow)
        if not ok.any():
            return
        e, tj, ti = e[ok], tj[ok], ti[ok]
        A = self._px(frame.p[j[ok]] + (tj + gap) * e)
        B = self._px(frame.p[i[ok]] - (ti + gap) * e)
        d = B - A
        Ls = np.hypot(d[:, 0], d[:, 1])
        keep = Ls >= 1.0
        A, B, d, Ls = A[keep], B[keep], d[keep], Ls[keep]
        ud = d / Ls[:, None]
        nrm = np.stack([-ud[:, 1], ud[:, 0]], 1)
        # bidirectional pairs: each arrow shifted to its own right, so the two sit side by side
        off = (3.0 * self.u * self._sense_bidir[ok][keep])[:, None] * nrm
        A, B = A + off, B + off
        head = np.minimum(9.0 * self.u, 0.6 * Ls)[:, None]
        S = B - 0.8 * head * ud
        base = B - head * ud
        tri = np.stack([B, base + 0.45 * head * nrm, base - 0.45 * head * nrm], 1)
        lw = max(1, round(1.4 * self.u))
        for a, s, t in zip(A.tolist(), S.tolist(), tri.tolist(), strict=True):
            pg.draw.aaline(surf, ARROW, a, s, lw)
            pg.draw.polygon(surf, ARROW, t)
            pg.draw.aalines(surf, ARROW, True, t)

    def _draw_agents(self, surf, frame: Frame, rot, boxes, centres):
        pg, sc = self._pg, self.scene
        s = self._cam_s
        lw_lead = max(2, round(2.5 * self.u))
        m = np.minimum(sc.lengths, sc.widths)
        # heading mark: a light triangle in the front half, clear of the centre
        tip = 0.5 * sc.lengths - 0.12 * m
        base = np.maximum(tip - 0.55 * m, 0.15 * sc.lengths)
        hw = 0.28 * sc.widths
        tri_b = np.stack([tip + 0j, base + 1j * hw, base - 1j * hw], 1)
        tris = self._px(frame.p[:, None] + rot[:, None] * tri_b).tolist()
        fronts = self._px(frame.p + rot * 0.5 * sc.lengths).tolist()
        big = (m * s >= 6).tolist()
        rears = self._px(frame.p - rot * 0.25 * sc.lengths).tolist()
        cen = centres.tolist()
        ok = self._ok.tolist()
        for i, pts in enumerate(boxes.tolist()):
            if not ok[i]:
                continue
            pg.draw.polygon(surf, self._col[i], pts)
            if self._leader[i]:
                pg.draw.polygon(surf, (20, 20, 24), pts, lw_lead)
            pg.draw.aalines(surf, self._col_edge[i], True, pts)
            if big[i]:
                pg.draw.polygon(surf, self._col_head[i], tris[i])
                pg.draw.aalines(surf, self._col_head[i], True, tris[i])
            else:
                pg.draw.aaline(surf, self._col_edge[i], cen[i], fronts[i])
            lab = self._labels[i]
            if lab is not None:
                tw, th = lab.get_size()
                if 0.25 * sc.lengths[i] * s > 0.5 * tw + 2 and sc.widths[i] * s > th:
                    surf.blit(lab, (round(rears[i][0] - tw / 2), round(rears[i][1] - th / 2)))

    def _draw_contacts(self, surf, t: float):
        if not self._contacts:
            return
        pg, u = self._pg, self.u
        drawn = 0
        for t0, pts in self._contacts:
            age = (t - t0) / CONTACT_FLASH_S
            col = _mix(CONTACT, BACKGROUND, 0.75 * age)
            r = (5 + 9 * age) * u
            xy = np.unique(np.round(self._px(pts) / 3.0), axis=0) * 3.0
            for x, y in xy[: max(0, 300 - drawn)].tolist():
                pg.draw.circle(surf, col, (x, y), r, max(1, round(2 * u)))
                if age < 0.3:
                    pg.draw.circle(surf, CONTACT, (x, y), max(2.0, 2.5 * u))
            drawn += len(xy)

    def _draw_overlays(self, surf, frame: Frame):
        pg, u = self._pg, self.u
        W, H = self.size
        pad = round(8 * u)
        # HUD, top-left
        lines = [(self._text(self.scene.name, TEXT, self._font_title))]
        lines.append(self._text(f"t = {frame.t:.2f} s", TEXT))
        for k, v in frame.hud.items():
            lines.append(self._text(f"{k}: {v}", TEXT))
        # the panel only grows (no jitter as the numbers change width)
        hw = self._hud_w = max(self._hud_w, max(s.get_width() for s in lines) + 2 * pad)
        hh = sum(s.get_height() for s in lines) + 2 * pad
        panel = pg.Surface((hw, hh))
        panel.fill(PANEL)
        pg.draw.rect(panel, PANEL_EDGE, panel.get_rect(), 1)
        y = pad
        for s in lines:
            panel.blit(s, (pad, y))
            y += s.get_height()
        surf.blit(panel, (pad, pad))
        # legend, bottom-left
        if self.show_legend:
            surf.blit(self._legend, (pad, H - pad - self._legend.get_height()))
        # scale bar, bottom-right
        step = self.grid_step
        px = step * self._cam_s
        x1, y1 = W - 2 * pad, H - 2 * pad
        x0 = x1 - px
        lbl = self._text(f"{_fmt_len(step)}  (grid)", TEXT, self._font_small)
        bw = max(px, lbl.get_width()) + 2 * pad
        bh = lbl.get_height() + round(14 * u) + pad
        panel = pg.Surface((round(bw), round(bh)))
        panel.fill(PANEL)
        px0, py0 = x1 + pad - bw, y1 + pad - bh
        panel.blit(lbl, (round(x1 - lbl.get_width() - px0),
                         round(y1 - round(7 * u) - lbl.get_height() - py0)))
        surf.blit(panel, (px0, py0))
        lw = max(2, round(3 * u))
        pg.draw.line(surf, TEXT, (x0, y1), (x1, y1), lw)
        for x in (x0, x1):
            pg.draw.line(surf, TEXT, (x, y1 - round(5 * u)), (x, y1 + lw // 2), max(1, lw - 1))
        # minimap, top-right (camera following the formation only)
        if self.mode == "follow":
            if self._minimap is None:
                self._make_minimap()
            mini, to_mini = self._minimap
            ox, oy = W - pad - mini.get_width(), pad
            surf.blit(mini, (ox, oy))
            corners = self.screen_to_world(np.array([[0, 0], [W, 0], [W, H], [0, H]], float))
            o = np.array([ox, oy], float)
            view = to_mini(corners) + o
            clip = surf.get_clip()
            surf.set_clip(pg.Rect(ox, oy, mini.get_width(), mini.get_height()))
            pg.draw.lines(surf, TEXT_DIM, True, view.tolist(), 1)
            for (x, y), c, g in zip((to_mini(frame.p) + o).tolist(), self._col,
                                    self._ok.tolist(), strict=True):
                if g:
                    pg.draw.circle(surf, c, (x, y), max(1.5, 2 * u))
            surf.set_clip(clip)

    def reset(self):
        """Forget trails, contact flashes, the camera state and the HUD width (a new run)."""
        self._history.clear()
        self._contacts.clear()
        self._last_t = None
        self._hud_w = 0
        if self.scene.camera == "auto":
            self.mode = None

    def close(self):
        self._closed = True
        self._history.clear()
        self._contacts.clear()
        self._text_cache.clear()
        self._frame_surfaces.clear()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


# ---------------------------------------------------------------------------------------------
# video


_SENTINEL = object()


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


class _FFmpegPipe:
    """imageio-ffmpeg's raw-frame pipe into an ffmpeg process (started at the first frame,
    as imageio's own writer does), with the input pixel format ours to choose."""

    def __init__(self, path: Path, size: tuple[int, int], fps: int, pix_fmt_in: str,
                 quality: float, params: list[str]):
        self._kw = dict(path=str(path), size=size, fps=fps, pix_fmt_in=pix_fmt_in,
                        pix_fmt_out="yuv420p", codec="libx264", quality=quality,
                        macro_block_size=16, ffmpeg_log_level="error", output_params=params)
        self._gen = None

    def append_data(self, frame: np.ndarray) -> None:
        if self._gen is None:
            import imageio_ffmpeg

            self._gen = imageio_ffmpeg.write_frames(**self._kw)
            self._gen.send(None)  # starts ffmpeg
        self._gen.send(frame)  # a C-contiguous array is written as is (GIL released)

    def close(self) -> None:
        g, self._gen = self._gen, None
        if g is not None:
            g.close()  # closes ffmpeg's stdin and waits for it to finish the file


class VideoWriter:
    """Streamed H.264 MP4 writer (libx264, yuv420p), atomic: nothing under ``path`` unless
    the ``with`` block completes.

    Frames are encoded by a background thread fed through a bounded queue (constant memory;
    drawing overlaps encoding; frame order is kept). An error in the encoder is re-raised in
    the caller at the next :meth:`append` or at exit; an exception in the ``with`` block
    (KeyboardInterrupt included) deletes the temporary file and propagates.

    ``channels`` is the order of the frames' three channels, "rgb" or "bgr" (what
    ``Renderer.draw(frame, order="bgr")`` returns: ffmpeg's BGR -> yuv420p conversion is
    the cheaper one). ``quality`` 1..10 is imageio's: CRF = int((1 - quality / 10) 51).

    ``x264_params`` (``-x264-params``, on top of ``preset``; "" for the bare preset): the
    default suits these mostly flat, slowly moving pictures. Against bare veryfast at the
    same CRF it takes about 1/3 less encoder CPU and gives 5-10 % smaller files: weighted
    P-frame prediction (for fades) finds nothing here and costs time, ``subme=1`` (faster
    sub-pixel refinement) costs ~4 % in size, which up to 5 B-frames with a 5-frame
    lookahead (the background is static, so long B-runs are cheap) more than win back.

    ``encoder_threads`` (x264's): by default one core fewer than the process may use,
    at least 1, leaving a core to the simulation that produces the frames (on 2 cores a
    single-threaded x264 makes a 6-agent run with video about 15 % faster than x264's own
    choice of 3 threads, for the same file).
    """

    def __init__(self, path, fps: int = 30, size: tuple[int, int] = (1280, 720), *,
                 quality: float = 7, preset: str = "veryfast",
                 x264_params: str = "subme=1:weightp=0:bframes=5:rc-lookahead=5",
                 threaded: bool = True, queue_frames: int = 6,
                 encoder_threads: int | None = None, channels: str = "rgb"):
        w, h = (int(size[0]), int(size[1]))
        if w <= 0 or h <= 0 or w % 16 or h % 16:
            sug = f"{max(16, round(w / 16) * 16)}x{max(16, round(h / 16) * 16)}"
            raise ValueError(f"video size {size[0]}x{size[1]} is not a multiple of 16 in "
                             f"both width and height (H.264 macro blocks); use e.g. {sug}, "
                             f"1280x720 or 640x480")
        if not (fps > 0 and float(fps) == int(fps)):
            raise ValueError(f"video fps must be a positive integer, got {fps!r}")
        if channels not in _ORDER_MASKS:
            raise ValueError(f"VideoWriter: channels must be 'rgb' or 'bgr', got {channels!r}")
        self.path = Path(path)
        self.channels = channels
        self.fps = int(fps)
        self.size = (w, h)
        self.quality = quality
        self.preset = preset
        self.x264_params = x264_params
        self.threaded = threaded
        self.encoder_threads = encoder_threads
        self.frames = 0
        self._qsize = max(1, int(queue_frames))
        self._ctx = None
        self._tmp: Path | None = None
        self._writer = None
        self._queue: queue.Queue | None = None
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        self._abort = False

    # --- lifecycle --------------------------------------------------------------------------

    def open(self) -> VideoWriter:
        if self._ctx is not None:
            raise RuntimeError("VideoWriter is already open")
        params = ["-preset", self.preset, "-movflags", "+faststart"]
        if self.x264_params:
            params += ["-x264-params", self.x264_params]
        threads = self.encoder_threads or max(1, _cpu_count() - 1)
        params += ["-threads", str(int(threads))]
        self._ctx = atomic_path(self.path)
        self._tmp = self._ctx.__enter__()
        self._writer = _FFmpegPipe(self._tmp, self.size, self.fps, self.channels + "24",
                                   self.quality, params)
        if self.threaded:
            self._queue = queue.Queue(self._qsize)
            self._thread = threading.Thread(target=self._work, name="rectform-video",
                                            daemon=True)
            self._thread.start()
        return self

    def __enter__(self) -> VideoWriter:
        return self.open()

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None:
            self.close()
        else:
            self.abort(exc)
        return False

    def _work(self):
        q = self._queue
        assert q is not None and self._writer is not None
        while True:
            item = q.get()
            if item is _SENTINEL or self._abort:
                return
            try:
                self._writer.append_data(item)
            except BaseException as e:  # handed to the caller
                self._error = e
                return

    def _raise_pending(self):
        if self._error is not None:
            err, self._error = self._error, None
            raise RuntimeError(f"video encoder failed writing {self.path}: {err}") from err

    def append(self, frame: np.ndarray) -> None:
        """Queue one (h, w, 3) uint8 frame (``size`` = (w, h))."""
        if self._writer is None:
            raise RuntimeError("VideoWriter.append outside its `with` block (or after close)")
        w, h = self.size
        if (not isinstance(frame, np.ndarray) or frame.dtype != np.uint8
                or frame.shape != (h, w, 3)):
            shape = getattr(frame, "shape", None)
            dtype = getattr(frame, "dtype", type(frame).__name__)
            raise ValueError(f"video frame must be a ({h}, {w}, 3) uint8 array for a "
                             f"{w}x{h} video, got shape {shape} dtype {dtype}")
        self._raise_pending()
        if self._thread is None:
            self._writer.append_data(frame)
        else:
            frame = np.ascontiguousarray(frame)
            while True:
                try:
                    self._queue.put(frame, timeout=0.2)  # type: ignore[union-attr]
                    break
                except queue.Full:
                    if not self._thread.is_alive():
                        self._raise_pending()
                        raise RuntimeError(
                            f"video encoder thread for {self.path} stopped") from None
        self.frames += 1

    def _stop_thread(self, drain: bool):
        if self._thread is None:
            return
        q = self._queue
        assert q is not None
        if not drain:
            self._abort = True
            try:
                while True:
                    q.get_nowait()
            except queue.Empty:
                pass
        while self._thread.is_alive():
            try:
                q.put(_SENTINEL, timeout=0.2)
                break
            except queue.Full:
                continue
        self._thread.join()
        self._thread = None

    def close(self) -> None:
        """Finish encoding and move the file to its final name (raises on encoder errors)."""
        if self._ctx is None:
            return
        try:
            self._stop_thread(drain=True)
            self._raise_pending()
            if self.frames == 0:
                raise ValueError(f"no frames were written: {self.path} not created")
            w, self._writer = self._writer, None
            w.close()
        except BaseException as e:
            self.abort(e)
            raise
        ctx, self._ctx = self._ctx, None
        ctx.__exit__(None, None, None)

    def abort(self, exc: BaseException | None = None) -> None:
        """Stop encoding and delete the temporary file; ``path`` is left untouched."""
        if self._ctx is None:
            return
        try:
            self._stop_thread(drain=False)
        except BaseException:
            pass
        w, self._writer = self._writer, None
        if w is not None:
            try:
                w.close()
            except BaseException:
                pass
        ctx, self._ctx = self._ctx, None
        exc = exc if exc is not None else RuntimeError("video aborted")
        try:
            ctx.__exit__(type(exc), exc, exc.__traceback__)
        except BaseException as e:
            if e is not exc:
                raise
