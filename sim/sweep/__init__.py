"""Monte-Carlo sweeps: many seeded runs of one scenario, locally or on a Dask cluster.

``rectform sweep FILE --runs N`` runs the scenario ``N`` times, run ``k`` with the seed
:func:`run_seed` ``(scenario seed, k)``, so ``rectform run FILE --seed S`` replays any run
exactly. docs/sweeps.md describes the whole. The runs go through the batch layer
(:mod:`sim.batch`: tasks, rows, backends, the task loop, statistics); the modules here are
what only a sweep has:

``api``
    :func:`sweep`: check the input, plan the runs (resuming an earlier sweep), execute,
    report.
``explain``, ``report``, ``plot``
    The outcome rates against each drawn parameter and the theorem check of
    docs/paper.md §4; ``sweep.json`` and the printed table (:class:`SweepReport`);
    ``sweep.png``.
``cli``
    :func:`main`, behind ``rectform sweep``.

The error and exit-code names below are those of the batch layer and
:class:`sim.core.errors.ExitCode`, under the names scripts using sweeps know.
"""

from __future__ import annotations

from sim.batch.errors import BatchAborted as SweepAborted
from sim.batch.errors import BatchError as SweepError
from sim.batch.errors import BatchInterrupted as SweepInterrupted
from sim.batch.rows import ROW_KEYS, failed_row, read_rows, row_from_summary, run_seed
from sim.batch.stats import distribution, wilson
from sim.batch.task import run_task
from sim.core.errors import ExitCode
from sim.sweep.api import sweep
from sim.sweep.cli import main
from sim.sweep.report import DEFAULT_FORMATION_TOLERANCE, SweepReport, replay_command

EXIT_OK, EXIT_FAILED = ExitCode.OK, ExitCode.FAILED
EXIT_INVALID, EXIT_INTERRUPTED = ExitCode.INVALID, ExitCode.INTERRUPTED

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
