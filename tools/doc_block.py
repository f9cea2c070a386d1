"""The generated blocks of the docs: text between two markers, rewritten in place."""

from __future__ import annotations

from pathlib import Path

from sim.core.io import atomic_path


def generated_block(text: str, begin: str, end: str) -> str:
    """What lies between the markers ``begin`` and ``end`` of ``text``.

    Raises
    ------
    ValueError
        When ``text`` has no such block.
    """
    if begin not in text or end not in text.split(begin, 1)[1]:
        raise ValueError(f"no {begin} ... {end} block")
    return text.split(begin, 1)[1].split(end, 1)[0]


def replace_generated(doc: Path, begin: str, end: str, content: str) -> None:
    """Rewrite the block between the markers of ``doc`` with ``content``, atomically."""
    text = doc.read_text(encoding="utf-8")
    head, tail = text.split(begin + generated_block(text, begin, end) + end, 1)
    with atomic_path(doc) as tmp:
        tmp.write_text(f"{head}{begin}\n{content}{end}{tail}", encoding="utf-8")
