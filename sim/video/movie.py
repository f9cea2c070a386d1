"""The one way frames become an MP4 and its poster: :func:`write_mp4` draws a sequence of
:class:`~sim.video.scene.Frame` s through one or more renderers side by side and streams them
to the :class:`~sim.video.writer.VideoWriter`; :func:`draw_record` is it for a run's
:class:`~sim.video.record.FrameRecord` (``rectform run --video`` and ``rectform render``),
``sim.compare.video`` for one pane per controller.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from sim.core.io import atomic_path
from sim.video.camera import Camera
from sim.video.canvas import frame_surface, pixels, pygame
from sim.video.colours import PANEL_EDGE
from sim.video.record import FrameRecord
from sim.video.renderer import Renderer
from sim.video.scene import Frame
from sim.video.writer import VideoWriter

__all__ = ["SharedCamera", "draw_record", "poster_path", "size_problem", "write_mp4",
           "write_png"]


class SharedCamera(Camera):
    """One camera for several renderers: :func:`write_mp4` moves it once per frame on the
    agents of every pane at once (so a follow camera keeps them all in view); the
    renderers' own :meth:`update` calls leave it where it is."""

    def update(self, p: np.ndarray, dt: float | None) -> None:
        """Nothing: the panes share the camera that :meth:`advance` moves."""

    def advance(self, p: np.ndarray, dt: float | None) -> None:
        """Move to the frame whose agents (every pane's, concatenated) are at ``p``."""
        super().update(p, dt)


def size_problem(size: tuple[int, int], what: str = "a video size",
                 example: str = "1280x720") -> str | None:
    """Why frames of ``size`` (w, h) cannot be drawn and encoded, as "got ...; allowed: ..."
    (``what`` names the size), or None when they can: H.264's macro blocks want sides that
    are multiples of 16, and the renderer at least 64 x 48."""
    w, h = size
    if w % 16 or h % 16 or w < 64 or h < 48:
        return (f"got {w}x{h}; allowed: {what} whose sides are multiples of 16 (H.264), "
                f"at least 64x48, e.g. {example}")
    return None


def poster_path(video: str | Path) -> Path:
    """Where the poster of ``video`` (``X.mp4``) goes: ``X.poster.png``."""
    return Path(video).with_suffix(".poster.png")


def write_png(path: str | Path, image: np.ndarray) -> None:
    """Write an (h, w, 3) uint8 RGB image as a PNG, atomically."""
    import imageio.v3 as iio
    with atomic_path(path) as tmp:
        iio.imwrite(tmp, image, extension=".png")


def write_mp4(path: str | Path, renderers: Sequence[Renderer],
              frames: Iterable[Sequence[Frame]], *, fps: int, quality: float,
              poster_index: int, camera: SharedCamera | None = None) -> Path | None:
    """Draw and encode a video whose frame ``m`` puts ``frames[m][i]`` in pane ``i``.

    Parameters
    ----------
    path : path
        The MP4, written atomically (nothing there unless every frame is encoded).
    renderers : sequence of Renderer
        One per pane, left to right, all of one size; a rule is drawn between panes.
    frames : iterable of sequences of Frame
        Per video frame, one frame per pane, in time order (m / fps).
    fps, quality
        The video's frames per second and quality (1..10, :class:`VideoWriter`).
    poster_index : int
        The frame written as the poster (``.poster.png`` beside ``path``, RGB).
    camera : SharedCamera, optional
        The camera every renderer looks through, moved here once per frame on every
        pane's agents; without it each renderer moves its own.

    Returns
    -------
    pathlib.Path or None
        The poster's path, or None when the video has fewer frames than the poster's index.
    """
    w, h = renderers[0].size
    k = len(renderers)
    canvas = frame_surface((k * w, h), "bgr")
    pg = pygame()
    panes = [canvas] if k == 1 else [canvas.subsurface(pg.Rect(i * w, 0, w, h))
                                     for i in range(k)]
    poster = None
    with VideoWriter(path, fps=fps, size=(k * w, h), quality=quality,
                     channels="bgr") as writer:
        for m, shown in enumerate(frames):
            if camera is not None:
                camera.advance(np.concatenate([f.p for f in shown]), None if m == 0 else 1 / fps)
            for surface, renderer, frame in zip(panes, renderers, shown, strict=True):
                renderer.draw_on(surface, frame)
            for i in range(1, k):  # a rule between the panes
                pg.draw.line(canvas, PANEL_EDGE, (i * w, 0), (i * w, h - 1), 2)
            image = pixels(canvas)
            writer.append(image)
            if m == poster_index:
                poster = np.ascontiguousarray(image[:, :, ::-1])
    if poster is None:
        return None
    out = poster_path(path)
    write_png(out, poster)
    return out


def draw_record(record: FrameRecord, path: str | Path, *, size: tuple[int, int] | None = None,
                camera: str | None = None) -> Path | None:
    """Draw a run's video and poster from its frame record.

    ``size`` (w, h) and ``camera`` ("auto", "fit" or "follow") override the record's (the
    scenario's ``video.size`` and ``video.camera``). Returns the poster's path (None for a
    video shorter than two thirds of its run).
    """
    scene = record.scene if camera is None else replace(record.scene, camera=camera)
    with Renderer(scene, size=size or record.size) as renderer:
        return write_mp4(path, [renderer], ([f] for f in record.frames), fps=record.fps,
                         quality=record.quality, poster_index=record.poster_index)
