"""Monte-Carlo sweeps: many seeded runs of one scenario, locally or on a Dask cluster.

``rectform sweep FILE --runs N`` runs the scenario ``N`` times, run ``k`` with the seed
:func:`run_seed` ``(scenario seed, k)``, so ``rectform run FILE --seed S`` replays any run
exactly. docs/sweeps.md describes the whole; the modules, in the order a sweep uses them:

``api``
    :func:`sweep`: check the input, plan the runs (resuming an earlier sweep), execute,
    report.
``task``
    One run as a worker executes it (:func:`run_task`) and the task list.
``rows``
    The ``runs.jsonl`` rows (:func:`row_from_summary`, :func:`failed_row`), reading and
    appending them, and the checks that let a rerun resume.
``backends``, ``execute``
    Where the runs execute (a local process pool, a Dask cluster) and the task loop that
    keeps it busy, records each row, survives dead workers and handles Ctrl-C.
``stats``, ``explain``, ``report``, ``plot``
    Wilson intervals, distributions and quantile bins; the outcome rates against each drawn
    parameter and the theorem check of docs/paper.md §4; ``sweep.json`` and the printed
    table (:class:`SweepReport`); ``sweep.png``.
``cli``
    :func:`main`, behind ``rectform sweep``.
"""

from __future__ import annotations

from sim.sweep.api import sweep
from sim.sweep.cli import main
from sim.sweep.errors import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_INVALID,
    EXIT_OK,
    SweepAborted,
    SweepError,
    SweepInterrupted,
)
from sim.sweep.report import DEFAULT_FORMATION_TOLERANCE, SweepReport, replay_command
from sim.sweep.rows import ROW_KEYS, failed_row, read_rows, row_from_summary, run_seed
from sim.sweep.stats import distribution, wilson
from sim.sweep.task import run_task

__all__ = [
    "DEFAULT_FORMATION_TOLERANCE",
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_INVALID",
    "EXIT_OK",
    "ROW_KEYS",
    "SweepAborted",
    "SweepError",
    "SweepInterrupted",
    "SweepReport",
    "distribution",
    "failed_row",
    "main",
    "read_rows",
    "replay_command",
    "row_from_summary",
    "run_seed",
    "run_task",
    "sweep",
    "wilson",
]
