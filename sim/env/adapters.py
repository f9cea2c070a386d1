"""Controllers as policies of the environment.

:class:`ControllerPolicy` is centralized: it reads the fleet's :class:`Observation` and
asks a controller (the scenario's, by default) for every agent's acceleration, so that the
environment under it runs exactly what ``rectform run`` runs. :class:`LocalPaperPolicy` is
the paper's law computed by each agent from its own observation alone, the per-agent form
of :meth:`controllers.composite.CompositeController.control` (the building blocks are
``controllers``' own: :class:`~controllers.formation.LocalAgent` for eq. 4 and the barrier
derivatives of eq. 5 and 7); each agent carries its own p~ and v~.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

from controllers.avoidance import avoidance_control, dtheta_dd
from controllers.connectivity import dlambda_dd, maintenance_control
from controllers.formation import LocalAgent
from controllers.protocol import Controller, Observation
from controllers.registry import make_controller
from sim.env.parallel import RectformEnv
from sim.pipeline.step import checked_control

__all__ = ["ControllerPolicy", "LocalPaperPolicy"]

_Obs = Mapping[str, NDArray[np.float64]]


def _action(z: complex) -> NDArray[np.float64]:
    return np.array([z.real, z.imag])


class ControllerPolicy:
    """A controller driving every agent from the fleet's observation.

    Parameters
    ----------
    env : RectformEnv
        The environment (reset): its task and its agents' names.
    controller : Controller, optional
        Default: the scenario's ``controller:`` block, built as the simulation builds it
        (same engine). It reads the messages the scenario's controller broadcast: for the
        scenario's own controller, the two hold the same state step after step.
    """

    def __init__(self, env: RectformEnv, controller: Controller | None = None) -> None:
        spec = env.setup.controller
        self.controller = controller if controller is not None else make_controller(
            spec.kind, spec.target, spec.options, engine=env.simulation.engine.law)
        self.controller.reset(env.task)
        self.names = env.setup.names

    def __call__(self, obs: Observation, agents: list[str]) -> dict[str, NDArray[np.float64]]:
        """The actions of ``agents`` (the environment's live ones) for ``obs``."""
        a, _ = checked_control(obs.t, self.controller.step(obs), len(self.names),
                               type(self.controller).__name__)
        return {name: _action(a[i]) for i, name in enumerate(self.names) if name in agents}


class LocalPaperPolicy:
    """The paper's law (eq. 3/6), each agent from its own observation and its own p~, v~.

    It needs every agent pair within reach of the avoidance term in the observation
    (``max_neighbors >= n - 1`` is enough) and the messages ``p_tilde`` and ``v_tilde`` in
    the inbox (the scenario's controller broadcasts them: ``paper``, ``nominal``); the
    leaderless law only.

    Parameters
    ----------
    env : RectformEnv
        The environment (reset): the formation law each agent knows its part of, the gains,
        the control period, the layout of its observations.
    """

    def __init__(self, env: RectformEnv) -> None:
        task, layout = env.task, env.layout
        law = task.law
        if law.leaders.size:
            raise ValueError("LocalPaperPolicy: the scenario has leaders; allowed: a "
                             "leaderless formation")
        missing = {"p_tilde", "v_tilde"} - set(layout.messages)
        if missing:
            raise ValueError(f"LocalPaperPolicy: the inbox has no {sorted(missing)}; the "
                             "scenario's controller must broadcast p~ and v~ (paper, nominal)")
        self.gains, self.dt, self.names = task.gains, task.dt, env.setup.names
        self.agents = [LocalAgent.from_law(law, i) for i in range(law.n)]
        self.p_tilde = np.array(task.p_tilde0, complex)
        self.v_tilde = np.array(task.v_tilde0, complex)
        cols = layout.messages.index("p_tilde"), layout.messages.index("v_tilde")
        self._cols = 2 * cols[0], 2 * cols[1]
        n, chan, sens = law.n, task.channels, law.sensing
        # per agent i: the inbox rows of the p~ it weighs (the agents k that sense it,
        # weight conj(s_ki)) and of the v~ it averages (its communication neighbours)
        self._p_in, self._p_w, self._v_in = [], [], []
        for i, ag in enumerate(self.agents):
            senders = chan[layout.channel_rows[i], 1]
            rows = np.flatnonzero(sens[:, 1] == i)
            self._p_in.append(np.searchsorted(senders, sens[rows, 0]))
            self._p_w.append(law.s[rows].conj())
            self._v_in.append(np.searchsorted(senders, ag.heard))
        self._n = n

    def __call__(self, observations: Mapping[str, _Obs]) -> dict[str, NDArray[np.float64]]:
        """Each observed agent's action; advances its p~ and v~ by one control period."""
        return {name: _action(self._agent(self.names.index(name), obs))
                for name, obs in observations.items()}

    def _agent(self, i: int, obs: _Obs) -> complex:
        g, ag = self.gains, self.agents[i]
        v = complex(obs["velocity"][0], obs["velocity"][1])
        rel = _rows(obs["sensed"], obs["sensed_mask"])
        inbox = obs["inbox"][obs["inbox_mask"] > 0]
        cp, cv = self._cols
        heard_p = inbox[self._p_in[i], cp] + 1j * inbox[self._p_in[i], cp + 1]
        heard_v = inbox[self._v_in[i], cv] + 1j * inbox[self._v_in[i], cv + 1]
        u_f, dpt, dvt = ag.rates(0j, v, self.p_tilde[i], self.v_tilde[i],
                                 rel[:, 0] + 1j * rel[:, 1], heard_v,
                                 list(self._p_w[i] * heard_p))
        u = np.array([u_f])
        a = u_f
        if g.avoidance:  # eq. (5): G_i = -sum Theta'(d) d sd / d p_i, this agent's pairs
            near = _rows(obs["near"], obs["near_mask"])
            rows = [near[:, :3]]
            if g.obstacle_avoidance:
                rows.append(_rows(obs["obstacles"], obs["obstacles_mask"]))
            d = np.concatenate(rows)
            G = -np.sum(dtheta_dd(d[:, 0], g.r_a, g.R_a, g.mu1, g.delta)
                        * (d[:, 1] + 1j * d[:, 2]))
            a = a + avoidance_control(u, np.array([G]), g.mu3, g.eps)[0]
        links = _rows(obs["links"], obs["links_mask"])
        if g.maintenance and len(links):  # eq. (7): zeta_i, this agent's links
            zeta = -np.sum(dlambda_dd(links[:, 0], g.r_m, g.R_m, g.mu2, g.delta)
                           * (links[:, 1] + 1j * links[:, 2]))
            a = a + maintenance_control(u, np.array([zeta]), g.mu4, g.eps)[0]
        self.p_tilde[i] += self.dt * dpt
        self.v_tilde[i] += self.dt * dvt
        return complex(a)


def _rows(x: NDArray[np.float64], mask: NDArray[np.float64]) -> NDArray[np.float64]:
    """The rows of a padded array that hold something."""
    return x[mask > 0]
