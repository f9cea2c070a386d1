"""The action of one agent: the command its dynamics accepts, as a Gymnasium space.

This module is the one place the environment learns what a robot can be told: the scenario's
dynamics model declares the commands it accepts (``controllers.dynamics.Model.commands``),
and :data:`COMMANDS` gives each a Gymnasium space, a ``Box`` of shape ``(2,)``. Both built-in
models take a world-frame acceleration (m/s^2: the box's for the double integrator, its
projected point's for the unicycle); the unicycle also takes velocity targets ``(v, omega)``
(forward speed m/s, angular rate rad/s), which its wheels then limit. A model with another
command (wheel speeds, a force and a torque) adds its row here and nothing else changes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import NoReturn

import numpy as np
from gymnasium.spaces import Box
from numpy.typing import NDArray

from controllers.dynamics import ACCELERATION, VELOCITY, Model
from sim.core.errors import shown

__all__ = ["COMMANDS", "Command", "acceleration", "command_for", "velocity"]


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
    kind : str
        The command (:data:`controllers.dynamics.ACCELERATION`, ...).
    units : str
        What the two components are, for error messages.
    """

    low: NDArray[np.float64]
    high: NDArray[np.float64]
    limit: float | None
    kind: str = ACCELERATION
    units: str = "(ax, ay) in m/s^2"

    def space(self) -> Box:
        """A new action space (float64); the environment keeps one per agent, so that
        seeding one agent's space does not reseed another's."""
        return Box(self.low, self.high, dtype=np.float64)

    def commands(self, actions: Mapping[str, object], names: Sequence[str],
                 live: NDArray[np.bool_]) -> NDArray[np.complex128]:
        """The commands ``(n,)`` complex of ``actions``, keyed by agent name: ``x + i y`` of
        each action ``(x, y)`` (a world-frame acceleration, or ``v + i omega``).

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
        rows = [self._floats(name, actions[name]) for name in live_names]
        if rows:
            xy = np.stack(rows)
            bad = ~np.isfinite(xy).all(axis=1)
            if bad.any():
                self._refuse(live_names[int(np.argmax(bad))], xy[bad][0])
            out[live] = xy[:, 0] + 1j * xy[:, 1]
        return out

    def _floats(self, name: str, action: object) -> NDArray[np.float64]:
        """``action`` as floats of this command's shape, or the ValueError naming it."""
        try:
            x = np.asarray(action, float)
        except (TypeError, ValueError):
            self._refuse(name, action)
        if x.shape != self.low.shape:
            self._refuse(name, x)
        return x

    def _refuse(self, name: str, x: object) -> NoReturn:
        raise ValueError(f"step(actions): the action of {name!r} is {shown(x, 80)}; allowed: "
                         f"{self.low.size} finite floats {self.units}")


def acceleration(limit: float | None) -> Command:
    """The double integrator's command: ``(ax, ay)`` in m/s^2, world frame.

    Bounded by ``[-limit, limit]`` on each axis (the square around the disc
    ``|u| <= limit`` the actuators saturate to), unbounded when ``limit`` is None.
    """
    if limit is not None and not (math.isfinite(limit) and limit > 0):
        raise ValueError(f"u_max = {limit!r}; allowed: an acceleration > 0 (m/s^2) or None")
    high = np.full(2, np.inf if limit is None else float(limit))
    return Command(-high, high, limit)


def velocity(limit: float | None) -> Command:
    """The unicycle's velocity targets: ``(v, omega)``, forward speed (m/s) and angular rate
    (rad/s), unbounded (the wheel, speed and turn limits of the ``dynamics:`` block clip
    them). An acceleration limit does not apply: ``limit`` must be None."""
    if limit is not None:
        raise ValueError(f"u_max = {limit!r} with velocity commands; allowed: None (an "
                         "acceleration limit bounds accelerations, not velocity targets)")
    high = np.full(2, np.inf)
    return Command(-high, high, None, VELOCITY, "(v, omega) in m/s and rad/s")


#: Each command a dynamics model may accept -> its action space, given the actuators' bound.
COMMANDS: dict[str, Callable[[float | None], Command]] = {ACCELERATION: acceleration,
                                                          VELOCITY: velocity}


def command_for(model: Model, limit: float | None, kind: str | None = None) -> Command:
    """The action of an agent under ``model``: the command ``kind``, or (None) the first of
    its commands with a space here.

    Raises
    ------
    ValueError
        The model does not take ``kind``, or takes no command this module knows (naming
        the model and both lists).
    """
    if kind is not None:
        if kind not in model.commands or kind not in COMMANDS:
            raise ValueError(f"command = {kind!r}; allowed for dynamics model {model.name}: "
                             + ", ".join(c for c in model.commands if c in COMMANDS))
        return COMMANDS[kind](limit)
    for name in model.commands:
        if name in COMMANDS:
            return COMMANDS[name](limit)
    raise ValueError(f"dynamics model {model.name!r} takes {', '.join(model.commands)}; "
                     f"the environment's actions are one of {', '.join(COMMANDS)}")
