"""Text as JUnit XML files hold it (:mod:`sim.ci.junit`, the benchmark's JUnit file)."""

from __future__ import annotations

import re

__all__ = ["seconds", "xml_text"]

# Characters XML 1.0 cannot hold even escaped (C0 controls other than tab, LF, CR).
_ILLEGAL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff]")


def xml_text(s: str) -> str:
    """``s`` without the characters XML 1.0 cannot hold (each becomes ``?``)."""
    return _ILLEGAL.sub("?", s)


def seconds(t: float) -> str:
    """A duration as JUnit's ``time`` attribute holds it (s, 3 decimals, never negative)."""
    return f"{max(t, 0.0):.3f}"
