"""The formation-control benchmark: versioned suites of seeded, validated episodes
(docs/benchmark.md).

``suite`` holds the manifest, its hash and seeds and the episodes; ``families`` the
seeded generators; ``validation`` what a draw must satisfy; ``reference`` the run that
gives the score its T_ref (the formation law alone, contacts disabled). ``contenders``
names what is scored (built-ins, plug-ins, PettingZoo policies); ``runner`` runs the
episodes on the batch layer into ``episodes.jsonl``; ``metrics`` and ``score`` turn a run
into a row and rows into a score; ``leaderboard`` writes the tables, the gate and JUnit;
``verify`` checks a leaderboard against its rows and reruns; ``plot`` draws its figure;
``cli`` is ``rectform benchmark``.

The package imports nothing itself, so ``rectform --help`` can build the benchmark's
arguments (:mod:`~sim.benchmark.cli`) without loading the simulator; import from the
modules (``from sim.benchmark.suite import load_suite``).
"""
