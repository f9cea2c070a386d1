"""The interface of a dynamics model: :class:`Dynamics`, the :class:`Fleet` it drives, the
:class:`State` it may read back and the :class:`Actuation` it writes."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np
from numpy.typing import NDArray

from controllers.dynamics import Model

__all__ = ["Actuation", "Dynamics", "Fleet", "State"]

_C = NDArray[np.complex128]
_F = NDArray[np.float64]


class State(NamedTuple):
    """The agents' state read back from the bodies in one batched transfer
    (:data:`controllers.dynamics.STATE`)."""

    p: _C
    phi: _F
    v: _C
    omega: _F


@dataclass(frozen=True, eq=False)
class Fleet:
    """The agents' bodies as a model sees them, ``(n,)`` each: masses, moments of inertia
    (``moment_for_box``), box sizes along body x and y."""

    masses: _F
    moments: _F
    lengths: _F
    widths: _F


class Actuation:
    """The force (and torque) records of the agents' bodies, which the world writes into
    pymunk in one batched call before every substep (pymunk clears forces after each).

    Rows of other bodies stay 0. ``torque`` is the column of the torque, or None when the
    model applies none (the records then carry forces only).
    """

    def __init__(self, records: _F, rows: NDArray[np.int64], force: int,
                 torque: int | None) -> None:
        self.records, self.rows, self._fx, self._tau = records, rows, force, torque

    def set(self, force: _C, torque: _F | None = None) -> None:
        """The world-frame forces (complex, N) and, for a model with torques, the torques
        (N m) of every agent."""
        rec, rows = self.records, self.rows
        rec[rows, self._fx] = force.real
        rec[rows, self._fx + 1] = force.imag
        if torque is not None:
            assert self._tau is not None, "a model without torques wrote one"
            rec[rows, self._tau] = torque


#: A per-substep hook: ``hook(h, read, out)`` with the substep ``h`` (s), ``read()`` the
#: state in one batched transfer, ``out`` the actuation to rewrite.
SubstepHook = Callable[[float, Callable[[], State], Actuation], None]


class Dynamics(ABC):
    """How the fleet's bodies turn a command into forces and torques, vectorised: one call
    per control step (:meth:`command`) and, for models whose forces depend on the state
    within the step, one hook per substep (:attr:`substep`), never a per-body callback.

    Subclasses set :attr:`model` (the controllers' view: command, sampled map) and
    :attr:`torques`, and are constructed with the :class:`Fleet`.
    """

    #: What a controller may know of the model.
    model: ClassVar[Model]
    #: Whether the model applies torques (the world then transfers them).
    torques: ClassVar[bool] = False

    def __init__(self, fleet: Fleet) -> None:
        self.fleet = fleet

    @abstractmethod
    def command(self, u: _C, out: Actuation) -> None:
        """Write the forces (and torques) of the command ``u`` held over the control step."""

    @property
    def substep(self) -> SubstepHook | None:
        """The hook run before every substep (None: the forces of :meth:`command` are held
        over the whole step)."""
        return None
