"""Atomic output: write to a temporary file beside the target, then rename; and the
generated blocks of the docs, rewritten in place between their markers."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def atomic_path(final: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``final``; rename it onto ``final`` on success.

    On any exception (KeyboardInterrupt included) the temporary file is removed and
    ``final`` is left untouched, so an interrupted run never leaves a partial output under
    the final name. The temporary name keeps the suffix of ``final`` (writers such as
    imageio pick the format from it).
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{final.stem}.", suffix=f".part{final.suffix}",
                               dir=final.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_path, 0o666 & ~umask)  # mkstemp's 0600 would survive the rename
    try:
        yield tmp_path
        os.replace(tmp_path, final)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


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


def unwritable(folder: str | os.PathLike[str]) -> str | None:
    """Why files cannot be written in ``folder``, or None when they can.

    Nothing is created: a folder that exists gets a temporary file made and removed in it;
    a missing one needs its nearest existing ancestor to be a folder this process may
    write in (where the writers would create it). A command checks its output paths this
    way before it runs anything.
    """
    folder = Path(folder).absolute()
    if folder.is_dir():
        try:
            with tempfile.TemporaryFile(dir=folder):
                pass
        except OSError as exc:
            return exc.strerror or str(exc)
        return None
    ancestor = folder
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        return f"{ancestor} is not a folder"
    if not os.access(ancestor, os.W_OK | os.X_OK):
        return f"{ancestor} is not writable"
    return None
