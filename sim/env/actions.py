"""The action of one agent: the command its dynamics accepts, as a Gymnasium space.

This module is the one place the environment learns what a robot can be told: the scenario's
dynamics model declares the commands it accepts (``controllers.dynamics.Model.commands``),
and :data:`COMMANDS` gives each a Gymnasium space. Both built-in models take a world-frame
acceleration (m/s^2: the box's for the double integrator, its projected point's for the
unicycle), a ``Box`` of shape ``(2,)``; a model with another command (wheel speeds, a force
and a torque) adds its row here and nothing else changes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from gymnasium.spaces import Box
from numpy.typing import NDArray

from controllers.dynamics import ACCELERATION, Model

__all__ = ["COMMANDS", "Command", "acceleration", "command_for"]


@dataclass(frozen=True, eq=False)
class Command:
    """What each agent is told per control step.

    Attributes
    ----------
    low, high : ndarray of float64
        Bounds of each component (``-inf``, ``inf``: unbounded).
    limit : float or None
        ``|command|`` the actuators deliver at most (the scenario's
        ``disturbances.actuation.max_accel``), None: unbounded.
    """

    low: NDArray[np.float64]
    high: NDArray[np.float64]
    limit: float | None

    def space(self) -> Box:
        """A new action space (float64); the environment keeps one per agent, so that
        seeding one agent's space does not reseed another's."""
        return Box(self.low, self.high, dtype=np.float64)

    def commands(self, actions: Mapping[str, object], names: Sequence[str],
                 live: NDArray[np.bool_]) -> NDArray[np.complex128]:
        """The world-frame accelerations ``(n,)`` complex of ``actions``, keyed by agent name.

        Agents not ``live`` get 0 here (the environment brakes them); a live agent without
        an action, or an action of the wrong shape or not finite, is a ValueError naming it.
        Values beyond :attr:`limit` are left to the actuators' saturation, which clips
        ``|u|`` and counts it (``saturated``) as any run counts it.
        """
        out = np.zeros(len(names), complex)
        live_names = [names[i] for i in np.flatnonzero(live).tolist()]
        missing = [name for name in live_names if name not in actions]
        if missing:
            raise ValueError(f"step(actions): no action for live agent {missing[0]!r}; "
                             "allowed: one action per agent of env.agents")
        rows = [np.asarray(actions[name], float) for name in live_names]
        for name, x in zip(live_names, rows, strict=True):
            if x.shape != self.low.shape:
                self._refuse(name, x)
        if rows:
            xy = np.stack(rows)
            bad = ~np.isfinite(xy).all(axis=1)
            if bad.any():
                self._refuse(live_names[int(np.argmax(bad))], xy[bad][0])
            out[live] = xy[:, 0] + 1j * xy[:, 1]
        return out

    def _refuse(self, name: str, x: NDArray[np.float64]) -> None:
        raise ValueError(f"step(actions): the action of {name!r} is {x!r}; allowed: "
                         f"{self.low.size} finite floats (ax, ay) in m/s^2")


def acceleration(limit: float | None) -> Command:
    """The double integrator's command: ``(ax, ay)`` in m/s^2, world frame.

    Bounded by ``[-limit, limit]`` on each axis (the square around the disc
    ``|u| <= limit`` the actuators saturate to), unbounded when ``limit`` is None.
    """
    if limit is not None and not (math.isfinite(limit) and limit > 0):
        raise ValueError(f"u_max = {limit!r}; allowed: an acceleration > 0 (m/s^2) or None")
    high = np.full(2, np.inf if limit is None else float(limit))
    return Command(-high, high, limit)


#: Each command a dynamics model may accept -> its action space, given the actuators' bound.
COMMANDS: dict[str, Callable[[float | None], Command]] = {ACCELERATION: acceleration}


def command_for(model: Model, limit: float | None) -> Command:
    """The action of an agent under ``model``: the first of its commands with a space here.

    Raises
    ------
    ValueError
        The model accepts no command this module knows (naming the model and both lists).
    """
    for name in model.commands:
        if name in COMMANDS:
            return COMMANDS[name](limit)
    raise ValueError(f"dynamics model {model.name!r} takes {', '.join(model.commands)}; "
                     f"the environment's actions are one of {', '.join(COMMANDS)}")
