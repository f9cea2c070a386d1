"""One scenario under several controllers: ``rectform compare FILE --controllers ...``.

The same scenario and seeds (with ``--runs``, the sweep's seeded perturbations of its
``randomize:`` block) under each controller, in the same pymunk world with the same audit
and metrics (docs/comparison.md). The modules, in the order a comparison uses them:

``contenders``
    The ``--controllers`` list, parsed and checked (:func:`parse_controllers`).
``runs``
    The jobs, on the sweep's process pool; what a worker does with one.
``metrics``
    What each run adds to its sweep row, the per-controller aggregate with Wilson
    intervals, the table, the exit rule.
``plot``, ``video``
    ``compare.png`` (clearance, formation error, |u| over time) and ``compare.mp4`` (one
    pane per controller, one camera, one clock).
``api``, ``cli``
    :func:`compare` and :func:`main` (behind ``rectform compare``).
``check``
    A controller held to the protocol before it is compared (``rectform check-controller``).
"""

from __future__ import annotations

from sim.compare.api import CompareReport, compare
from sim.compare.cli import main
from sim.compare.contenders import Contender, parse_controllers
from sim.compare.errors import CompareError

__all__ = ["CompareError", "CompareReport", "Contender", "compare", "main", "parse_controllers"]
