"""The rows of a sweep or comparison: one per run, built from its summary, kept in ``runs.jsonl``.

A row is appended, flushed and fsynced as its run finishes, so a killed sweep loses at most
the line it was writing. A rerun with the same output folder reads the rows back
(:func:`read_rows`), checks that they belong to the same scenario and seeds
(:func:`existing_rows`) and runs only the missing indices.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from sim.batch.errors import BatchError
from sim.core.io import atomic_path
from sim.core.summary import Summary
from sim.scenario import Scenario

K = TypeVar("K")

__all__ = ["META_FILE", "ROWS_FILE", "ROW_KEYS", "RowWriter", "commit_out", "digest",
           "drawn_values", "existing_rows", "failed_row", "outcomes", "read_keyed", "read_rows",
           "rewrite_rows", "row_from_summary", "run_seed", "unlimited", "unlimited_warning"]

#: Keys of a row of ``runs.jsonl``, in order: the outcome, then what explains it (the
#: parameters the ``randomize:`` block drew, the mu3 margin of docs/paper.md §4, the
#: predicted reachability of the formation and the stalls seen), then the CPU target of the
#: process that ran it (``determinism``, :func:`controllers.determinism.state`).
ROW_KEYS = ("index", "seed", "passed", "collision_free", "contacts", "min_clearance",
            "links_lost", "settle_time", "final_error", "wheel_saturation", "wall_time",
            "status", "reason",
            "drawn", "mu3", "mu3_needed", "mu3_met", "reachable", "stalls", "determinism")
#: The keys of :data:`ROW_KEYS` a run without a summary leaves None (``drawn`` aside).
_MARGIN_KEYS = ("mu3", "mu3_needed", "mu3_met", "reachable", "stalls")
ROWS_FILE, META_FILE = "runs.jsonl", "meta.json"
#: A test a row passes or fails (an outcome of its run).
Outcome = Callable[[Mapping[str, Any]], bool]


def run_seed(base: int, index: int) -> int:
    """The seed of run ``index`` of a sweep of a scenario whose seed is ``base``.

    Parameters
    ----------
    base : int
        The scenario's ``seed`` (``0 <= base < 2**63``).
    index : int
        Run index, ``>= 0``.

    Returns
    -------
    int
        ``int(SeedSequence([base, index]).generate_state(1)[0])``, in ``[0, 2**32)``:
        ``rectform run FILE --seed`` with it replays the run.
    """
    return int(np.random.SeedSequence([int(base), int(index)]).generate_state(1)[0])


def _finite(x: Any) -> float | None:
    """A float, or None for None / NaN / inf / the "inf" strings of summary.json."""
    if x is None or isinstance(x, str):
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _min_clearance(summary: Summary) -> float | None:
    """pymunk's (independent) minimum clearance over agent pairs and agent-obstacle pairs."""
    clr = summary["min_clearance"]
    vals = [_finite(clr[k]["pymunk"]) for k in ("agents", "obstacles")]
    found = [v for v in vals if v is not None]
    return min(found) if found else None


def _reason(summary: Summary) -> str | None:
    """The runner's reason or, for a completed run that failed, its failed expectations."""
    reason = summary.get("reason")
    if reason is None and not summary["passed"]:
        failed = [e for e in summary.get("expectations", []) if not e["passed"]]
        reason = "; ".join(f"expectation {e['name']} failed: expected {e['expected']}, "
                           f"observed {e['observed']}" for e in failed) or None
    return reason


def _wheel_saturation(summary: Summary) -> float | None:
    """The fraction of substeps with a robot's wheels at their limit, None without wheels."""
    wheels = (summary.get("dynamics") or {}).get("wheel_saturated")
    return None if wheels is None else _finite(wheels["fraction"])


def drawn_values(drawn: Mapping[str, Any] | None) -> dict[str, float | None]:
    """The draw as a row holds it: name -> float, sorted by name (None if not finite)."""
    return {str(k): _finite(v) for k, v in sorted((drawn or {}).items())}


def _margins(summary: Summary) -> dict[str, Any]:
    """What explains the outcome: mu3 against the mu3 the run's worst entry speed needed
    (collision-free needs mu3 > v_n^2 / (4 (R_a - r_a)), docs/paper.md §4), the predicted
    reachability and the number of stalls; None where the summary lacks it."""
    entry = summary.get("entry_speed") or {}
    mu3, needed = _finite(entry.get("mu3")), _finite(entry.get("mu3_bound"))
    prediction = summary.get("prediction") or {}
    kind = (prediction.get("grade") or {}).get("kind")
    reachable = None if kind is None else kind != "cannot_form"
    stalls = summary.get("stalls")
    return {
        "mu3": mu3,
        "mu3_needed": needed,
        "mu3_met": None if mu3 is None or needed is None else bool(mu3 > needed),
        "reachable": None if reachable is None else bool(reachable),
        "stalls": None if stalls is None else len(stalls),
    }


def row_from_summary(index: int, seed: int, summary: Summary) -> dict[str, Any]:
    """The ``runs.jsonl`` row of a run from its summary (live or read from summary.json).

    Parameters
    ----------
    index, seed : int
        Run index and seed.
    summary : Mapping
        :attr:`sim.pipeline.runner.Result.summary` or the parsed ``summary.json``.

    Returns
    -------
    dict
        Keys :data:`ROW_KEYS`. ``min_clearance`` is pymunk's minimum over agent pairs and
        agent-obstacle pairs (None when no pair came within the audit radius);
        ``reason`` is the runner's reason or, for a completed run that failed, its failed
        expectations; ``drawn`` is the summary's ``drawn``; ``mu3`` and ``mu3_needed`` are
        ``entry_speed.mu3`` and ``entry_speed.mu3_bound``, ``mu3_met`` whether the first
        exceeds the second; ``reachable`` is False when the prediction's grade is
        ``cannot_form``; ``stalls`` counts the summary's ``stalls``; ``determinism`` is the
        summary's ``platform.determinism``, the CPU target of the process that ran it (None
        when the summary lacks it). Non-finite numbers are None.
    """
    return {
        "index": int(index),
        "seed": int(seed),
        "passed": bool(summary["passed"]),
        "collision_free": bool(summary["collision_free"]),
        "contacts": int(summary["contact_count"]),
        "min_clearance": _min_clearance(summary),
        "links_lost": int(summary["links"]["lost"]),
        "settle_time": _finite(summary["formation"]["settle_time"]),
        "final_error": _finite(summary["formation"]["final_error"]),
        "wheel_saturation": _wheel_saturation(summary),
        "wall_time": float(summary["wall_time"]),
        "status": str(summary["status"]),
        "reason": _reason(summary),
        "drawn": drawn_values(summary.get("drawn")),
        **_margins(summary),
        "determinism": (summary.get("platform") or {}).get("determinism"),
    }


def failed_row(index: int, seed: int, status: str, reason: str, wall_time: float = 0.0,
               drawn: Mapping[str, float] | None = None,
               determinism: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The row of a run that produced no summary (it raised, was invalid or crashed).

    Parameters
    ----------
    index, seed : int
        Run index and seed.
    status : str
        ``"error"``, ``"invalid"``, ``"inapplicable"`` (the controller cannot run from
        this start: :class:`controllers.protocol.Inapplicable`) or ``"crashed"``.
    reason : str
        What happened.
    wall_time : float
        Seconds spent before the failure.
    drawn : Mapping, optional
        What the ``randomize:`` block drew for it, when that is known (``Setup.drawn``).
    determinism : Mapping, optional
        The CPU target of the process that ran it, when that is known (a crashed run's
        process is gone).

    Returns
    -------
    dict
        Keys :data:`ROW_KEYS`; ``passed`` and ``collision_free`` are False, metrics and
        margins None.
    """
    return {"index": int(index), "seed": int(seed), "passed": False, "collision_free": False,
            "contacts": None, "min_clearance": None, "links_lost": None, "settle_time": None,
            "final_error": None, "wheel_saturation": None, "wall_time": float(wall_time),
            "status": status, "reason": reason, "drawn": drawn_values(drawn),
            **dict.fromkeys(_MARGIN_KEYS),
            "determinism": None if determinism is None else dict(determinism)}


def unlimited(rows: Iterable[Mapping[str, Any]]) -> list[int]:
    """The indices of the rows whose process was not held to the baseline CPU target
    (``determinism.limited`` false): their numbers may differ in the last bits from the
    same run anywhere else. A row that does not know its process is not among them."""
    return sorted(int(r["index"]) for r in rows
                  if isinstance(r.get("determinism"), Mapping)
                  and r["determinism"].get("limited") is False)


def unlimited_warning(rows: Iterable[Mapping[str, Any]]) -> str | None:
    """The warning a batch gives when some of its rows are :func:`unlimited`; None if none."""
    rows = list(rows)
    found = unlimited(rows)
    if not found:
        return None
    shown = ", ".join(map(str, found[:10])) + (", ..." if len(found) > 10 else "")
    return (f"warning: {len(found)} of {len(rows)} runs ran in a process not held to the "
            f"baseline CPU target (runs {shown}): their numbers may differ in the last bits "
            "from rectform run --seed and from a local pool. Start Dask workers with "
            "'rectform worker SCHEDULER' (docs/sweeps.md), and leave RECTFORM_CPU_DISPATCH "
            "unset")


def outcomes(tolerance: float) -> dict[str, Outcome]:
    """The outcomes a sweep rates its runs by, each as the test a row passes.

    Parameters
    ----------
    tolerance : float
        Formation error below which a run counts as "formation reached".

    Returns
    -------
    dict of str to callable
        ``collision_free`` (pymunk saw no contact and the run completed),
        ``connectivity_kept`` (no link lost), ``formation_reached`` and ``passed`` (every
        expectation held). A run without a result fails every test.
    """
    return {
        "collision_free": lambda r: r["collision_free"] is True,
        "connectivity_kept": lambda r: r["links_lost"] == 0,
        "formation_reached": lambda r: r["final_error"] is not None
        and r["final_error"] < tolerance,
        "passed": lambda r: r["passed"] is True,
    }


# --------------------------------------------------------------------------------------
# runs.jsonl
# --------------------------------------------------------------------------------------


def _valid_row(obj: Any, keys: Sequence[str]) -> bool:
    return (isinstance(obj, dict) and all(k in obj for k in keys)
            and isinstance(obj["index"], int) and not isinstance(obj["index"], bool)
            and obj["index"] >= 0 and isinstance(obj["seed"], int)
            and ("drawn" not in keys or isinstance(obj["drawn"], dict)))


def read_keyed(path: str | os.PathLike[str], key: Callable[[dict[str, Any]], K],
               valid: Callable[[Any], bool]) -> tuple[dict[K, dict[str, Any]], int]:
    """Read a JSON-lines file of rows written one at a time (:class:`RowWriter`), tolerating
    a truncated or damaged line.

    Parameters
    ----------
    path : path
        The file (a missing file has no rows).
    key : callable
        A valid row's key (the first row of a key that appears twice is kept).
    valid : callable
        Whether a parsed line is a row.

    Returns
    -------
    rows : dict
        Valid rows by key.
    dropped : int
        Lines that were ignored: truncated (a line cut short by an interrupt), not JSON,
        not a row, or a duplicated key.
    """
    path = Path(path)
    if not path.exists():
        return {}, 0
    rows: dict[K, dict[str, Any]] = {}
    dropped = 0
    lines = path.read_bytes().split(b"\n")
    last = lines.pop()  # b"" when the file ends with a newline, else a truncated line
    dropped += bool(last.strip())
    for line in lines:
        if not line.strip():
            continue
        try:
            obj = json.loads(line)
        except (ValueError, UnicodeDecodeError):
            dropped += 1
            continue
        if not valid(obj) or key(obj) in rows:
            dropped += 1
            continue
        rows[key(obj)] = obj
    return rows, dropped


def read_rows(path: str | os.PathLike[str],
              keys: Sequence[str] = ROW_KEYS) -> tuple[dict[int, dict[str, Any]], int]:
    """The rows of a ``runs.jsonl`` by index (:func:`read_keyed`): those with every key of
    ``keys`` (default :data:`ROW_KEYS`; ``index`` and ``seed`` among them), and the number
    of lines ignored (e.g. a row written before a key of ``keys`` existed)."""
    return read_keyed(path, lambda obj: int(obj["index"]), lambda obj: _valid_row(obj, keys))


def _dumps(row: Mapping[str, Any], keys: Sequence[str] = ROW_KEYS) -> str:
    return json.dumps({k: row[k] for k in keys}, allow_nan=False)


def rewrite_rows(path: Path, rows: Iterable[Mapping[str, Any]],
                 keys: Sequence[str] = ROW_KEYS) -> None:
    """Replace ``path`` (atomically) by ``rows``: what a rerun does after
    :func:`read_rows` dropped damaged lines, so that new rows are appended to whole ones."""
    with atomic_path(path) as tmp:
        tmp.write_text("".join(_dumps(r, keys) + "\n" for r in rows), encoding="utf-8")


class RowWriter:
    """Appends rows to ``runs.jsonl``: one line each (its ``keys``, default
    :data:`ROW_KEYS`), flushed and fsynced."""

    def __init__(self, path: Path, keys: Sequence[str] = ROW_KEYS) -> None:
        self._f = path.open("a", encoding="utf-8")
        self._keys = tuple(keys)

    def write(self, row: Mapping[str, Any]) -> None:
        """Append one row and make it durable."""
        self._f.write(_dumps(row, self._keys) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        """Close the file."""
        self._f.close()


# --------------------------------------------------------------------------------------
# Resume
# --------------------------------------------------------------------------------------


def digest(scenario: Scenario) -> str:
    """SHA-256 of the validated scenario's content (``meta.json``'s ``scenario_sha256``)."""
    text = json.dumps(scenario.model_dump(mode="json", warnings=False), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _check_meta(out: Path, meta: Mapping[str, Any]) -> None:
    """Refuse an ``out`` whose ``meta.json`` names another scenario."""
    meta_path = out / META_FILE
    if not meta_path.exists():
        return
    try:
        old = json.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise BatchError(f"{meta_path}: unreadable ({exc}); remove it or use another "
                         "--out") from None
    if old.get("scenario_sha256") != meta["scenario_sha256"]:
        raise BatchError(
            f"{out} holds runs of a different scenario ({old.get('source')!r}, seed "
            f"{old.get('seed')}; the content differs from {meta['source']!r}, or was "
            "validated by another rectform version); use another --out or remove the folder")


def existing_rows(out: Path, meta: Mapping[str, Any],
                  base: int) -> tuple[dict[int, dict[str, Any]], int]:
    """Check (reading only) that ``out`` can hold this sweep.

    Parameters
    ----------
    out : pathlib.Path
        The output folder (it need not exist).
    meta : Mapping
        This sweep's ``meta.json`` content (``source``, ``scenario_sha256``, ...).
    base : int
        The scenario's seed: every row found must have its :func:`run_seed`.

    Returns
    -------
    rows : dict of int to dict
        The rows already done there, by index.
    dropped : int
        Damaged lines of its ``runs.jsonl`` (see :func:`read_rows`).

    Raises
    ------
    BatchError
        ``out`` is a file, holds another scenario's sweep, or rows of other seeds.
    """
    if out.exists() and not out.is_dir():
        raise BatchError(f"--out {out}: exists and is not a folder")
    _check_meta(out, meta)
    rows_path = out / ROWS_FILE
    try:
        rows, dropped = read_rows(rows_path)
    except OSError as exc:
        raise BatchError(f"{rows_path}: unreadable ({exc})") from None
    for k, r in rows.items():
        if r["seed"] != run_seed(base, k):
            raise BatchError(
                f"{rows_path}: run {k} has seed {r['seed']}, but this sweep gives it "
                f"{run_seed(base, k)} (another scenario seed?); use another --out")
    return rows, dropped


def commit_out(out: Path, meta: Mapping[str, Any], rows: Mapping[int, Mapping[str, Any]],
               dropped: int, log: Callable[[str], None]) -> None:
    """Write ``meta.json`` (first time) and drop the damaged lines of ``runs.jsonl``."""
    rows_path = out / ROWS_FILE
    if dropped:
        log(f"note: {rows_path}: ignored {dropped} truncated, damaged or incomplete line(s); "
            "those runs are done again")
        rewrite_rows(rows_path, sorted(rows.values(), key=lambda r: r["index"]))
    if not (out / META_FILE).exists():
        with atomic_path(out / META_FILE) as tmp:
            tmp.write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
