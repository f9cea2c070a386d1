"""What a report shows: the runs and sweeps found under an output folder, and their files.

A run is a folder holding ``summary.json`` (``rectform run --out OUT`` writes
``OUT/<scenario>/``); its MP4 is ``<video_dir>/<folder name>.mp4`` (``rectform run``'s
``--video-dir``) unless given explicitly, with the poster (``.poster.png``) and the plots
(``.png``) that ``rectform run`` writes beside it. A sweep is a folder holding ``sweep.json``
(``rectform sweep --out``), with its histogram ``sweep.png``; robustness curves a folder
holding ``robustness.json`` (``rectform robustness --out``), with ``robustness.png``; a
benchmark a folder holding ``leaderboard.json`` (``rectform benchmark --out``), with
``benchmark.png``, ``leaderboard.md`` and ``episodes.jsonl``. Only files that exist are
listed.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sim.core.summary import Summary, SummaryError, check_summary

SUMMARY_FILE, TRAJECTORY_FILE, SWEEP_FILE = "summary.json", "trajectory.npz", "sweep.json"
ROBUSTNESS_FILE, LEADERBOARD_FILE = "robustness.json", "leaderboard.json"


class ReportError(ValueError):
    """The output folder cannot be reported on (missing, or a result file is unreadable)."""


@dataclass(frozen=True)
class RunEntry:
    """One run's folder, its summary and the files that exist for it.

    ``files`` labels: ``summary``, ``trajectory``, ``video``, ``poster``, ``plot``.
    """

    folder: Path
    summary: Summary
    files: dict[str, Path] = field(default_factory=dict)

    @property
    def key(self) -> str:
        """The folder's name: the run's name in ``OUT`` and of its MP4."""
        return self.folder.name


@dataclass(frozen=True)
class SweepEntry:
    """One sweep's folder, its ``sweep.json`` and the files that exist for it.

    ``files`` labels: ``report`` (sweep.json), ``plot``, ``rows``.
    """

    folder: Path
    data: dict[str, Any]
    files: dict[str, Path] = field(default_factory=dict)


def _read_json(path: Path, needs: tuple[str, ...]) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ReportError(f"{path}: cannot read it: {e}") from None
    missing = [k for k in needs if not isinstance(data, dict) or k not in data]
    if missing:
        raise ReportError(f"{path}: not a rectform result: no key {', '.join(missing)}")
    return data


def media_files(video: Path) -> dict[str, Path]:
    """The MP4, its poster and the plots ``rectform run`` writes beside it, those that exist."""
    cands = {"video": video, "poster": video.with_suffix(".poster.png"),
             "plot": video.with_suffix(".png")}
    return {k: p for k, p in cands.items() if p.is_file()}


def find_runs(out_dir: Path, video_dir: Path | None = None,
              videos: Mapping[str, Path] | None = None) -> list[RunEntry]:
    """Every run under ``out_dir``, by folder path.

    Parameters
    ----------
    out_dir : pathlib.Path
        Searched recursively for ``summary.json``.
    video_dir : pathlib.Path, optional
        Where ``<folder name>.mp4`` is looked for.
    videos : mapping, optional
        Folder name to MP4 path, for runs whose video is elsewhere (``--video FILE``).
    """
    runs = []
    for path in sorted(out_dir.rglob(SUMMARY_FILE)):
        folder = path.parent
        try:
            summary = check_summary(_read_json(path, ()), path)
        except SummaryError as e:
            raise ReportError(str(e)) from None
        files = {"summary": path}
        if (folder / TRAJECTORY_FILE).is_file():
            files["trajectory"] = folder / TRAJECTORY_FILE
        video = (videos or {}).get(folder.name)
        if video is None and video_dir is not None:
            video = video_dir / f"{folder.name}.mp4"
        if video is not None:
            files.update(media_files(video))
        runs.append(RunEntry(folder, summary, files))
    return runs


def find_sweeps(out_dir: Path) -> list[SweepEntry]:
    """Every sweep under ``out_dir`` (folders with ``sweep.json``), by folder path."""
    sweeps = []
    for path in sorted(out_dir.rglob(SWEEP_FILE)):
        data = _read_json(path, ("scenario", "runs", "rates"))
        names = data.get("files")
        files = {"report": path}
        for label, key in (("plot", "histogram"), ("rows", "rows")):
            name = names.get(key) if isinstance(names, dict) else None
            if isinstance(name, str) and (path.parent / name).is_file():
                files[label] = path.parent / name
        sweeps.append(SweepEntry(path.parent, data, files))
    return sweeps


def find_robustness(out_dir: Path) -> list[SweepEntry]:
    """Every set of robustness curves under ``out_dir`` (folders with ``robustness.json``);
    ``files``: ``report``, ``plot`` (robustness.png), ``rows`` (runs.jsonl)."""
    found = []
    for path in sorted(out_dir.rglob(ROBUSTNESS_FILE)):
        data = _read_json(path, ("scenario", "runs", "curves"))
        files = {"report": path}
        for label, name in (("plot", "robustness.png"), ("rows", "runs.jsonl")):
            if (path.parent / name).is_file():
                files[label] = path.parent / name
        found.append(SweepEntry(path.parent, data, files))
    return found


def find_benchmarks(out_dir: Path) -> list[SweepEntry]:
    """Every benchmark under ``out_dir`` (folders with ``leaderboard.json``); ``files``:
    ``report``, ``plot`` (benchmark.png), ``table`` (leaderboard.md), ``rows``
    (episodes.jsonl)."""
    found = []
    for path in sorted(out_dir.rglob(LEADERBOARD_FILE)):
        data = _read_json(path, ("suite", "selection", "controllers"))
        files = {"report": path}
        for label, name in (("plot", "benchmark.png"), ("table", "leaderboard.md"),
                            ("rows", "episodes.jsonl")):
            if (path.parent / name).is_file():
                files[label] = path.parent / name
        found.append(SweepEntry(path.parent, data, files))
    return found
