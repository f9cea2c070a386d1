"""The :class:`Renderer`: draws the :class:`~sim.video.scene.Frame` s of one
:class:`~sim.video.scene.Scene` through a :class:`~sim.video.camera.Camera`, layer by layer.

``import sim.video.renderer`` is cheap: pygame is imported (after setting the SDL dummy
drivers) only when a :class:`Renderer` is constructed.

A frame is its layers run in order (:attr:`Renderer.layers`: the world layers of
:mod:`sim.video.layers`, drawn only in the camera's view right of the panel column, then
the column and its panels of :mod:`sim.video.overlays`), each a callable given the frame's
:class:`~sim.video.layers.View`. A new mark is one more layer; text a run
wants on screen goes in ``Frame.hud``. :meth:`Renderer.draw_on` draws on any surface of the
renderer's size, e.g. a subsurface of a wider picture shared with another renderer.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from typing import TYPE_CHECKING, Literal

import numpy as np

from sim.video.camera import Camera
from sim.video.canvas import check_order, frame_surface, pixels, pygame
from sim.video.colours import BACKGROUND, RGB, AgentPalette
from sim.video.layers import (
    Agents,
    ContactFlashes,
    Layer,
    Sensing,
    Trails,
    View,
    avoidance_fill,
    avoidance_outline,
    background,
    grid,
    links,
    obstacles,
    target,
)
from sim.video.overlays import Hud, Layout, Legend, Minimap, ScaleBar, column_width
from sim.video.scene import Frame, Scene
from sim.video.shapes import Shapes
from sim.video.text import Text

if TYPE_CHECKING:
    from pygame import Surface

__all__ = ["Renderer"]

_WORLD_MAX = 1e9  # metres: agents farther out (or non-finite) are not drawn
_NO_AGENT: RGB = (31, 119, 180)  # the legend's swatch colour when the scene has no agents


def _drawable(frame: Frame) -> tuple[Frame, np.ndarray]:
    """``frame`` with the poses that cannot be drawn (non-finite or absurd: a diverging run)
    replaced by nan, and the mask of those that can; non-finite contacts dropped."""
    ok = np.isfinite(frame.p) & np.isfinite(frame.phi) & (np.abs(frame.p) < _WORLD_MAX)
    if not ok.all():
        frame = replace(frame, p=np.where(ok, frame.p, np.nan),
                        phi=np.where(ok, frame.phi, 0.0),
                        avoid_active=frame.avoid_active & ok)
    if frame.contacts.size and not np.isfinite(frame.contacts).all():
        frame = replace(frame, contacts=frame.contacts[np.isfinite(frame.contacts)])
    return frame, ok


@contextmanager
def _cyclic_gc_paused() -> Iterator[None]:
    """Python's cyclic garbage collector paused (and restored as it was).

    A frame hands pygame its coordinates as lists, one per point: at 100,000 agents half a
    million short-lived lists, and each collection their allocation triggers walks every
    tracked object of the process (the worlds' bodies and shapes among them), so a frame
    cost more than in proportion to its boxes. The lists hold no cycles: reference counting
    frees them.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


class Renderer:
    """Draws :class:`Frame` s of one :class:`Scene` into (h, w, 3) uint8 arrays.

    Keeps its own state between frames: fading trails, contact flashes and (camera
    "follow") a smoothed camera. Frames must come in time order; a time going backwards
    resets that state. ``legend`` False leaves the legend out (it is also left out where it
    would cover much of a small frame).
    """

    def __init__(self, scene: Scene, size: tuple[int, int] = (1280, 720), *,
                 legend: bool = True) -> None:
        pg = pygame()
        self._pg = pg
        self.scene = scene
        self.size = (int(size[0]), int(size[1]))
        W, H = self.size
        if W < 64 or H < 48:
            raise ValueError(f"Renderer: frame size {W}x{H} is too small (min 64x48)")
        self.background = BACKGROUND
        self.u = H / 720.0  # scale of fonts and line widths
        self.text = Text(pg, self.u)
        self.palette = AgentPalette.of(scene.colours)
        self.shapes = Shapes.of(scene)
        self.legend = Legend(pg, scene, self.palette.fill[0] if scene.n else _NO_AGENT,
                             self.text, self.u, self.size, legend)
        self.layout = Layout(self.size, column_width(self.text, self.u, W, self.legend.width),
                             self.u)
        self.legend.layout = self.layout
        self._camera = Camera(scene.bounds, self.size, scene.camera, scene.lengths,
                              scene.widths)
        self._camera.set_view(self.layout.world)
        self.trails = Trails(scene)
        self.contacts = ContactFlashes()
        self.hud = Hud(self.text, self.layout)
        #: drawn in the camera's view
        self.world: list[Layer] = [
            background, grid, target, avoidance_fill, self.trails, links, obstacles,
            avoidance_outline, Sensing(scene), Agents(scene, self.palette, self.text.small),
            self.contacts,
        ]
        #: the column and its panels, stacked top (HUD, minimap) and bottom (scale, legend)
        self.overlays: list[Layer] = [
            self.layout, self.hud, Minimap(scene, self.shapes, self.layout),
            ScaleBar(self.text, self.layout), self.legend,
        ]
        self._surfaces: dict[str, Surface] = {}  # per channel order, made when first asked
        self._last_t: float | None = None
        self._closed = False

    @property
    def layers(self) -> list[Layer]:
        """Every layer of a frame, back to front: :attr:`world`, then :attr:`overlays`."""
        return self.world + self.overlays

    @property
    def camera(self) -> Camera:
        """The camera; a camera set here (one shared by several renderers) is given this
        renderer's view, right of the panel column."""
        return self._camera

    @camera.setter
    def camera(self, camera: Camera) -> None:
        camera.set_view(self.layout.world)
        self._camera = camera

    # --- the frame --------------------------------------------------------------------------

    def draw(self, frame: Frame, order: str = "rgb") -> np.ndarray:
        """Draw one frame; returns a new (h, w, 3) uint8 C-contiguous array.

        ``order`` "rgb" (default) or "bgr": the channel order of the array (the video uses
        "bgr", ffmpeg's cheaper conversion to yuv420p).
        """
        if self._closed:
            raise RuntimeError("Renderer.draw after close()")
        check_order(order, "Renderer.draw")
        surf = self._surfaces.get(order)
        if surf is None:
            surf = self._surfaces[order] = frame_surface(self.size, order)
        self.draw_on(surf, frame)
        return pixels(surf)

    def draw_on(self, surf: Surface, frame: Frame) -> None:
        """Draw one frame on ``surf``, a surface of :attr:`size` (it is painted over
        entirely), advancing the trails, flashes and camera as :meth:`draw` does."""
        if self._closed:
            raise RuntimeError("Renderer.draw_on after close()")
        view = self._advance(surf, frame)
        clip = surf.get_clip()
        with _cyclic_gc_paused():
            surf.set_clip(self._pg.Rect(*self.camera.view))
            for layer in self.world:
                layer(view)
            surf.set_clip(clip)
            for layer in self.overlays:
                layer(view)

    def _advance(self, surf: Surface, frame: Frame) -> View:
        """Check ``frame`` against the scene, move time, camera, trails and flashes to it."""
        sc = self.scene
        if frame.p.size != sc.n:
            raise ValueError(f"Frame has {frame.p.size} agents, the scene has {sc.n}")
        if frame.link_d.size not in (0, sc.links.shape[0]):
            raise ValueError(f"Frame.link_d has {frame.link_d.size} values for "
                             f"{sc.links.shape[0]} links")
        t = float(frame.t)
        if self._last_t is not None and t < self._last_t:
            self.reset()
        dt = None if self._last_t is None else t - self._last_t
        self._last_t = t
        frame, ok = _drawable(frame)  # the camera ignores the agents not drawn
        self.camera.update(frame.p, dt)
        self.trails.record(t, frame.p)
        self.contacts.record(t, frame.contacts)
        return View.of(self._pg, surf, self.camera, self.u, sc, self.shapes, self.palette,
                       frame, ok)

    def reset(self) -> None:
        """Forget trails, contact flashes and the camera state (a new run)."""
        self.trails.reset()
        self.contacts.reset()
        self._last_t = None
        self.camera.reset()

    def close(self) -> None:
        """Free the surfaces and caches; the renderer draws no more."""
        self._closed = True
        self.trails.reset()
        self.contacts.reset()
        self.text.clear()
        self._surfaces.clear()

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc: object) -> Literal[False]:
        self.close()
        return False
