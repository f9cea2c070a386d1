"""The runs of a comparison: every controller on the same seeds, on the batch layer.

Run ``k`` of every controller has the same seed: the scenario's own without ``--runs``
(the run ``rectform run FILE`` does), else :func:`sim.batch.rows.run_seed` ``(seed, k)``,
the seeds of ``rectform sweep``. The jobs go to a backend of
:func:`sim.batch.backends.make_backend` through :func:`sim.batch.execute.execute` (dead
workers, retries and Ctrl-C handled there); each worker runs one scenario under one
controller with :func:`sim.run` and returns its row.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sim.batch.backends import make_backend
from sim.batch.execute import run_rows
from sim.batch.rows import row_from_summary
from sim.batch.task import Task, guarded_row
from sim.compare.contenders import Contender
from sim.compare.metrics import EXTRA_KEYS, controller_row
from sim.pipeline.runner import run
from sim.scenario import ScenarioWarning, loads

__all__ = ["VIDEO_KEYS", "Job", "make_jobs", "run_jobs", "work"]

#: The trajectory arrays the first run of each controller hands back, for the video.
VIDEO_KEYS = ("t", "p", "phi", "u", "formation_error", "tc", "pm_clear_agents",
              "pm_clear_obstacles", "contact_t", "contact_point")


@dataclass(frozen=True)
class Job(Task):
    """One run of a comparison: a sweep task with the controller block it runs under.

    ``index`` numbers the jobs (controller ``index // runs``, run ``index % runs``);
    ``keep`` asks for the trajectory (:data:`VIDEO_KEYS`) too.
    """

    kind: str = "paper"
    target: str | None = None
    options: Mapping[str, Any] = field(default_factory=dict)
    keep: bool = False


def make_jobs(text: str, source: str, contenders: Sequence[Contender],
              seeds: Sequence[int]) -> list[Job]:
    """Every contender on every seed; run 0 of each keeps its trajectory."""
    runs = len(seeds)
    return [Job(text, source, c * runs + k, seed, who.kind, who.target,
                dict(who.options), keep=k == 0)
            for c, who in enumerate(contenders) for k, seed in enumerate(seeds)]


def _series(traj: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """What compare.png draws of a run: pymunk's least clearance per control step (agents
    and obstacles), the formation error and the largest |u| per sample."""
    u = np.abs(np.asarray(traj["u"]))
    return {
        "tc": np.asarray(traj["tc"], float),
        "clearance": np.fmin(traj["pm_clear_agents"], traj["pm_clear_obstacles"]),
        "t": np.asarray(traj["t"], float),
        "error": np.asarray(traj["formation_error"], float),
        "umax": u.max(axis=1) if u.size else np.zeros(len(u)),
    }


def work(task: Task) -> dict[str, Any]:
    """What a pool worker does with a :class:`Job`: the run's row, its plotted series
    (``series``) and, when ``keep``, its trajectory (``trajectory``); a run that raises
    gives the sweep's failed row."""
    if not isinstance(task, Job):
        raise TypeError(f"compare work needs a Job, got {type(task).__name__}")

    def simulate() -> dict[str, Any]:
        with warnings.catch_warnings():  # the parent showed the scenario's warnings
            warnings.simplefilter("ignore", ScenarioWarning)
            scenario = loads(task.text, task.source).with_controller(
                task.kind, task.target, dict(task.options))
            res = run(scenario.build(seed=task.seed))
        row = row_from_summary(task.index, task.seed, res.summary)
        row.update(controller_row(res.summary))
        row["series"] = _series(res.trajectory)
        if task.keep:
            row["trajectory"] = {k: np.asarray(res.trajectory[k]) for k in VIDEO_KEYS}
        return row

    return guarded_row(task.index, task.seed, simulate)


def run_jobs(jobs: Sequence[Job], workers: int | None,
             on_row: Callable[[dict[str, Any]], None] | None = None,
             scheduler: str | None = None) -> dict[int, dict[str, Any]]:
    """Run ``jobs`` on a local pool of ``workers`` processes (default: the CPUs, at most
    the jobs), or on the Dask cluster at ``scheduler``; every row by job index, a failed
    run's with :data:`EXTRA_KEYS` None.

    Raises
    ------
    KeyboardInterrupt
        Ctrl-C; the workers are stopped.
    sim.batch.errors.BatchAborted
        The worker processes cannot start, or the Dask cluster went away.
    sim.batch.errors.BatchError
        ``scheduler`` cannot be reached.
    """
    def record(row: dict[str, Any]) -> None:
        for key in EXTRA_KEYS:
            row.setdefault(key, None)
        if on_row is not None:
            on_row(row)

    return run_rows(make_backend(scheduler, workers, len(jobs), job=work), jobs, record)
