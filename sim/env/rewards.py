"""Rewards: what one control step earned each agent.

A reward is any callable that takes the :class:`Transition` of a step and returns one float
per agent; :class:`Progress` is the default.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controllers.sensing import Near
from sim.pipeline.simulation import StepInfo
from sim.scenario import Setup
from sim.world.space import AGENT_AGENT, Contact

__all__ = ["Progress", "Reward", "Transition", "contact_counts", "lost_links"]


@dataclass(frozen=True, eq=False)
class Transition:
    """One control step as a reward sees it: the command and the state it led to.

    Attributes
    ----------
    setup : Setup
        The scenario (sizes, gains, links, dt).
    info : StepInfo
        The step whose command was applied: the state at ``info.t``, the policy's command
        (``info.u``) and what the actuators made of it (``info.applied``, ``info.events``).
    t : float
        Time of the state reached (``info.t + dt``).
    p, v : ndarray of complex, (n,)
        The true positions and velocities reached.
    phi : ndarray of float, (n,)
        The true headings reached.
    near : Near
        The true distances of the state reached (its links: ``near.link_d``).
    contacts : tuple of Contact
        pymunk's contacts that began during the step.
    error_before, error_after : float
        The formation error (the relative distance to the closest similar formation) at
        ``info.t`` and at ``t``.
    """

    setup: Setup
    info: StepInfo
    t: float
    p: NDArray[np.complex128]
    phi: NDArray[np.float64]
    v: NDArray[np.complex128]
    near: Near
    contacts: tuple[Contact, ...]
    error_before: float
    error_after: float


#: A reward: one float per agent for the step.
Reward = Callable[[Transition], ArrayLike]


def contact_counts(contacts: tuple[Contact, ...], n: int) -> NDArray[np.int64]:
    """Per agent, the pymunk contacts it began this step (both agents of an agent pair)."""
    out = np.zeros(n, np.int64)
    for c in contacts:
        out[c.i] += 1
        if c.kind == AGENT_AGENT:
            out[c.j] += 1
    return out


def lost_links(near: Near, links: NDArray[np.int64], R_m: float, n: int) -> NDArray[np.int64]:
    """Per agent, its maintained links at ``sd >= R_m`` (lost, as the summary counts them)."""
    lost = near.link_d >= R_m
    return (np.bincount(links[lost, 0], minlength=n)
            + np.bincount(links[lost, 1], minlength=n)).astype(np.int64)


@dataclass(frozen=True)
class Progress:
    """The default reward: the formation's progress, less penalties.

    ``r_i = (error_before - error_after) / dt - contact * c_i - lost_link * l_i``: the
    rate at which the formation error fell this step (shared by every agent: the formation
    is the team's), ``c_i`` the pymunk contacts agent ``i`` began this step and ``l_i`` its
    maintained links at or beyond ``R_m`` after it.

    Parameters
    ----------
    contact : float
        Penalty per contact.
    lost_link : float
        Penalty per lost link, per step it stays lost.
    """

    contact: float = 10.0
    lost_link: float = 1.0

    def __call__(self, tr: Transition) -> NDArray[np.float64]:
        s = tr.setup
        shared = (tr.error_before - tr.error_after) / s.dt
        return (shared - self.contact * contact_counts(tr.contacts, s.n)
                - self.lost_link * lost_links(tr.near, s.links, s.gains.R_m, s.n))
