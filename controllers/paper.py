"""The paper's law behind the controller protocol: ``paper`` (eq. 3/6) and ``nominal`` (eq. 4).

:class:`PaperController` wraps :class:`~controllers.composite.CompositeController` and hands
it the observation's distances: its accelerations are bit for bit those of
``CompositeController.step`` on the same poses. :class:`NominalController` is the same law
with the avoidance and maintenance terms switched off, a baseline with no safety term.
Pure numpy + scipy: no simulator imports.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from controllers.composite import CompositeController, Diagnostics, SafetyGains
from controllers.formation import Heard
from controllers.protocol import Controller, EntryRule, Observation, Report, Task, safety_counts

__all__ = ["NominalController", "PaperController"]


class PaperController(Controller):
    """Eq. (3)/(6): formation (eq. 4), avoidance (eq. 5), maintenance (eq. 7).

    The scenario's ``gains`` decide which terms act. No options (``engine`` is the
    simulator's choice of implementation, not a scenario option). :attr:`Report.detail` is
    the composite law's :class:`~controllers.composite.Diagnostics`; ``counts`` holds
    ``avoid_violations`` and ``maint_violations`` as the law counts them.

    Messages: ``p_tilde`` and ``v_tilde`` (eq. 4's auxiliary states). The law reads its
    neighbours' from ``Observation.inbox`` and the relative positions from
    ``Observation.sensed``, as they arrived (``controllers.formation.LocalAgent`` is the
    per-agent form).
    """

    safety = True

    def __init__(self, *, engine: type[CompositeController] = CompositeController) -> None:
        """``engine`` computes the law: the numpy reference, or a subclass with the same
        outputs (``controllers.kernels.CompiledController``)."""
        self.engine = engine
        self.law: CompositeController | None = None
        self.gains: SafetyGains | None = None  # as the law applies them (reset)

    def reset(self, task: Task) -> None:
        g = task.gains if self.safety else replace(task.gains, avoidance=False,
                                                   maintenance=False)
        self.law = self.engine(
            task.law, g, task.lengths, task.widths, task.obstacles, task.links,
            report_radius=task.report_radius, leader_kp=task.leader_kp,
            leader_kd=task.leader_kd)
        self.law.reset(task.p_tilde0, task.v_tilde0)
        self.gains = g
        # the channel row (i, j) = "i hears j" of each message eq. (4) uses
        n, chan = task.n, task.channels
        keys = chan[:, 0] * n + chan[:, 1]
        sens, comm = task.law.sensing, task.law.comm
        self._p_rows = np.searchsorted(keys, sens[:, 1] * n + sens[:, 0])  # j hears p~_i
        self._v_rows = np.searchsorted(keys, comm[:, 0] * n + comm[:, 1])  # i hears v~_j

    def entry_rule(self) -> EntryRule | None:
        """Where eq. (5) acts: the closing speed at ``R_a`` above which ``mu3`` cannot stop
        the pair before ``r_a`` (:func:`~controllers.avoidance.mu3_bound`, inverted)."""
        g = self.gains
        if g is None or not g.avoidance:
            return None
        speed = 2.0 * float(np.sqrt(g.mu3 * (g.R_a - g.r_a)))
        return EntryRule("entry_speed_above_mu3", g.R_a, speed, speed)

    def _composite(self) -> CompositeController:
        if self.law is None:
            raise RuntimeError(f"{type(self).__name__}.reset(task) must come before step()")
        return self.law

    def broadcast(self) -> dict[str, NDArray[np.complex128]]:
        """``p_tilde`` and ``v_tilde``: the law's own arrays (step() updates them)."""
        law = self._composite()
        return {"p_tilde": law.p_tilde, "v_tilde": law.v_tilde}

    def control(self, obs: Observation) -> tuple[NDArray[np.complex128], Diagnostics]:
        """The law's accelerations and diagnostics; advances p~ and v~ by ``obs.dt``."""
        law = self._composite()
        try:
            pt, vt = obs.inbox["p_tilde"], obs.inbox["v_tilde"]
        except KeyError as exc:
            raise ValueError(f"{type(self).__name__} reads its neighbours' p~ and v~ from "
                             f"Observation.inbox, which has no {exc}: observe with the "
                             "messages of broadcast()") from None
        heard = Heard(obs.sensed, pt[self._p_rows], vt[self._v_rows])
        return law.control(obs.near, obs.p, obs.v, obs.dt, obs.leader_ref, heard)

    def step(self, obs: Observation) -> tuple[NDArray[np.complex128], Report]:
        a, diag = self.control(obs)
        counts = {"avoid_violations": diag.avoid_violations,
                  "maint_violations": diag.maint_violations}
        return a, Report(active=diag.avoid_active, counts=counts, detail=diag)


class NominalController(PaperController):
    """Eq. (4) alone (leaders track their references): no avoidance, no maintenance.

    No options. ``counts`` holds ``avoid_violations`` and ``maint_violations`` measured
    on the observation (:func:`~controllers.protocol.safety_counts`), so that they compare
    with the paper's; :attr:`Report.detail` is the law's ``Diagnostics``.
    """

    safety = False

    def step(self, obs: Observation) -> tuple[NDArray[np.complex128], Report]:
        a, diag = self.control(obs)
        gains = self._composite().gains
        return a, Report(active=np.zeros(len(a), bool), counts=safety_counts(obs.near, gains),
                         detail=diag)
