"""The command line's values, checked in one place with one template: argparse's types turn
an option's text into its value or refuse it (``argument --X: got 'TEXT'; allowed: WHAT``)
before the command does anything, and :func:`check_count` refuses a count a command's
Python entry point was given, with the same words."""

from __future__ import annotations

import argparse
import operator
from collections.abc import Callable
from typing import SupportsIndex

from sim.core.errors import RectformError

__all__ = ["at_least", "check_count", "size"]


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


def check_count(name: str, value: object, error: type[RectformError], *,
                optional: bool = False) -> None:
    """Raise ``error`` unless ``value`` is an integer >= 1 (numpy's too, not a bool), or
    None where ``optional``."""
    if value is None and optional:
        return
    if not (isinstance(value, SupportsIndex) and not isinstance(value, bool)
            and operator.index(value) >= 1):
        raise error(f"{name}: got {value!r}; allowed: an integer >= 1")
