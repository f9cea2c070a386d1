"""Certificates and their negative controls (``rectform run --controls``).

A scenario *certifies* ``collision_free: true`` or ``connectivity_maintained: true`` when
its ``expect:`` block claims it. A pass is evidence only when the same scenario without
the term the certificate relies on fails it, so each certificate has controls:

- ``collision_free``: the avoidance term off (``gains.avoidance: false``), broken by any
  pymunk contact; where obstacles stand, a second control switches off only the
  agent-obstacle terms (``gains.obstacle_avoidance: false``), broken by an agent-obstacle
  contact;
- ``connectivity_maintained``: the maintenance term off (``gains.maintenance: false``),
  broken by a link lost (a link at R_m or beyond).

Under the ``cbf`` controller the control of both is the ``nominal`` controller (the same
law without the filter); the ``nominal`` controller and Python controllers have no term
to switch off, so their certificates have no control and do not discriminate.

The scenario and every control run from the same :data:`RUNS` perturbed starts: the
scenario's ``randomize:`` block is replaced by :data:`PERTURBATION` (initial positions and
headings), drawn from the seeds :func:`sim.batch.rows.run_seed` ``(seed, k)``. A certificate
*discriminates* when the scenario keeps it in all :data:`RUNS` runs and each of its
controls breaks it in at least :data:`BREAKS` of them. The runs go to the batch layer's
process pool (:mod:`sim.batch`).

Modules: :mod:`~sim.certificates.verdict` (the rule, its constants and the lines that
report it: plain dicts, light to import) and :mod:`~sim.certificates.runs` (the controls
of a scenario and their runs).
"""
