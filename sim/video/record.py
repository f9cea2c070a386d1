"""A run's video as data, ``frames.npz``: its :class:`~sim.video.scene.Scene`, every
:class:`~sim.video.scene.Frame` at the video's times and the video's settings, so that
``rectform render`` draws the MP4 again without simulating.

The record is generic over the two dataclasses: every field of each is stored by
introspection, so a field added to :class:`Frame` (what a frame shows) is recorded and
read back with no change here. Per field, across the frames (the scene is a record of one):

- arrays of one shape are stacked (``frame.p``: (frames, n));
- arrays of one trailing shape but varying length are concatenated, with each frame's
  length beside them (``frame.contacts`` and ``frame.contacts.counts``);
- numbers are one array (``frame.t``);
- anything else (strings, None, the HUD's mapping) is one JSON text per frame.

``meta`` (JSON) holds :data:`FORMAT`, the video's fps, size, quality and planned frame
count, and each field's kind. The file is written atomically with fixed member timestamps
(:func:`sim.record.results.write_npz`): the same run gives the same bytes. It is not part of
the trajectory digest: what is drawn from a run is not what the run computed.
"""

from __future__ import annotations

import dataclasses
import json
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sim.core.errors import RectformError
from sim.record.results import write_npz
from sim.video.scene import Frame, Scene

__all__ = ["FILE", "FORMAT", "FrameRecord", "RecordError"]

#: The record's file name in a run's output folder (beside summary.json, trajectory.npz).
FILE = "frames.npz"
#: Layout of the file; a change of the encoding below bumps it (a field added to Frame or
#: Scene does not: it is stored by name like the others).
FORMAT = 1

_NUMBER = (bool, int, float, complex, np.bool_, np.integer, np.floating, np.complexfloating)


class RecordError(RectformError):
    """A frame record that cannot be read: missing, corrupt or of another format."""


@dataclass(frozen=True, eq=False)
class FrameRecord:
    """What a run's video shows, frame by frame.

    ``frames`` are at times m / fps, m = 0, 1, ...; ``count`` is the number a full run has
    (fewer frames: the run ended early), and the poster is frame ``2 count // 3``.
    ``size`` (w, h) and ``quality`` (1..10) are the scenario's ``video`` settings.
    """

    scene: Scene
    frames: Sequence[Frame]
    fps: int
    size: tuple[int, int]
    quality: float
    count: int

    @property
    def poster_index(self) -> int:
        """The frame drawn as the poster (the README's picture): two thirds into the run."""
        return (2 * self.count) // 3

    def write(self, path: str | Path) -> None:
        """Write the record to ``path`` (``.npz``), atomically."""
        arrays: dict[str, np.ndarray] = {}
        kinds = {"scene": _encode("scene", [self.scene], Scene, arrays),
                 "frame": _encode("frame", list(self.frames), Frame, arrays)}
        meta = {"format": FORMAT, "fps": int(self.fps), "size": [int(v) for v in self.size],
                "quality": self.quality, "count": int(self.count),
                "frames": len(self.frames), "kinds": kinds}
        arrays["meta"] = np.array(json.dumps(meta, sort_keys=True))
        write_npz(path, arrays)

    @classmethod
    def read(cls, path: str | Path) -> FrameRecord:
        """The record at ``path``.

        Raises
        ------
        RecordError
            No such file, not a frame record, or one of another :data:`FORMAT` (or whose
            fields this version's Frame or Scene does not take).
        """
        path = Path(path)
        if not path.is_file():
            raise RecordError(f"{path}: no frame record (a run with --out writes "
                              f"OUT/<name>/{FILE})")
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
            meta = json.loads(str(arrays["meta"]))
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            raise RecordError(f"{path}: not a frame record ({exc})") from None
        found = meta.get("format") if isinstance(meta, dict) else None
        if found != FORMAT:
            raise RecordError(f"{path}: frame record of format {found}; this rectform reads "
                              f"format {FORMAT}: run the scenario again with --out")
        try:
            kinds = meta["kinds"]
            (scene,) = _decode("scene", 1, kinds["scene"], Scene, arrays)
            frames = _decode("frame", int(meta["frames"]), kinds["frame"], Frame, arrays)
            w, h = meta["size"]
            return cls(scene=scene, frames=frames, fps=int(meta["fps"]),
                       size=(int(w), int(h)), quality=meta["quality"],
                       count=int(meta["count"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise RecordError(f"{path}: frame record not readable by this rectform "
                              f"({type(exc).__name__}: {exc}): run the scenario again "
                              "with --out") from None


def _encode(prefix: str, items: Sequence[Any], cls: type, out: dict[str, np.ndarray]
            ) -> dict[str, str]:
    """Store every field of ``items`` (instances of the dataclass ``cls``) in ``out`` as
    ``prefix.<field>``; each field's kind, by name."""
    kinds: dict[str, str] = {}
    if not items:
        return kinds
    for f in dataclasses.fields(cls):
        key, values = f"{prefix}.{f.name}", [getattr(x, f.name) for x in items]
        if all(isinstance(v, np.ndarray) for v in values):
            if len({v.shape for v in values}) == 1:
                kinds[f.name], out[key] = "stacked", np.stack(values)
                continue
            if min(v.ndim for v in values) == 0 or len({v.shape[1:] for v in values}) != 1:
                raise ValueError(f"{cls.__name__}.{f.name}: arrays of shapes that differ "
                                 "beyond their length cannot be recorded")
            kinds[f.name], out[key] = "ragged", np.concatenate(values)
            out[f"{key}.counts"] = np.array([len(v) for v in values], np.int64)
        elif all(isinstance(v, _NUMBER) for v in values):
            kinds[f.name], out[key] = "number", np.asarray(values)
        else:
            kinds[f.name] = "json"
            try:
                out[key] = np.array([json.dumps(v) for v in values], dtype=str)
            except TypeError as exc:
                raise TypeError(f"{cls.__name__}.{f.name} cannot be recorded ({exc}): a "
                                "field is an array, a number or what JSON holds") from None
    return kinds


def _decode(prefix: str, count: int, kinds: dict[str, str], cls: type,
            arrays: dict[str, np.ndarray]) -> list[Any]:
    """The ``count`` instances of ``cls`` stored by :func:`_encode` under ``prefix``."""
    columns: dict[str, list[Any]] = {}
    for name, kind in kinds.items():
        a = arrays[f"{prefix}.{name}"]
        if kind == "stacked":
            columns[name] = list(a)
        elif kind == "ragged":
            ends = np.cumsum(arrays[f"{prefix}.{name}.counts"])
            columns[name] = np.split(a, ends[:-1]) if count else []
        elif kind == "number":
            columns[name] = [v.item() for v in a]
        elif kind == "json":
            columns[name] = [json.loads(str(v)) for v in a]
        else:
            raise ValueError(f"{prefix}.{name} of unknown kind {kind!r}")
        if len(columns[name]) != count:
            raise ValueError(f"{prefix}.{name} has {len(columns[name])} values for "
                             f"{count}")
    return [cls(**{name: column[i] for name, column in columns.items()})
            for i in range(count)]
