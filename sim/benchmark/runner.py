"""The episodes of a benchmark on the batch layer: one job per (controller, episode), run on
a local pool or a Dask cluster, each giving one row of ``episodes.jsonl``.

A row is appended, flushed and fsynced as its episode finishes
(:class:`sim.batch.rows.RowWriter`), so an interrupted benchmark loses at most the episodes
in flight; a rerun into the same folder reads the rows back, tolerating a damaged line, and
runs only the (controller, episode) pairs it lacks. A plug-in's rows count as done only
while its module is the same file (its SHA-256).
"""

from __future__ import annotations

import contextlib
import json
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from controllers.determinism import state
from sim.batch.backends import make_backend
from sim.batch.errors import BatchInterrupted
from sim.batch.execute import execute, progress_bar
from sim.batch.rows import RowWriter, read_keyed, rewrite_rows
from sim.batch.task import Task, guarded_row
from sim.benchmark.contenders import BenchmarkError, Entrant, resolve_policy
from sim.benchmark.metrics import METRIC_KEYS, episode_metrics, error_metrics
from sim.benchmark.reference import scenario_text
from sim.benchmark.score import episode_score
from sim.benchmark.suite import Episode, Suite
from sim.core.io import atomic_path
from sim.record.results import Result
from sim.scenario import INAPPLICABLE, ScenarioWarning, Setup, loads

__all__ = ["INAPPLICABLE", "META_FILE", "ROWS_FILE", "ROW_KEYS", "Job", "episode_row",
           "export_path", "failed", "make_jobs", "read_episode_rows", "replay", "run_benchmark",
           "work"]

ROWS_FILE, META_FILE = "episodes.jsonl", "suite.json"
#: The keys of a row of ``episodes.jsonl``, in order: who and what, the score, the metrics
#: (:data:`sim.benchmark.metrics.METRIC_KEYS`), the trajectory's digest, the CPU target of
#: the process that ran it, the plug-in's module digest and the command replaying it.
ROW_KEYS = ("controller", "episode_id", "family", "tier", "robot", "seed", "split", "t_ref",
            "score", *METRIC_KEYS, "trajectory_sha256", "determinism", "module_sha256",
            "command")



@dataclass(frozen=True)
class Job(Task):
    """One episode under one controller, as a worker runs it.

    ``text`` is the episode's scenario document (YAML); ``index`` numbers the jobs of this
    invocation; the rest says who runs it and how it is judged.
    """

    suite: str = ""
    controller: str = ""
    kind: str = "paper"
    target: str | None = None
    options: Mapping[str, Any] = field(default_factory=dict)
    policy: str | None = None
    module_sha256: str | None = None
    episode_id: str = ""
    family: str = ""
    tier: str = ""
    robot: str = ""
    split: str = ""
    tolerance: float = 0.0
    time_limit: float = 0.0
    judge_after: float | None = None
    healthy: tuple[int, ...] | None = None
    t_ref: float = 0.0


def export_path(label: str, episode_id: str) -> str:
    """Where ``rectform benchmark --export DIR`` writes an episode under a controller,
    relative to DIR (a plug-in's ``:`` becomes ``.``, a valid folder name anywhere)."""
    return f"{label.replace(':', '.')}/{episode_id}.yaml"


def make_jobs(entrants: Sequence[Entrant], episodes: Sequence[Episode],
              done: Mapping[tuple[str, str], Mapping[str, Any]]) -> list[Job]:
    """Every entrant on every episode not in ``done`` (by controller and episode id)."""
    jobs: list[Job] = []
    for who in entrants:
        for ep in episodes:
            if (who.label, ep.episode_id) in done:
                continue
            jobs.append(Job(scenario_text(ep.document), f"<{ep.document['name']}>", len(jobs),
                            ep.seed, ep.suite, who.label, who.kind, who.target, dict(who.options),
                            who.policy, who.module_sha256, ep.episode_id, ep.family, ep.tier,
                            ep.robot, ep.split, ep.tolerance, ep.time_limit, ep.judge_after,
                            ep.healthy, ep.t_ref))
    return jobs


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """The parent validated the episodes; their prediction warnings concern the contender."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScenarioWarning)
        yield


def _run_policy(setup: Setup, target: str) -> Result:
    """An episode under a PettingZoo policy (one agent's observation -> its action),
    stepped through :func:`sim.env.parallel_env` to the end, contacts judged as in any run."""
    from sim.env import parallel_env

    policy = resolve_policy(target)
    env = parallel_env(setup, terminate_on="never")
    obs, _ = env.reset()
    while env.agents:
        obs, *_ = env.step({a: policy(obs[a]) for a in env.agents})
    return env.simulation.result()


def replay(job: Job) -> Result:
    """The run of ``job``'s episode under its controller (what a worker and ``--verify``
    do)."""
    from sim.pipeline.runner import run

    with _quiet():
        scenario = loads(job.text, job.source)
        if job.policy is not None:
            return _run_policy(scenario.build(), job.policy)
        return run(scenario.with_controller(job.kind, job.target, dict(job.options)).build())


def episode_row(job: Job, metrics: Mapping[str, Any], digest: str | None,
                determinism: Mapping[str, Any] | None) -> dict[str, Any]:
    """The ``episodes.jsonl`` row of ``job`` from its metrics (its score computed here)."""
    command = None if job.policy is not None else (
        f"rectform benchmark --suite {job.suite} --controllers {job.controller} --families "
        f"{job.family} --tiers {job.tier} --robots {job.robot} --seeds {job.seed} --export "
        f"episodes && rectform run episodes/{export_path(job.controller, job.episode_id)} "
        "--no-video")
    return {"controller": job.controller, "episode_id": job.episode_id, "family": job.family,
            "tier": job.tier, "robot": job.robot, "seed": job.seed, "split": job.split,
            "t_ref": job.t_ref,
            "score": episode_score(bool(metrics["success"]), metrics["time_to_form"],
                                   job.t_ref),
            **{k: metrics[k] for k in METRIC_KEYS}, "trajectory_sha256": digest,
            "determinism": None if determinism is None else dict(determinism),
            "module_sha256": job.module_sha256, "command": command}


def work(task: Task) -> dict[str, Any]:
    """What a worker does with a :class:`Job`: run it and return its row. Whatever the run
    raises, and a run that stopped early (a controller's NaN or wrongly shaped command),
    makes an ``error`` row with the reason, a scenario check the controller's block fails an
    :data:`INAPPLICABLE` one; only KeyboardInterrupt propagates."""
    if not isinstance(task, Job):
        raise TypeError(f"benchmark work needs a Job, got {type(task).__name__}")

    def simulate() -> dict[str, Any]:
        res = replay(task)
        m = episode_metrics(res.summary, res.trajectory, tolerance=task.tolerance,
                            time_limit=task.time_limit, healthy=task.healthy,
                            judge_after=task.judge_after)
        if m["status"] != "completed":
            m = error_metrics("error", f"run {m['status']}: {m['reason']}", m["wall_time"])
        return episode_row(task, m, res.summary["trajectory_sha256"],
                           res.summary["platform"].get("determinism"))

    got = guarded_row(task.index, task.seed, simulate)
    if "episode_id" in got:
        return got
    # A start the controller refuses by a limit it states (ORCA's discs overlapping at the
    # start) is a failure of the controller there, scored 0, not an error of the run.
    status = INAPPLICABLE if got["status"] == INAPPLICABLE else "error"
    return failed(task, got["reason"], got["wall_time"], status)


def failed(job: Job, reason: str, wall_time: float = 0.0,
           status: str = "error") -> dict[str, Any]:
    """The row of a job whose run gave no result: ``error``, or :data:`INAPPLICABLE`."""
    return episode_row(job, error_metrics(status, reason, wall_time), None, state())


# --------------------------------------------------------------------------------------
# episodes.jsonl and its resume
# --------------------------------------------------------------------------------------


def read_episode_rows(path: Path) -> tuple[dict[tuple[str, str], dict[str, Any]], int]:
    """The rows of an ``episodes.jsonl`` by (controller, episode id), and the number of
    damaged, truncated or duplicated lines ignored (:func:`sim.batch.rows.read_keyed`)."""
    return read_keyed(path, lambda obj: (str(obj["controller"]), str(obj["episode_id"])),
                      lambda obj: isinstance(obj, dict) and all(k in obj for k in ROW_KEYS))


def _meta(suite: Suite) -> dict[str, Any]:
    return {"suite": suite.name, "version": suite.version,
            "manifest_sha256": suite.manifest_sha256}


def _resume(out: Path, suite: Suite, entrants: Sequence[Entrant],
            log: Callable[[str], None]) -> dict[tuple[str, str], dict[str, Any]]:
    """The rows ``out`` already holds for this suite (refusing another suite's folder),
    without those of a plug-in whose module changed since."""
    if out.exists() and not out.is_dir():
        raise BenchmarkError(f"--out {out}: exists and is not a folder")
    meta_path = out / META_FILE
    if meta_path.exists():
        try:
            old = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise BenchmarkError(f"{meta_path}: unreadable ({exc}); remove it or use another "
                                 "--out") from None
        if old != _meta(suite):
            raise BenchmarkError(
                f"--out {out} holds episodes of {old.get('suite')} (manifest "
                f"{str(old.get('manifest_sha256'))[:12]}), not of {suite.name} (manifest "
                f"{suite.manifest_sha256[:12]}); use another --out or remove the folder")
    rows, dropped = read_episode_rows(out / ROWS_FILE)
    sha = {e.label: e.module_sha256 for e in entrants}
    stale = [k for k, r in rows.items() if k[0] in sha and r["module_sha256"] != sha[k[0]]]
    if dropped or stale:
        if stale:
            log(f"note: {len(stale)} episode(s) of a plug-in whose module changed are run "
                "again")
        if dropped:
            log(f"note: {out / ROWS_FILE}: ignored {dropped} damaged line(s); those episodes "
                "are run again")
        for k in stale:
            del rows[k]
        rewrite_rows(out / ROWS_FILE, list(rows.values()), ROW_KEYS)
    return rows


def run_benchmark(suite: Suite, entrants: Sequence[Entrant], episodes: Sequence[Episode],
                  out: Path, *, workers: int | None = None, scheduler: str | None = None,
                  progress: bool = False, log: Callable[[str], None] = print
                  ) -> list[dict[str, Any]]:
    """Run what ``out`` lacks of ``entrants`` x ``episodes``; every selected row, in the
    order entrant, episode.

    Raises
    ------
    BenchmarkError
        ``out`` holds another suite's episodes, or is a file.
    sim.batch.errors.BatchInterrupted
        Ctrl-C; every finished row is in ``out/episodes.jsonl``.
    sim.batch.errors.BatchAborted
        The backend lost runs.
    """
    rows = _resume(out, suite, entrants, log)
    out.mkdir(parents=True, exist_ok=True)
    if not (out / META_FILE).exists():
        with atomic_path(out / META_FILE) as tmp:
            tmp.write_text(json.dumps(_meta(suite), indent=2) + "\n", encoding="utf-8")
    jobs = make_jobs(entrants, episodes, rows)
    total = len(entrants) * len(episodes)
    if jobs:
        log(f"{len(jobs)} of {total} episodes to run ({total - len(jobs)} done in {out})")
        _execute(jobs, rows, out, total, workers, scheduler, progress)
    return [rows[(e.label, ep.episode_id)] for e in entrants for ep in episodes]


def _execute(jobs: Sequence[Job], rows: dict[tuple[str, str], dict[str, Any]], out: Path,
             total: int, workers: int | None, scheduler: str | None, progress: bool) -> None:
    bar = progress_bar(progress, total, total - len(jobs), "benchmark")
    if bar is not None:
        bar.unit = "episode"
    writer = RowWriter(out / ROWS_FILE, ROW_KEYS)
    by_index = {j.index: j for j in jobs}
    finished = 0

    def on_row(row: dict[str, Any]) -> None:
        nonlocal finished
        if "episode_id" not in row:  # the backend's row of a worker that died
            row = failed(by_index[int(row["index"])], str(row["reason"]))
        writer.write(row)
        rows[(row["controller"], row["episode_id"])] = row
        finished += 1
        if bar is not None:
            bar.set_postfix(left=len(jobs) - finished, refresh=False)
            bar.update(1)

    backend = make_backend(scheduler, workers, len(jobs), job=work)
    clean = False
    try:
        execute(backend, jobs, on_row)
        clean = True
    except KeyboardInterrupt:
        raise BatchInterrupted(out / ROWS_FILE, total - len(jobs) + finished, total) from None
    finally:
        backend.close(kill=not clean)
        writer.close()
        if bar is not None:
            bar.close()

