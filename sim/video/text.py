"""Text: the bundled font at three sizes scaled to the frame, and a cache of rendered lines."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sim.video.colours import RGB, TEXT

if TYPE_CHECKING:
    from pygame import Surface

__all__ = ["Font", "Text"]


class Font:
    """pygame.freetype with the bundled font, rendering whole lines of constant height.

    freetype hints small sizes far better than pygame.font (readable down to 640x480).
    """

    def __init__(self, pg: Any, size: float) -> None:
        self._pg = pg
        self._f = pg.freetype.Font(None, size)
        self._f.origin = True
        self._f.kerning = False
        self._asc: int = self._f.get_sized_ascender()
        self._h: int = self._asc - self._f.get_sized_descender() + 1

    def size(self, text: str) -> tuple[int, int]:
        """(width, height) of ``text`` rendered as one line."""
        r = self._f.get_rect(text)
        return max(1, r.x + r.width + 1), self._h

    def get_linesize(self) -> int:
        """Height of every line."""
        return self._h

    def render(self, text: str, colour: RGB) -> Surface:
        """``text`` on a new transparent 32-bit surface."""
        surf = self._pg.Surface(self.size(text), self._pg.SRCALPHA)
        self._f.render_to(surf, (0, self._asc), text, colour)
        return surf


class Text:
    """The three fonts of a frame of height ``720 u`` px, and the lines already rendered.

    The cache is keyed by (text, colour, font) and emptied when it passes 512 lines (the HUD's
    numbers change every frame).
    """

    def __init__(self, pg: Any, u: float) -> None:
        self.regular = Font(pg, max(11.0, 15.0 * u))
        self.small = Font(pg, max(10.0, 12.5 * u))
        self.title = Font(pg, max(13.0, 19.0 * u))
        self._cache: dict[tuple[str, RGB, int], Surface] = {}

    def line(self, s: str, colour: RGB = TEXT, font: Font | None = None) -> Surface:
        """``s`` rendered in ``font`` (default regular), from the cache when seen before."""
        font = font or self.regular
        key = (s, colour, id(font))
        surf = self._cache.get(key)
        if surf is None:
            if len(self._cache) > 512:
                self._cache.clear()
            surf = font.render(s, colour)
            self._cache[key] = surf
        return surf

    def clear(self) -> None:
        """Forget the rendered lines."""
        self._cache.clear()
