"""The palette: fixed colours, distinct agent colours, link colours by distance, fades."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "ALERT",
    "ARROW",
    "BACKGROUND",
    "CONTACT",
    "DEVIATION_DECADES",
    "GRID",
    "GRID_AXIS",
    "LINK_LOST",
    "LINK_NEAR",
    "LINK_OK",
    "OBSTACLE",
    "OBSTACLE_EDGE",
    "PANEL",
    "PANEL_EDGE",
    "RGB",
    "TEXT",
    "TEXT_DIM",
    "TRAIL_BUCKETS",
    "AgentPalette",
    "agent_colours",
    "deviation_colours",
    "link_colour",
    "link_colours",
    "mix",
    "mix_rows",
    "trail_colour",
]

RGB = tuple[int, int, int]

BACKGROUND: RGB = (250, 250, 247)
GRID: RGB = (228, 228, 222)
GRID_AXIS: RGB = (200, 200, 192)
TEXT: RGB = (28, 30, 36)
TEXT_DIM: RGB = (95, 98, 108)
OBSTACLE: RGB = (118, 121, 132)
OBSTACLE_EDGE: RGB = (70, 72, 80)
ARROW: RGB = (52, 56, 70)
CONTACT: RGB = (225, 20, 30)
ALERT: RGB = (200, 40, 20)  # HUD line of a stall under way
LINK_OK: RGB = (44, 160, 70)
LINK_NEAR: RGB = (245, 160, 0)
LINK_LOST: RGB = (215, 35, 40)
# Opaque (white at 87 % over the background): per-pixel alpha blits onto the 24-bit frame
# take SDL's slow path, so text is composed on 32-bit panels and each panel blitted once.
PANEL: RGB = (254, 254, 254)
PANEL_EDGE: RGB = (200, 200, 195)

# tab10 without grey, then golden-angle hues
_TAB = np.array([
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
    (140, 86, 75), (227, 119, 194), (188, 189, 34), (23, 190, 207),
], dtype=np.uint8)

TRAIL_BUCKETS = 4  # a trail is drawn in this many age steps, oldest faintest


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


def _hsv(h: float, s: float, v: float) -> RGB:
    i = int(h * 6) % 6
    f = h * 6 - int(h * 6)
    p, q, t = v * (1 - s), v * (1 - f * s), v * (1 - (1 - f) * s)
    r, g, b = [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i]
    return round(r * 255), round(g * 255), round(b * 255)


def mix(a: Sequence[int], b: Sequence[int], t: float) -> RGB:
    """Colour ``a`` moved a fraction ``t`` of the way to ``b``."""
    return (round(a[0] + (b[0] - a[0]) * t), round(a[1] + (b[1] - a[1]) * t),
            round(a[2] + (b[2] - a[2]) * t))


def mix_rows(a: np.ndarray, b: Sequence[int], t: float) -> np.ndarray:
    """Row-wise :func:`mix` for (k, 3) colours; returns int (k, 3)."""
    return np.rint(a + (np.asarray(b, float) - a) * t).astype(int)


def link_colour(d: float, r_m: float, R_m: float) -> RGB:
    """Green for d <= r_m, through amber to red at R_m; red beyond (the link is lost)."""
    if not np.isfinite(d) or d >= R_m:
        return LINK_LOST
    if d <= r_m or R_m <= r_m:
        return LINK_OK
    x = (d - r_m) / (R_m - r_m)
    return mix(LINK_OK, LINK_NEAR, 2 * x) if x < 0.5 else mix(LINK_NEAR, LINK_LOST, 2 * x - 1)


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


def trail_colour(c: Sequence[int], b: int, buckets: int = TRAIL_BUCKETS) -> RGB:
    """Trail colour of age bucket b (0 = oldest): fades from the agent colour to the ground."""
    return mix(c, BACKGROUND, 0.05 + 0.8 * (buckets - 1 - b) / max(buckets - 1, 1))


@dataclass(frozen=True)
class AgentPalette:
    """Each agent's colours, worked out once per scene (index = agent)."""

    fill: list[RGB]
    edge: list[RGB]
    head: list[RGB]  # heading mark and number label
    avoid_fill: list[RGB]
    avoid_edge: list[RGB]
    trail: list[list[RGB]]  # [agent][age bucket], oldest first

    @classmethod
    def of(cls, colours: np.ndarray) -> AgentPalette:
        """The palette of agents with these (n, 3) uint8 colours."""
        cols: list[RGB] = [(int(c[0]), int(c[1]), int(c[2])) for c in colours]
        return cls(
            fill=cols,
            edge=[mix(c, (0, 0, 0), 0.45) for c in cols],
            head=[mix(c, (255, 255, 255), 0.8) for c in cols],
            avoid_fill=[mix(BACKGROUND, c, 0.10) for c in cols],
            avoid_edge=[mix(BACKGROUND, c, 0.45) for c in cols],
            trail=[[trail_colour(c, b) for b in range(TRAIL_BUCKETS)] for c in cols],
        )


# viridis (matplotlib's), light to dark: a settled agent is light, one far from its place
# dark, which stands out on the light background
_DEVIATION_MAP = np.array([
    (253, 231, 37), (170, 220, 50), (92, 200, 99), (39, 173, 129), (33, 144, 141),
    (44, 113, 142), (59, 81, 139), (71, 44, 122), (68, 1, 84)], float)
#: Decades the deviation colours span below the scene's deviation scale.
DEVIATION_DECADES = 2.0


def deviation_colours(d: np.ndarray, scale: float) -> np.ndarray:
    """(n, 3) uint8 colours of distances ``d`` to the fitted formation: log scale from
    ``scale / 10**DEVIATION_DECADES`` (lightest, and below) to ``scale`` (darkest, and
    above); non-finite distances get the darkest."""
    with np.errstate(divide="ignore", invalid="ignore"):
        x = 1.0 + np.log10(np.asarray(d, float) / scale) / DEVIATION_DECADES
    x = np.clip(np.where(np.isfinite(x), x, 1.0), 0.0, 1.0) * (len(_DEVIATION_MAP) - 1)
    k = np.minimum(x.astype(np.int64), len(_DEVIATION_MAP) - 2)
    w = (x - k)[:, None]
    rgb = (1.0 - w) * _DEVIATION_MAP[k] + w * _DEVIATION_MAP[k + 1]
    return np.rint(rgb).astype(np.uint8)
