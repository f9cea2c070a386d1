"""The formation-control benchmark: versioned suites of seeded, validated episodes
(docs/benchmark.md).

``suite`` holds the manifest, its hash and seeds and the episodes; ``families`` the
seeded generators; ``validation`` what a draw must satisfy; ``reference`` the run that
gives the score its T_ref (the formation law alone, contacts disabled).
"""

from __future__ import annotations

from sim.benchmark.errors import SuiteError
from sim.benchmark.reference import reference_document, run_reference
from sim.benchmark.suite import SUITES, Episode, Suite, episodes, export, load_suite

__all__ = ["SUITES", "Episode", "Suite", "SuiteError", "episodes", "export", "load_suite",
           "reference_document", "run_reference"]
