"""Dynamics models as a controller sees them: the command a model takes, the state it reads
back, and the sampled map of a command held over a control step (docs/design.md, "Dynamics
models").

The simulator side of a model (how a command becomes pymunk forces and torques) lives in
``sim/world/dynamics/``; this module is what the controllers and their analyses may know of
it, with no simulator imports.

The double integrator (eq. 2, ``p'' = u``) is sampled exactly: the command is held over
``dt`` while pymunk takes ``m`` substeps of ``h = dt / m``, each moving the positions with the
velocities it starts from, then the velocities (chipmunk's order: ``p += v h; v += u h``), so::

    p+ = p + dt v + c dt^2 u,   v+ = v + dt u,   c = (m - 1) / (2 m)

(:class:`HoldMap`), which ``tests/sim/test_hold_model.py`` checks against pymunk to 1e-12.
Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["ACCELERATION", "DOUBLE_INTEGRATOR", "STATE", "HoldMap", "Model", "hold_coefficient"]

#: The command of eq. (2): one world-frame acceleration per agent, complex ``(n,)`` (m/s^2).
ACCELERATION = "acceleration"
#: Every field the world reads back from the bodies each control step: centres (complex),
#: headings, velocities (complex), angular velocities (rad/s).
STATE = ("p", "phi", "v", "omega")

_C = NDArray[np.complex128]


def hold_coefficient(substeps: int) -> float:
    """``c = (m - 1) / (2 m)`` of the sampled double integrator over ``m`` substeps."""
    if substeps < 1:
        raise ValueError(f"substeps = {substeps!r} must be >= 1")
    return (substeps - 1) / (2 * substeps)


@dataclass(frozen=True)
class HoldMap:
    """The sampled double integrator: a command ``u`` held over ``dt`` in ``substeps``
    physics steps (module docstring).

    Attributes
    ----------
    dt : float
        Control period (s).
    substeps : int
        Physics substeps per control step.
    """

    dt: float
    substeps: int = 1

    @property
    def c(self) -> float:
        """The position coefficient ``(m - 1) / (2 m)``."""
        return hold_coefficient(self.substeps)

    def __call__(self, p: _C, v: _C, u: _C) -> tuple[_C, _C]:
        """``(p+, v+)`` after one control step under ``u``."""
        dt = self.dt
        return p + dt * v + self.c * dt * dt * u, v + dt * u


@dataclass(frozen=True)
class Model:
    """What a controller may know of a dynamics model.

    Attributes
    ----------
    name : str
        The model's name in a scenario's ``dynamics.model`` and in summaries.
    commands : tuple of str
        The commands a controller may return for it (:data:`ACCELERATION`, ...).
    sampled : bool
        Whether :class:`HoldMap` is its exact sampled map: the analyses of the linear loop
        (:func:`controllers.delay.delay_margin`) hold only then.
    """

    name: str
    commands: tuple[str, ...]
    sampled: bool


#: Eq. (2): the box is pushed at its centre by ``F = m u``; the heading never changes
#: unless a contact turns it.
DOUBLE_INTEGRATOR = Model("double_integrator", (ACCELERATION,), True)
