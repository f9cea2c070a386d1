"""What a run produced (:class:`Result`) and its files, ``summary.json`` and ``trajectory.npz``,
both written atomically."""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.core.io import atomic_path, jsonable

if TYPE_CHECKING:  # pragma: no cover
    from sim.core.summary import Summary
    from sim.scenario import Setup
    from sim.world.space import Contact

_EPOCH = (1980, 1, 1, 0, 0, 0)


@dataclass
class Result:
    """What a run produced: the summary (as in summary.json), the sampled trajectory
    (as in trajectory.npz), pymunk's contacts and how the run ended."""

    setup: Setup
    summary: Summary
    trajectory: dict[str, np.ndarray]
    contacts: list[Contact] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return bool(self.summary["passed"])

    @property
    def status(self) -> str:
        return str(self.summary["status"])

    def write(self, out: str | Path) -> None:
        """Write ``out/trajectory.npz`` and ``out/summary.json``."""
        write_npz(Path(out) / "trajectory.npz", self.trajectory)
        write_summary(Path(out) / "summary.json", self.summary)


def trajectory_digest(arrays: Mapping[str, np.ndarray]) -> str:
    """SHA-256 of a trajectory's arrays (names, dtypes, shapes and bytes, in name order).

    What the committed media are checked against: the same scenario and seed on any machine
    that installs from the lock give the same digest (docs/reproducibility.md).
    """
    h = hashlib.sha256()
    for name in sorted(arrays):
        x = np.ascontiguousarray(arrays[name])
        h.update(f"{name}:{x.dtype.str}:{x.shape};".encode())
        h.update(x.tobytes())
    return h.hexdigest()


def write_npz(path: str | Path, arrays: Mapping[str, np.ndarray]) -> None:
    """Write arrays as a compressed .npz whose bytes depend on the data only.

    ``np.savez`` stamps each member with the current time; fixed member timestamps make two
    identical runs give byte-identical files. Readable with ``np.load``.
    """
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(arrays):
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.asarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, buf.getvalue())


def write_summary(path: str | Path, summary: Mapping[str, Any]) -> None:
    """Write ``summary`` as indented JSON (complex as [re, im], non-finite as null/"inf")."""
    text = json.dumps(jsonable(summary), indent=2, allow_nan=False) + "\n"
    with atomic_path(path) as tmp:
        tmp.write_text(text)
