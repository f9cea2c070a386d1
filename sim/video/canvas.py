"""pygame-ce, imported lazily and headless, and the 24-bit surfaces frames are drawn on.

Frames are drawn on 24-bit surfaces whose bytes are in the frame's channel order, so a
surface's buffer is the numpy frame: no conversion blit (docs/performance.md).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from pygame import Surface

__all__ = ["ORDERS", "check_order", "frame_surface", "pixels", "pygame"]

# channel order -> (R, G, B, A) masks of a 24-bit surface whose bytes come in that order
_MASKS = {"rgb": (0xFF, 0xFF00, 0xFF0000, 0), "bgr": (0xFF0000, 0xFF00, 0xFF, 0)}
ORDERS = tuple(_MASKS)

_PG: Any = None


def pygame() -> Any:
    """The pygame module, imported and initialised headless on first use (SDL's dummy video
    and audio drivers, unless the environment names others)."""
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


def check_order(order: str, who: str, what: str = "order") -> None:
    """A ValueError unless ``order`` is a known channel order."""
    if order not in _MASKS:
        raise ValueError(f"{who}: {what} must be 'rgb' or 'bgr', got {order!r}")


def frame_surface(size: tuple[int, int], order: str) -> Surface:
    """A (w, h) 24-bit surface whose pixel bytes are in channel ``order``."""
    return pygame().Surface(size, 0, 24, _MASKS[order])


def pixels(surf: Surface) -> np.ndarray:
    """A new (h, w, 3) uint8 C-contiguous copy of a 24-bit surface, channels in its order."""
    W, H = surf.get_size()
    # BufferProxy has the buffer protocol; pygame's stub does not say so
    buf = np.frombuffer(surf.get_buffer(), np.uint8)  # type: ignore[call-overload]
    return np.array(buf.reshape(H, surf.get_pitch())[:, : 3 * W].reshape(H, W, 3))
