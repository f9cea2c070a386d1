"""``compare()``: one scenario under several controllers, on the same seeds, with the same
audit and metrics; compare.json, compare.png and compare.mp4 (docs/comparison.md)."""

from __future__ import annotations

import os
import shutil
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sim.batch.execute import progress_bar
from sim.batch.rows import run_seed, unlimited_warning
from sim.compare.contenders import Contender, parse_controllers
from sim.compare.errors import CompareError
from sim.compare.metrics import aggregate, exit_rule, table
from sim.compare.plot import plot
from sim.compare.runs import make_jobs, run_jobs
from sim.compare.video import PANE, describe, write_video
from sim.core.arguments import MOST_RUNS, check_count
from sim.core.errors import ExitCode
from sim.core.io import atomic_path
from sim.core.provenance import provenance
from sim.scenario import (
    INAPPLICABLE,
    Scenario,
    ScenarioError,
    ScenarioWarning,
    Setup,
    loads,
    read_text,
)
from sim.sweep.report import DEFAULT_FORMATION_TOLERANCE, write_report
from sim.video.movie import size_problem
from sim.video.scene import CAMERAS

__all__ = ["REPORT_FILE", "CompareReport", "compare"]

REPORT_FILE, PLOT_FILE, VIDEO_FILE = "compare.json", "compare.png", "compare.mp4"
_SEED_RULE = "int(numpy.random.SeedSequence([seed, index]).generate_state(1)[0])"


@dataclass(frozen=True)
class CompareReport:
    """What a comparison produced.

    Attributes
    ----------
    data : dict
        The content of compare.json (docs/comparison.md).
    out : pathlib.Path
        The folder holding compare.json and compare.png.
    """

    data: dict[str, Any]
    out: Path

    def table(self) -> str:
        """The printed table (:func:`sim.compare.metrics.table`)."""
        return table(self.data)

    @property
    def problems(self) -> list[str]:
        """Why the comparison fails (:func:`sim.compare.metrics.exit_rule`); empty: it holds."""
        return list(self.data["problems"])

    @property
    def exit_code(self) -> int:
        """0 when it holds, else 1."""
        return ExitCode.FAILED if self.problems else ExitCode.OK


def _check(runs: Any, workers: Any, pane: tuple[int, int], camera: str | None) -> None:
    if camera is not None and camera not in CAMERAS:
        raise CompareError(f"--camera: got {camera!r}; allowed: {', '.join(CAMERAS)}")
    check_count("--runs", runs, CompareError, optional=True, most=MOST_RUNS)
    check_count("--workers", workers, CompareError, optional=True)
    problem = size_problem(pane, "a pane size", "640x368")
    if problem is not None:
        raise CompareError(f"--size: {problem}")


def _load(path: str | os.PathLike[str]) -> tuple[str, Scenario]:
    try:
        text = read_text(Path(path))
        return text, loads(text, str(path))
    except ScenarioError as exc:
        raise CompareError(str(exc)) from None


def _first_setup(scenario: Scenario, contenders: Sequence[Contender], seed: int) -> Setup:
    """Run 0's setup under the first controller that can start from it; every controller's
    is built here: a block or a seed that cannot run is refused before any run (the
    scenario's warnings are shown once); a controller that cannot start from it
    (``inapplicable``) gets that row from its worker instead, unless none can."""
    out = []
    for k, c in enumerate(contenders):
        try:
            with warnings.catch_warnings():
                if k:
                    warnings.simplefilter("ignore", ScenarioWarning)
                out.append(scenario.with_controller(c.kind, c.target, dict(c.options))
                           .build(seed=seed))
        except ScenarioError as exc:
            if any(i.code == INAPPLICABLE for i in exc.issues):
                continue
            raise CompareError(f"{c.label}: {exc}") from None
    if not out:
        raise CompareError(f"--controllers: none of {', '.join(c.label for c in contenders)} "
                           f"can start from run 0 (seed {seed}): each is {INAPPLICABLE}")
    return out[0]


def compare(path: str | os.PathLike[str], controllers: str = "paper,cbf,nominal", *,
            runs: int | None = None, workers: int | None = None,
            out: str | os.PathLike[str] | None = None, video: bool = True,
            video_path: str | os.PathLike[str] | None = None, pane: tuple[int, int] = PANE,
            camera: str | None = None, progress: bool = False,
            log: Callable[[str], None] | None = None) -> CompareReport:
    """Run the scenario under each controller on the same seeds and report.

    Parameters
    ----------
    path : path
        The scenario file.
    controllers : str
        Comma-separated (:func:`sim.compare.contenders.parse_controllers`); the first
        listed is the reference of the exit rule.
    runs : int, optional
        Runs per controller with the sweep's seeds ``run_seed(seed, k)``; default one run
        with the scenario's own seed.
    workers : int, optional
        Local worker processes (default: the CPUs, at most the runs).
    out : path, optional
        Folder of compare.json and compare.png (default ``comparisons/<scenario name>``).
    video : bool
        Write the side-by-side MP4 and its poster.
    video_path : path, optional
        Where (default ``out/compare.mp4``).
    pane : (int, int)
        Size of each controller's pane in the video.
    camera : str, optional
        The video's camera, "auto", "fit" or "follow" (default the scenario's
        ``video.camera``); one camera for every pane either way.
    progress : bool
        A progress bar over the runs (terminal and tqdm only).
    log : callable, optional
        Receives notes (one line each).

    Raises
    ------
    CompareError
        Invalid input; nothing was run.
    KeyboardInterrupt
        Ctrl-C; the workers are stopped and nothing is written.
    sim.batch.errors.BatchAborted
        The local worker processes cannot start.
    """
    wall0 = time.perf_counter()
    say = log or (lambda _msg: None)
    _check(runs, workers, pane, camera)
    text, scenario = _load(path)
    contenders = parse_controllers(controllers, scenario)
    seeds = ([scenario.seed] if runs is None
             else [run_seed(scenario.seed, k) for k in range(runs)])
    first = _first_setup(scenario, contenders, seeds[0])
    out_dir = Path(out) if out is not None else Path("comparisons") / first.name
    jobs = make_jobs(text, str(path), contenders, seeds)
    bar = progress_bar(progress, len(jobs), 0, first.name)
    try:
        rows = run_jobs(jobs, workers, None if bar is None else lambda _row: bar.update(1))
    finally:
        if bar is not None:
            bar.close()
    warning = unlimited_warning(rows.values())
    if warning is not None:
        say(warning)
    n = len(seeds)
    grouped = {c.label: [rows[i * n + k] for k in range(n)] for i, c in enumerate(contenders)}
    series, trajectories = _split(grouped)
    data = _report_data(str(path), scenario, first, seeds, runs is not None,
                        [(c, grouped[c.label]) for c in contenders])
    plot(out_dir / PLOT_FILE, first.name, series, first.gains.r_a, first.clearance_radius,
         seeds[0])
    files: dict[str, str | None] = {"plot": str(out_dir / PLOT_FILE), "video": None, "poster": None}
    if video:
        mp4 = Path(video_path) if video_path is not None else out_dir / VIDEO_FILE
        files |= _video(mp4, first, contenders, trajectories, (pane, camera), data, say)
        files |= _plot_beside(mp4, files, out_dir / PLOT_FILE)
    data["files"] = files
    data["wall_time"] = time.perf_counter() - wall0
    write_report(out_dir / REPORT_FILE, data)
    return CompareReport(data, out_dir)


def _report_data(source: str, scenario: Scenario, first: Setup, seeds: list[int],
                 swept: bool, rows: Sequence[tuple[Contender, list[dict[str, Any]]]]
                 ) -> dict[str, Any]:
    """compare.json but its ``files`` and ``wall_time``: each controller's aggregate (the
    first is the reference), why the comparison fails, the seeds (``swept``: the sweep's)."""
    tolerance = scenario.expect.formation_error_below or DEFAULT_FORMATION_TOLERANCE
    data: dict[str, Any] = {
        "scenario": first.name, "source": source, "seed": scenario.seed,
        "runs": len(seeds), "seeds": seeds, "seed_rule": _SEED_RULE if swept else None,
        "reference": rows[0][0].label, "formation_tolerance": tolerance,
        "audit_radius": first.clearance_radius,
        "controllers": {c.label: aggregate(c, r, tolerance) for c, r in rows},
        **provenance(),
    }
    data["problems"] = exit_rule(data)
    data["video"] = None  # the layout, once written
    return data


def _video(mp4: Path, first: Setup, contenders: Sequence[Contender],
           trajectories: Mapping[str, Mapping[str, np.ndarray]],
           view: tuple[tuple[int, int], str | None], data: dict[str, Any],
           say: Callable[[str], None]) -> dict[str, str | None]:
    """Write the MP4 and its poster from every controller's run 0 (noting it when one has
    none), record the layout in ``data``; the files written."""
    missing = [c.label for c in contenders if c.label not in trajectories]
    if missing:
        say(f"note: no video: run 0 of {', '.join(missing)} has no trajectory")
        return {}
    titles = [c.title for c in contenders]
    pane, camera = view
    poster = write_video(mp4, first, titles, [trajectories[c.label] for c in contenders],
                         pane, camera)
    data["video"] = describe(titles, pane)
    return {"video": str(mp4), "poster": str(poster)}


def _plot_beside(mp4: Path, files: Mapping[str, str | None], plotted: Path) -> dict[str, str]:
    """A copy of the plot ``plotted`` beside a video written elsewhere, as rectform run puts
    its plots beside its video (``video_plot``); nothing when there is no video."""
    beside = mp4.with_suffix(".png")
    if not files.get("video") or beside == plotted:
        return {}
    with atomic_path(beside) as tmp:
        shutil.copyfile(plotted, tmp)
    return {"video_plot": str(beside)}


def _split(grouped: Mapping[str, list[dict[str, Any]]]
           ) -> tuple[dict[str, list[dict[str, np.ndarray] | None]],
                      dict[str, dict[str, np.ndarray]]]:
    """Take the plotted series (None for a run without a result) and run 0's trajectory out
    of the rows (compare.json holds the rest), and number each controller's rows by run."""
    series: dict[str, list[dict[str, np.ndarray] | None]] = {}
    trajectories: dict[str, dict[str, np.ndarray]] = {}
    for label, rows in grouped.items():
        series[label] = []
        for k, row in enumerate(rows):
            row["index"] = k
            series[label].append(row.pop("series", None))
            traj = row.pop("trajectory", None)
            if traj is not None:
                trajectories[label] = traj
    return series, trajectories
