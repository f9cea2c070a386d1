"""What a run produced (:class:`Result`) and its files, ``summary.json`` and ``trajectory.npz``,
both written atomically."""

from __future__ import annotations

import hashlib
import io
import json
import math
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.record.io import atomic_path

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


def jsonable(x: Any) -> Any:
    """``x`` as JSON can hold it: complex as [re, im], NaN as null, inf as "inf"."""
    if isinstance(x, Mapping):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        return jsonable(x.item())
    if isinstance(x, complex):
        return [jsonable(x.real), jsonable(x.imag)]
    if isinstance(x, float) and not math.isfinite(x):
        return None if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if isinstance(x, Path):
        return str(x)
    return x


def write_summary(path: str | Path, summary: Mapping[str, Any]) -> None:
    """Write ``summary`` as indented JSON (complex as [re, im], non-finite as null/"inf")."""
    text = json.dumps(jsonable(summary), indent=2, allow_nan=False) + "\n"
    with atomic_path(path) as tmp:
        tmp.write_text(text)
