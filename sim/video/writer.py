"""A streamed, atomic H.264 MP4 writer: frames go to ffmpeg (through imageio-ffmpeg, imported
at the first frame) from a background thread."""

from __future__ import annotations

import contextlib
import os
import queue
import threading
from collections.abc import Generator
from pathlib import Path
from types import TracebackType
from typing import Literal

import numpy as np

from sim.core.io import atomic_path
from sim.video.canvas import check_order

__all__ = ["VideoWriter"]

_SENTINEL = object()  # queued by close(): the encoder thread ends after the frames before it


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


class _FFmpegPipe:
    """imageio-ffmpeg's raw-frame pipe into an ffmpeg process (started at the first frame,
    as imageio's own writer does), with the input pixel format ours to choose."""

    def __init__(self, path: Path, size: tuple[int, int], fps: int, pix_fmt_in: str,
                 quality: float, params: list[str]) -> None:
        self._kw = dict(path=str(path), size=size, fps=fps, pix_fmt_in=pix_fmt_in,
                        pix_fmt_out="yuv420p", codec="libx264", quality=quality,
                        macro_block_size=16, ffmpeg_log_level="error", output_params=params)
        self._gen: Generator[None, np.ndarray | None, None] | None = None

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
    same CRF it takes less encoder CPU and gives smaller files (docs/performance.md):
    weighted P-frame prediction (for fades) finds nothing here and costs time, ``subme=1``
    (faster sub-pixel refinement) costs a little size, which up to 5 B-frames with a 5-frame
    lookahead (the background is static, so long B-runs are cheap) more than win back.

    ``encoder_threads`` (x264's): by default one core fewer than the process may use,
    at least 1, leaving a core to the simulation that produces the frames.
    """

    def __init__(self, path: str | os.PathLike[str], fps: int = 30,
                 size: tuple[int, int] = (1280, 720), *, quality: float = 7,
                 preset: str = "veryfast",
                 x264_params: str = "subme=1:weightp=0:bframes=5:rc-lookahead=5",
                 threaded: bool = True, queue_frames: int = 6,
                 encoder_threads: int | None = None, channels: str = "rgb") -> None:
        w, h = (int(size[0]), int(size[1]))
        if w <= 0 or h <= 0 or w % 16 or h % 16:
            sug = f"{max(16, round(w / 16) * 16)}x{max(16, round(h / 16) * 16)}"
            raise ValueError(f"video size {size[0]}x{size[1]} is not a multiple of 16 in "
                             f"both width and height (H.264 macro blocks); use e.g. {sug}, "
                             f"1280x720 or 640x480")
        if not (fps > 0 and float(fps) == int(fps)):
            raise ValueError(f"video fps must be a positive integer, got {fps!r}")
        check_order(channels, "VideoWriter", "channels")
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
        self._ctx: contextlib.AbstractContextManager[Path] | None = None
        self._writer: _FFmpegPipe | None = None
        self._queue: queue.Queue[object] | None = None
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        self._abort = False

    # --- lifecycle --------------------------------------------------------------------------

    def open(self) -> VideoWriter:
        """Start writing (the temporary file, the encoder thread); ``with`` calls this."""
        if self._ctx is not None:
            raise RuntimeError("VideoWriter is already open")
        params = ["-preset", self.preset, "-movflags", "+faststart"]
        if self.x264_params:
            params += ["-x264-params", self.x264_params]
        threads = self.encoder_threads or max(1, _cpu_count() - 1)
        params += ["-threads", str(int(threads))]
        self._ctx = atomic_path(self.path)
        tmp = self._ctx.__enter__()
        self._writer = _FFmpegPipe(tmp, self.size, self.fps, self.channels + "24",
                                   self.quality, params)
        if self.threaded:
            self._queue = queue.Queue(self._qsize)
            self._thread = threading.Thread(target=self._work, name="rectform-video",
                                            daemon=True)
            self._thread.start()
        return self

    def __enter__(self) -> VideoWriter:
        return self.open()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> Literal[False]:
        if exc_type is None:
            self.close()
        else:
            self.abort(exc)
        return False

    def _work(self) -> None:
        q, w = self._queue, self._writer
        assert q is not None and w is not None
        while True:
            item = q.get()
            if item is _SENTINEL or self._abort:
                return
            assert isinstance(item, np.ndarray)
            try:
                w.append_data(item)
            except BaseException as e:  # handed to the caller
                self._error = e
                return

    def _raise_pending(self) -> None:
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
        if self._thread is None or self._queue is None:
            self._writer.append_data(frame)
        else:
            self._put(self._queue, self._thread, np.ascontiguousarray(frame))
        self.frames += 1

    def _put(self, q: queue.Queue[object], thread: threading.Thread,
             frame: np.ndarray) -> None:
        while True:
            try:
                q.put(frame, timeout=0.2)
                return
            except queue.Full:
                if not thread.is_alive():
                    self._raise_pending()
                    raise RuntimeError(
                        f"video encoder thread for {self.path} stopped") from None

    def _stop_thread(self, drain: bool) -> None:
        if self._thread is None:
            return
        q = self._queue
        assert q is not None
        if not drain:
            self._abort = True
            with contextlib.suppress(queue.Empty):
                while True:
                    q.get_nowait()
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
            if w is not None:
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
        with contextlib.suppress(BaseException):
            self._stop_thread(drain=False)
        w, self._writer = self._writer, None
        if w is not None:
            with contextlib.suppress(BaseException):
                w.close()
        ctx, self._ctx = self._ctx, None
        exc = exc if exc is not None else RuntimeError("video aborted")
        try:
            ctx.__exit__(type(exc), exc, exc.__traceback__)
        except BaseException as e:
            if e is not exc:
                raise
