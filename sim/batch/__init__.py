"""The batch layer: many runs planned as tasks, executed on a local process pool or a Dask
cluster, each giving one row. Sweeps (:mod:`sim.sweep`), comparisons (:mod:`sim.compare`),
robustness curves (:mod:`sim.robustness`), the certificates' negative controls
(:mod:`sim.certificates`) and the diagnostics measurement (``tools/diagnostics.py``)
all plan onto it. The modules, in the order a batch uses them:

``task``
    :class:`~sim.batch.task.Task` (what a worker needs for one run), the seeded run of a
    scenario (:func:`~sim.batch.task.run_task`), and :func:`~sim.batch.task.guarded_row`,
    which turns any job's exception into a failed row.
``rows``
    The rows (:func:`~sim.batch.rows.row_from_summary`, :func:`~sim.batch.rows.failed_row`),
    ``runs.jsonl`` (appended as rows finish, read back tolerating a damaged line) and the
    checks that let a rerun resume.
``backends``, ``execute``
    Where the tasks run (:func:`~sim.batch.backends.make_backend`: a local pool or a Dask
    scheduler) and the loop that keeps the backend busy, records each row, survives dead
    workers and handles Ctrl-C.
``stats``
    Wilson intervals, distributions and quantile bins of rows.
``errors``, ``cli``
    What a batch can end with, and :func:`~sim.batch.cli.run_command`, which every batch
    command ends through (one message and :class:`~sim.core.errors.ExitCode` per outcome).
``worker``
    ``rectform worker SCHEDULER`` and the Dask preload: workers whose processes run at the
    baseline CPU target, so that a cluster's rows are the local pool's bit for bit.
"""
