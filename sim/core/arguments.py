"""The command line's own value types: each turns an option's text into its value or refuses
it as argparse reports a bad option, ``argument --X: got 'TEXT'; allowed: WHAT``, before the
command does anything."""

from __future__ import annotations

import argparse
from collections.abc import Callable

__all__ = ["at_least", "size"]


def size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` as ``(width, height)``; the video's checks say which sizes it takes."""
    w, sep, h = text.lower().partition("x")
    if not (sep and w.strip().isdigit() and h.strip().isdigit()):
        raise argparse.ArgumentTypeError(f"got {text!r}; allowed: WIDTHxHEIGHT, e.g. 640x480")
    return int(w), int(h)


def at_least(minimum: int) -> Callable[[str], int]:
    """The type of an integer option no smaller than ``minimum``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = minimum - 1
        if value < minimum:
            raise argparse.ArgumentTypeError(f"got {text!r}; allowed: an integer >= {minimum}")
        return value
    return parse
