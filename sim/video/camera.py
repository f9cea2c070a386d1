"""The camera: which part of the world a frame shows (fit the bounds, or follow the formation),
and the mapping between world metres and frame pixels."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["MARGIN", "Camera", "grid_step", "nice_step"]

FAR = 30000.0  # pixels: drawing coordinates are clipped to [-FAR, FAR]
#: Least margin between any agent's box and the edge of the view, as a fraction of the
#: view's shorter side: both modes move, and zoom out if they must, to keep it.
MARGIN = 0.06


def nice_step(raw: float) -> float:
    """Smallest 1, 2, 5 x 10^k that is >= raw."""
    k = math.floor(math.log10(raw))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10.0**k >= raw * (1 - 1e-9):
            return m * 10.0**k
    return 10.0 ** (k + 1)


def grid_step(pixels_per_metre: float, u: float) -> float:
    """Grid spacing in metres: the smallest 1-2-5 step at least ~44 px (at 720p, ``u`` = 1)
    wide."""
    return nice_step(max(44 * u, 18) / pixels_per_metre)


class Camera:
    """Centre and scale of the view, and world <-> screen.

    ``mode`` "fit" shows ``bounds`` (5 % margins); "follow" centres on the agents' centroid,
    smoothed, with the formation's bounding disc at ~60 % of the shorter side; "auto"
    (``mode`` None until then) picks one of the two on the first frame: see
    :class:`sim.video.scene.Scene`. ``lengths``, ``widths`` are the agents' sizes (the
    formation's extent includes their boxes). In both modes the view then moves, and zooms
    out if it must, so that every agent's box is at least :data:`MARGIN` of the view's
    shorter side inside it (the bounds are where the run is expected to go, and the smoothed
    follow lags a fast formation: neither may leave an agent at or past the edge).

    The world is shown in :attr:`view`, a rectangle ``(x, y, w, h)`` of the frame (default
    the whole frame; :meth:`set_view` narrows it, e.g. beside a panel column).
    """

    def __init__(self, bounds: tuple[float, float, float, float], size: tuple[int, int],
                 camera: str, lengths: np.ndarray, widths: np.ndarray) -> None:
        self.size = size
        self.bounds = bounds
        self._auto = camera == "auto"
        self._rb = 0.5 * np.hypot(lengths, widths)  # each agent's bounding radius
        self.mode: str | None = None if self._auto else camera
        self._zooming = False
        self.set_view((0, 0, *size))

    def set_view(self, view: tuple[int, int, int, int]) -> None:
        """Show the world in the rectangle ``view`` = (x, y, w, h) pixels of the frame
        (refits the "fit" scale to it)."""
        self.view = view
        w, h = view[2], view[3]
        margin = 0.05
        b = self.bounds
        self._fit_c = complex(0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]))
        self._fit_s = min(w * (1 - 2 * margin) / (b[2] - b[0]),
                          h * (1 - 2 * margin) / (b[3] - b[1]))
        self.centre, self.scale = self._fit_c, self._fit_s
        self._smooth = self.centre

    def reset(self) -> None:
        """A new run: "auto" decides again on the next frame (the rest carries over)."""
        if self._auto:
            self.mode = None

    # --- following --------------------------------------------------------------------------

    def _formation_radius(self, p: np.ndarray) -> tuple[complex, float]:
        ok = np.isfinite(p)
        p, rb = p[ok], self._rb[ok]
        if not p.size:  # nothing to follow: keep the camera where it is
            return self._smooth, 0.3 * min(self.view[2:]) / self.scale
        c = complex(p.mean())
        r = float(np.max(np.abs(p - c) + rb))
        r = max(r, 3.0 * float(self._rb.max()), 1e-6)
        return c, r

    def _extent(self, p: np.ndarray) -> float:
        """Area (m^2) of the bounding box of the agents' bounding discs (inf: none)."""
        ok = np.isfinite(p)
        if not ok.any():
            return math.inf
        q, rb = p[ok], self._rb[ok]
        return float(((q.real + rb).max() - (q.real - rb).min())
                     * ((q.imag + rb).max() - (q.imag - rb).min()))

    def update(self, p: np.ndarray, dt: float | None) -> None:
        """Move to the frame with agent positions ``p`` (non-finite ones are ignored), ``dt``
        seconds after the previous one (None: the first frame, no smoothing)."""
        if self.mode is None:  # "auto": decided once, on the first frame
            _, r = self._formation_radius(p)
            b = self.bounds
            area = (b[2] - b[0]) * (b[3] - b[1])
            # size-independent: formation diameter against the bounds' geometric-mean side,
            # or (a fleet that travels, whose bounds are mostly its path) the boxes'
            # bounding box against the bounds' area
            frac = 2 * r / math.sqrt(area)
            self.mode = "follow" if frac < 0.25 or self._extent(p) < area / 16 else "fit"
        if self.mode == "fit":
            self.centre, self.scale = self._fit_c, self._fit_s
            self._keep_in_view(p)
            return
        c, r = self._formation_radius(p)
        # the formation's bounding disc fills ~60 % of the shorter side (rotation-invariant)
        s = 0.6 * min(self.view[2:]) / (2 * r)
        if dt is None:
            self._smooth, self.scale = c, s
            self._zooming = False
        else:
            self._follow_step(c, s, dt)
        # (panning in whole pixels was tried: the agents then jitter against the smooth
        # pan and the H.264 stream grew by 20 %)
        self.centre = self._smooth
        self._keep_in_view(p)

    def _keep_in_view(self, p: np.ndarray) -> None:
        """Shift (and, if they do not fit, zoom out) so that every finite agent's bounding
        disc is :data:`MARGIN` of the view's shorter side inside the view."""
        ok = np.isfinite(p)
        if not ok.any():
            return
        q, rb = p[ok], self._rb[ok]
        lo = complex(float((q.real - rb).min()), float((q.imag - rb).min()))
        hi = complex(float((q.real + rb).max()), float((q.imag + rb).max()))
        w, h = self.view[2], self.view[3]
        m = MARGIN * min(w, h)
        span = hi - lo
        self.scale = min(self.scale, (w - 2 * m) / max(span.real, 1e-9),
                         (h - 2 * m) / max(span.imag, 1e-9))
        hw, hh = (0.5 * w - m) / self.scale, (0.5 * h - m) / self.scale
        c = self.centre
        # the centres that keep [lo, hi] inside; the range is not empty after the zoom
        x = min(max(c.real, hi.real - hw), lo.real + hw)
        y = min(max(c.imag, hi.imag - hh), lo.imag + hh)
        self.centre = complex(x, y)

    def _follow_step(self, c: complex, s: float, dt: float) -> None:
        k = 1.0 - math.exp(-max(dt, 0.0) / 0.6)
        self._smooth += k * (c - self._smooth)
        # Zoom with hysteresis: hold the scale while the formation fills 48-75 % of the
        # shorter side, then zoom smoothly to 60 % (a held zoom: less "breathing", and
        # about 8 % fewer H.264 bits than a continuous zoom on the hexagon scenario).
        lr = math.log(s / self.scale)
        if self._zooming or abs(lr) > math.log(1.25):
            self._zooming = abs(lr) > 0.02
            self.scale *= math.exp(k * lr)

    # --- mapping ----------------------------------------------------------------------------

    def world_to_screen(self, z: ArrayLike) -> np.ndarray:
        """Complex world point(s) -> (..., 2) float pixel coordinates (x right, y down)."""
        z = np.asarray(z, complex)
        x0, y0, w, h = self.view
        out = np.empty((*z.shape, 2))
        out[..., 0] = x0 + 0.5 * w + self.scale * (z.real - self.centre.real)
        out[..., 1] = y0 + 0.5 * h - self.scale * (z.imag - self.centre.imag)
        return out

    def screen_to_world(self, xy: ArrayLike) -> np.ndarray:
        """(..., 2) pixel coordinates -> complex world points (inverse of world_to_screen)."""
        xy = np.asarray(xy, float)
        x0, y0, w, h = self.view
        return (self.centre.real + (xy[..., 0] - x0 - 0.5 * w) / self.scale
                + 1j * (self.centre.imag - (xy[..., 1] - y0 - 0.5 * h) / self.scale))

    def px(self, z: ArrayLike) -> np.ndarray:
        """world_to_screen for drawing: clipped to +-30000 px, non-finite -> far off-screen
        (pygame wants finite, moderately sized coordinates)."""
        xy = self.world_to_screen(z)
        np.clip(xy, -FAR, FAR, out=xy)  # +-inf are clipped too
        if np.isnan(xy).any():
            xy[np.isnan(xy)] = -FAR
        return xy
