"""``rectform benchmark --verify DIR``: is this leaderboard what its episodes give?

Four checks, each naming what differs:

1. every row's score is made again from its own metrics (and its success from its
   outcome), so an edited score or success shows on its row;
2. the whole leaderboard is made again from the rows (:func:`sim.benchmark.leaderboard.build`)
   and compared key by key with ``leaderboard.json``; each controller's ``rows_sha256``
   shows any edit of its rows (a metric, a digest, a missing or added row);
3. the suite's manifest hash and each plug-in's module SHA-256 are those recorded;
4. a seeded sample of episodes is run again here and must give the recorded trajectory
   digest and metrics bit for bit. That holds only on the toolchain that made them: when
   the recorded versions or CPU target differ from this one's, the sample is not run and
   the verdict reads "toolchain differs", naming what.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sim.benchmark.contenders import BenchmarkError, Entrant, module_sha256
from sim.benchmark.errors import SuiteError
from sim.benchmark.leaderboard import LEADERBOARD_FILE, build
from sim.benchmark.metrics import METRIC_KEYS
from sim.benchmark.runner import ROWS_FILE, Job, make_jobs, read_episode_rows, work
from sim.benchmark.score import episode_score
from sim.benchmark.suite import episodes, load_suite
from sim.core.provenance import RESULT_PACKAGES, provenance

__all__ = ["SAMPLE", "SAMPLE_SEED", "Verdict", "diff", "toolchain_differences", "verify"]

#: Episodes rerun by default, and the seed that picks them.
SAMPLE, SAMPLE_SEED = 4, 0
#: Metrics a rerun must reproduce exactly (all but the machine's wall time).
_RERUN_KEYS = ("score", *(k for k in METRIC_KEYS if k != "wall_time"), "trajectory_sha256")


@dataclass
class Verdict:
    """What ``--verify`` found: ``problems`` (each names what differs), ``toolchain``
    (how this toolchain differs from the recorded one; the sample is then not rerun) and
    ``rerun`` (the episodes run again)."""

    problems: list[str] = field(default_factory=list)
    toolchain: list[str] = field(default_factory=list)
    rerun: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems and not self.toolchain


def _show(x: Any) -> str:
    return json.dumps(x)[:80]


def diff(recorded: Any, made: Any, path: str = "") -> list[str]:
    """Each key path at which ``recorded`` and ``made`` (JSON values) differ."""
    if isinstance(recorded, Mapping) and isinstance(made, Mapping):
        out = []
        for k in list(recorded) + [k for k in made if k not in recorded]:
            where = f"{path}.{k}" if path else str(k)
            if k not in made:
                out.append(f"{where}: recorded, but the rows give none")
            elif k not in recorded:
                out.append(f"{where}: missing, the rows give {_show(made[k])}")
            else:
                out.extend(diff(recorded[k], made[k], where))
        return out
    if isinstance(recorded, list) and isinstance(made, list) and len(recorded) == len(made):
        return [d for k, (a, b) in enumerate(zip(recorded, made, strict=True))
                for d in diff(a, b, f"{path}[{k}]")]
    if recorded != made:
        return [f"{path}: {_show(recorded)} recorded, {_show(made)} from the rows"]
    return []


def toolchain_differences(recorded: Mapping[str, Any]) -> list[str]:
    """How this process's result packages and CPU target differ from ``recorded`` (a
    leaderboard's ``rectform`` block); empty when they agree."""
    here = provenance()
    out = []
    for pkg in ("python", *RESULT_PACKAGES):
        a, b = recorded["versions"].get(pkg), here["versions"].get(pkg)
        if a != b:
            out.append(f"{pkg} {a} recorded, {b} here")
    for key in ("system", "machine"):
        a, b = recorded["platform"].get(key), here["platform"].get(key)
        if a != b:
            out.append(f"platform {key} {a} recorded, {b} here")
    a, b = recorded["platform"].get("determinism"), here["platform"].get("determinism")
    if a != b:
        out.append(f"CPU target {_show(a)} recorded, {_show(b)} here")
    return out


def _row_problems(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Rows whose score or success is not what their own metrics give."""
    out = []
    for r in rows:
        who = f"row {r['controller']} {r['episode_id']}"
        ran = r["status"] == "completed"
        success = bool(ran and r["formed"] and r["contacts"] == 0 and r["links_lost"] == 0)
        if r["success"] is not success:
            out.append(f"{who}: success {r['success']} recorded, {success} from its "
                       "metrics")
        score = episode_score(success, r["time_to_form"], float(r["t_ref"]))
        if not (isinstance(r["score"], float | int) and r["score"] == score):
            out.append(f"{who}: score {r['score']} recorded, {score} from its metrics")
    return out


def _plugins(records: Mapping[str, Mapping[str, Any]]) -> list[str]:
    out = []
    for label, rec in records.items():
        sha = rec.get("module_sha256")
        if sha is None:
            continue
        try:
            now = module_sha256(str(rec.get("policy") or rec["target"]))
        except BenchmarkError as exc:
            out.append(f"plug-in {label}: {exc}")
            continue
        if now != sha:
            out.append(f"plug-in {label}: module SHA-256 {sha[:12]} recorded, {now[:12]} "
                       "here (the module changed)")
    return out


def _floats_equal(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


def _rerun(data: Mapping[str, Any], rows: Sequence[Mapping[str, Any]], sample: int,
           seed: int, max_wall: float | None,
           log: Callable[[str], None]) -> tuple[list[str], list[str]]:
    """Run a seeded sample of the rows again (among those that ran within ``max_wall``
    seconds, when given); what differs, and the episodes rerun."""
    order = sorted((r for r in rows if max_wall is None
                    or (r["wall_time"] is not None and r["wall_time"] <= max_wall)),
                   key=lambda r: (str(r["controller"]), str(r["episode_id"])))
    if not order or sample <= 0:
        return [], []
    rng = np.random.default_rng(seed)
    picked = [order[int(k)] for k in sorted(rng.choice(len(order), min(sample, len(order)),
                                                       replace=False))]
    suite = load_suite(str(data["suite"]["name"]))
    records = data["controllers"]
    problems, done = [], []
    for r in picked:
        eps = episodes(suite, families=[r["family"]], tiers=[r["tier"]], robots=[r["robot"]],
                       seeds=[int(r["seed"])])
        eps = [e for e in eps if e.episode_id == r["episode_id"]]
        if not eps:
            problems.append(f"row {r['controller']} {r['episode_id']}: no such episode in "
                            f"{suite.name}")
            continue
        who = Entrant.from_record(r["controller"], records[r["controller"]]["controller"])
        job: Job = make_jobs([who], eps, {})[0]
        log(f"rerunning {r['controller']} {r['episode_id']}")
        again = work(job)
        done.append(f"{r['controller']} {r['episode_id']}")
        for key in _RERUN_KEYS:
            if not _floats_equal(r[key], again[key]):
                problems.append(f"row {r['controller']} {r['episode_id']}: {key} "
                                f"{_show(r[key])} recorded, the rerun gives "
                                f"{_show(again[key])}")
    return problems, done


def verify(folder: Path, *, sample: int = SAMPLE, seed: int = SAMPLE_SEED,
           max_wall: float | None = None, log: Callable[[str], None] = print) -> Verdict:
    """Check the benchmark in ``folder`` (``leaderboard.json`` and ``episodes.jsonl``).

    ``sample`` episodes, drawn with ``seed``, are rerun; ``max_wall`` (s) restricts the draw
    to episodes that ran within it (CI's time budget).

    Raises
    ------
    BenchmarkError
        The folder lacks a readable leaderboard or rows.
    """
    lb_path, rows_path = folder / LEADERBOARD_FILE, folder / ROWS_FILE
    try:
        data = json.loads(lb_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise BenchmarkError(f"--verify {folder}: cannot read {lb_path.name} ({exc}); "
                             "allowed: the --out folder of rectform benchmark") from None
    if not rows_path.exists():
        raise BenchmarkError(f"--verify {folder}: no {ROWS_FILE}; allowed: the --out folder "
                             "of rectform benchmark")
    by_key, dropped = read_episode_rows(rows_path)
    rows = list(by_key.values())
    v = Verdict()
    if dropped:
        v.problems.append(f"{ROWS_FILE}: {dropped} damaged, incomplete or duplicated line(s)")
    v.problems += _row_problems(rows)
    records = {label: e["controller"] for label, e in data["controllers"].items()}
    made = build(data["suite"], data["selection"], records, rows)
    v.problems += [f"leaderboard: {d}" for d in diff(data["controllers"], made["controllers"],
                                                      "controllers")]
    try:
        suite = load_suite(str(data["suite"]["name"]))
    except SuiteError as exc:
        v.problems.append(str(exc))
        return v
    if suite.manifest_sha256 != data["suite"]["manifest_sha256"]:
        v.problems.append(f"suite {suite.name}: manifest {data['suite']['manifest_sha256'][:12]}"
                          f" recorded, {suite.manifest_sha256[:12]} here")
        return v
    v.problems += _plugins(records)
    v.toolchain = toolchain_differences(data["rectform"])
    if not v.toolchain:
        problems, v.rerun = _rerun(data, rows, sample, seed, max_wall, log)
        v.problems += problems
    return v
