"""A run's record beside its media, and the comparison of a fresh run with it.

``videos/<name>.json`` holds what the video and plot of ``<name>`` show: the summary without
its timings, the trajectory's SHA-256, the scenario file's and the drawing code's digests.
A fresh run is the same run when its trajectory digest is the recorded one; where the
versions or the CPU target differ from the record's, bits may differ, and the figures are
compared within :data:`TOLERANCES` instead.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import warnings
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from sim.batch.rows import digest as scenario_digest
from sim.core.io import atomic_path, jsonable
from sim.core.provenance import MEDIA_PACKAGES, RESULT_PACKAGES
from sim.core.summary import SCHEMA_VERSION, Summary
from sim.record.summary import without_timings
from sim.scenario import Setup

#: Record format; a change of layout bumps it.
FORMAT = 1
_VIDEO_SOURCES = Path(__file__).resolve().parents[1] / "video"

#: The sensitivity runs' perturbation of the initial positions (m), and the relative spread
#: of the final formation error above which a figure reports their median, not one run.
PERTURBATION, SENSITIVE = 1e-12, 1e-2
#: Above this many agents the sensitivity is not measured: each start is a whole run.
SENSITIVITY_MAX_AGENTS = 1000
#: The figures whose spread over the perturbed starts is recorded.
SENSITIVE_FIGURES = (("formation", "final_error"), ("prediction", "observed", "abs_w1"))
_STREAM = 0x5E15  # the sensitivity's seed stream, apart from the scenario's own draws

#: How far a figure may move when the bits may differ (other versions or CPU target):
#: (path in the summary, kind, tolerance). Counts and verdicts are exact; clearances are
#: printed to the millimetre; the formation error to 3 significant digits.
TOLERANCES: tuple[tuple[tuple[str, ...], str, float], ...] = (
    (("passed",), "exact", 0.0),
    (("contact_count",), "exact", 0.0),
    (("links", "lost"), "exact", 0.0),
    (("min_clearance", "agents", "pymunk"), "absolute", 1e-3),
    (("min_clearance", "obstacles", "pymunk"), "absolute", 1e-3),
    (("links", "max_distance"), "absolute", 1e-2),
    (("formation", "final_error"), "relative", 1e-2),
    (("prediction", "observed", "abs_w1"), "relative", 1e-3),
    (("entry_speed", "worst_agents"), "absolute", 1e-2),
)


def record_path(video: str | Path) -> Path:
    """Where the record of ``video`` (``X.mp4``) lives: ``X.json``."""
    return Path(video).with_suffix(".json")


@cache  # the drawing code and the media packages do not change within a process
def render_digest() -> str:
    """SHA-256 of what draws the media: sim/video's sources and the media packages' versions."""
    from sim.core.provenance import versions

    h = hashlib.sha256()
    for f in sorted(_VIDEO_SOURCES.glob("*.py")):
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    v = versions()
    h.update(json.dumps({k: v[k] for k in MEDIA_PACKAGES}, sort_keys=True).encode())
    return h.hexdigest()


def make_record(summary: Summary, setup: Setup,
                perturbed: Sequence[Summary] = ()) -> dict[str, Any]:
    """The record of a run: its summary without timings, the digests of its inputs, and the
    figures of the ``perturbed`` runs (:func:`perturbed_runs`), if any."""
    record: dict[str, Any] = {"format": FORMAT,
                              "scenario_sha256": scenario_digest(setup.scenario),
                              "render_sha256": render_digest(),
                              "summary": jsonable(without_timings(summary))}
    if perturbed:
        record["perturbed"] = {"scale": PERTURBATION,
                               "trajectory_sha256": [r["trajectory_sha256"] for r in perturbed]}
        for path in SENSITIVE_FIGURES:
            key = path[-1]
            values = [float(_get(r, path)) for r in perturbed]
            nominal = float(_get(summary, path))
            every = [*values, nominal]
            record["perturbed"][key] = values
            record["perturbed"][f"{key}_spread"] = ((max(every) - min(every))
                                                    / max(abs(nominal), 1e-300))
        record["perturbed"]["spread"] = record["perturbed"]["final_error_spread"]
        record["perturbed"]["sensitive"] = record["perturbed"]["spread"] > SENSITIVE
    return record


def perturb(setup: Setup, k: int, scale: float = PERTURBATION) -> Setup:
    """``setup`` with every initial position moved by ``scale`` m times a standard normal
    per axis, drawn from the seed stream ``(seed, k)``: start ``k`` of the sensitivity."""
    rng = np.random.default_rng(np.random.SeedSequence((setup.seed, _STREAM, k)))
    dp = scale * (rng.standard_normal(setup.n) + 1j * rng.standard_normal(setup.n))
    p0 = setup.p0 + dp
    p0.flags.writeable = False
    return dataclasses.replace(setup, p0=p0)


def perturbed_runs(setup: Setup, runs: int) -> list[Summary]:
    """The summaries of ``runs`` headless runs from :func:`perturb` starts 1 .. runs (none
    above :data:`SENSITIVITY_MAX_AGENTS` agents)."""
    if setup.n > SENSITIVITY_MAX_AGENTS:
        return []
    from sim.pipeline.runner import run
    from sim.scenario import ScenarioWarning

    with warnings.catch_warnings():  # the nominal run has shown the scenario's warnings
        warnings.simplefilter("ignore", ScenarioWarning)
        return [run(perturb(setup, k)).summary for k in range(1, runs + 1)]


def write_record(path: str | Path, record: Mapping[str, Any]) -> None:
    """Write a record atomically, keys sorted (a diff shows what moved)."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n", encoding="utf-8")


def read_record(path: str | Path) -> dict[str, Any] | None:
    """The record at ``path``, or None where there is none (or not of this format)."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("format") == FORMAT else None


def media_current(video: str | Path, plot: str | Path | None, summary: Summary,
                  setup: Setup) -> bool:
    """True when the media of ``video`` (its poster, and ``plot`` if asked for) exist and
    their record says they show this run, drawn by this code: nothing to draw again."""
    video = Path(video)
    record = read_record(record_path(video))
    files = [video, video.with_suffix(".poster.png")] + ([Path(plot)] if plot else [])
    return (record is not None and all(f.is_file() for f in files)
            and record["scenario_sha256"] == scenario_digest(setup.scenario)
            and record["render_sha256"] == render_digest()
            and not differences(summary, record))


def same_bits(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    """True when two summaries come from the same result packages and a limited CPU target,
    so that their trajectories must agree bit for bit."""
    va, vb = a.get("versions", {}), b.get("versions", {})
    da = a.get("platform", {}).get("determinism", {})
    db = b.get("platform", {}).get("determinism", {})
    minor = [str(v.get("python", "")).rsplit(".", 1)[0] for v in (va, vb)]
    return (minor[0] == minor[1] and all(va.get(k) == vb.get(k) for k in RESULT_PACKAGES)
            and bool(da.get("limited")) and bool(db.get("limited")))


def _get(summary: Mapping[str, Any], path: tuple[str, ...]) -> Any:
    x: Any = summary
    for key in path:
        x = x[key]
    return x


def differences(fresh: Summary, record: Mapping[str, Any]) -> list[str]:
    """How a fresh run's summary differs from a record: empty when it is the recorded run.

    A record of another summary ``schema_version`` differs whatever it holds (it is drawn
    again). Bit for bit (the trajectory digest) where :func:`same_bits`; else every figure
    of :data:`TOLERANCES` within its tolerance, but a sensitive one (its spread over the
    perturbed starts above :data:`SENSITIVE`), which is not compared.
    """
    old, fresh = record["summary"], jsonable(fresh)
    found = old.get("schema_version")
    if found != SCHEMA_VERSION:
        return [f"recorded summary of schema_version {'none' if found is None else found}; "
                f"this rectform writes schema_version {SCHEMA_VERSION}"]
    if same_bits(fresh, old):
        if fresh["trajectory_sha256"] == old["trajectory_sha256"]:
            return []
        out = [f"trajectory digest {fresh['trajectory_sha256'][:12]}, recorded "
               f"{old['trajectory_sha256'][:12]} (same versions and CPU target: the code "
               "changed what it computes)"]
    else:
        out = []
    spread = record.get("perturbed", {})
    for path, kind, tol in TOLERANCES:
        a, b = _get(fresh, path), _get(old, path)
        if f"{path[-1]}_spread" in spread and spread["sensitive"]:
            # 1e-12 m of start moves it by more than 1 %: other bits give another draw of a
            # wide distribution, which five starts cannot bound; README shows their median
            continue
        if not _close(a, b, kind, tol):
            out.append(f"{'.'.join(path)} = {a!r}, recorded {b!r} ({kind} tolerance {tol:g})")
    return out


_INF = ("inf", "-inf")  # how jsonable writes them


def _close(a: Any, b: Any, kind: str, tol: float) -> bool:
    if kind == "exact" or a is None or b is None or isinstance(a, bool) or a in _INF:
        return bool(a == b)
    x, y = float(a), float(b)
    scale = max(abs(y), 1e-300) if kind == "relative" else 1.0
    return abs(x - y) <= tol * scale
