"""What a run leaves behind: the per-step metrics (``metrics``, compiled in ``tally``),
``summary.json`` (``summary``), the :class:`~sim.record.results.Result` and its files
(``results``), and atomic writes (``io``)."""
