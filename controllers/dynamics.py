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

(:class:`HoldMap`), which ``tests/sim/world/test_space_hold_model.py`` checks against pymunk
to 1e-12.

The unicycle (a differential-drive box, axle at its centre ``x``, heading ``theta``,
forward speed ``v``, angular rate ``omega``, moment ``I``) moves only along its heading; the
controller drives the point ``p = x + d e^{i theta}`` ahead of it (docs/robots.md), whose
acceleration under a force ``F`` along the heading and a torque ``tau`` is::

    p'' = e^{i theta} (F/m - d omega^2 + i (v omega + d tau / I))

so :func:`projected_wrench` gives ``p'' = a`` exactly, in continuous time. A unicycle also
takes :data:`VELOCITY` targets ``(v*, omega*)``, tracked by :func:`tracking_wrench`.
Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["ACCELERATION", "DOUBLE_INTEGRATOR", "SPEED_GAIN", "STATE", "TURN_GAIN", "UNICYCLE",
           "VELOCITY", "HoldMap", "Model", "hold_coefficient", "projected_point",
           "projected_wrench", "tracking_wrench", "velocity_command"]

#: The command of eq. (2): one world-frame acceleration per agent, complex ``(n,)`` (m/s^2).
ACCELERATION = "acceleration"
#: A differential-drive robot's targets: forward speed ``v*`` (m/s) and angular rate
#: ``omega*`` (rad/s) per agent, carried as the complex ``v* + i omega*``
#: (:func:`velocity_command`), the same ``(n,)`` array an acceleration is.
VELOCITY = "velocity"
#: The tracking gains of :data:`VELOCITY` targets (1/s): ``F = m k_v (v* - v)``,
#: ``tau = I k_omega (omega* - omega)``, a first-order lag of time constant 0.1 s (recomputed
#: every substep, so stable for substeps shorter than 2 / k = 0.2 s).
SPEED_GAIN = TURN_GAIN = 10.0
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
        return p + dt * v + self.c * dt * dt * u, self.velocity(v, u)

    def velocity(self, v: _C, u: _C) -> _C:
        """``v+ = v + dt u``."""
        return v + self.dt * u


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
#: A differential-drive box driven through its projected point: the controller's
#: acceleration is that point's, or it gives velocity targets; the sampled map is not
#: :class:`HoldMap` (the wrench follows the heading within the step).
UNICYCLE = Model("unicycle", (ACCELERATION, VELOCITY), False)

_F = NDArray[np.float64]


def projected_point(x: _C, heading: _C, v: _C, omega: _F, d: _F) -> tuple[_C, _C]:
    """Position and velocity of ``p = x + d e^{i theta}``: ``p' = x' + i d omega e^{i theta}``
    (``heading`` is ``e^{i theta}``)."""
    return x + d * heading, v + 1j * d * omega * heading


def projected_wrench(a: _C, heading: _C, forward: _F, omega: _F, m: _F, inertia: _F,
                     d: _F) -> tuple[_F, _F]:
    """Force along the heading and torque that make the projected point's acceleration
    ``a``: ``F = m (Re(e^{-i theta} a) + d omega^2)``, ``tau = (I / d)(Im(e^{-i theta} a) -
    v omega)`` (module docstring)."""
    local = np.conj(heading) * a
    return (m * (local.real + d * omega * omega),
            (inertia / d) * (local.imag - forward * omega))


def velocity_command(v: _F, omega: _F) -> _C:
    """The :data:`VELOCITY` command of forward speeds ``v`` (m/s) and angular rates
    ``omega`` (rad/s): ``v + i omega``."""
    return np.asarray(v, float) + 1j * np.asarray(omega, float)


def tracking_wrench(target: _C, forward: _F, omega: _F, m: _F, inertia: _F
                    ) -> tuple[_F, _F]:
    """Force along the heading and torque that track the :data:`VELOCITY` command
    ``target``: ``F = m k_v (v* - v)``, ``tau = I k_omega (omega* - omega)``."""
    return (m * SPEED_GAIN * (target.real - forward),
            inertia * TURN_GAIN * (target.imag - omega))
