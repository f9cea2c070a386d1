"""The interface of a dynamics model: :class:`Dynamics`, the :class:`Fleet` it drives, the
:class:`State` it may read back and the :class:`Actuation` it writes."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from controllers.dynamics import ACCELERATION, Model

__all__ = ["Actuation", "Bodies", "Dynamics", "Fleet", "State", "SubstepHook"]

_C = NDArray[np.complex128]
_F = NDArray[np.float64]


class State(NamedTuple):
    """The agents' state read back from the bodies (:data:`controllers.dynamics.STATE`)."""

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
    """Every agent's force (world frame, complex, N) and torque (N m), which the world
    writes into the bodies before every substep (chipmunk clears both after each step).

    A model that applies no torque leaves it 0.
    """

    def __init__(self, n: int) -> None:
        self.force: _C = np.zeros(n, np.complex128)
        self.torque: _F = np.zeros(n)

    def set(self, force: _C, torque: _F | None = None) -> None:
        """The forces and, for a model with torques, the torques of every agent."""
        self.force[:] = force
        if torque is not None:
            self.torque[:] = torque


class Bodies(Protocol):
    """The agents' bodies as a substep hook reaches them: their state, or the bodies
    themselves for a compiled pass (:mod:`sim.world.cpbody`)."""

    #: Each agent's ``cpBody`` address, in agent order (:func:`sim.world.cpbody.addresses`).
    addresses: NDArray[np.uintp]

    def read(self) -> State:
        """The state now (one compiled read of every body)."""


#: A per-substep hook: ``hook(h, bodies, out)`` with the substep ``h`` (s), the
#: :class:`Bodies` and the actuation ``out`` to rewrite.
SubstepHook = Callable[[float, Bodies, Actuation], None]


class Dynamics(ABC):
    """How the fleet's bodies turn a command into forces and torques, vectorised: one call
    per control step (:meth:`command`) and, for models whose forces depend on the state
    within the step, one hook per substep (:attr:`substep`), never a per-body callback.

    Subclasses set :attr:`model` (the controllers' view: command, sampled map) and are
    constructed with the :class:`Fleet` and the per-agent figures of the scenario's
    ``dynamics:`` block (``limits``: name -> ``(n,)`` array).
    """

    #: What a controller may know of the model.
    model: ClassVar[Model]
    #: True when the :attr:`substep` hook writes each body's force and torque itself (a
    #: compiled pass over :attr:`Bodies.addresses`, one loop over the bodies instead of
    #: two), so the world does not write the actuation after it.
    applies_wrench: ClassVar[bool] = False

    def __init__(self, fleet: Fleet, limits: Mapping[str, _F] | None = None) -> None:
        self.fleet = fleet
        self.limits = dict(limits or {})
        #: The command :meth:`command` is given (one of ``model.commands``; :meth:`accept`).
        self.kind = ACCELERATION

    def accept(self, kind: str) -> None:
        """Take commands of ``kind`` from now on (a controller's ``command``).

        Raises
        ------
        ValueError
            The model does not take that command (naming the model and the ones it takes).
        """
        if kind not in self.model.commands:
            raise ValueError(f"a controller commanding {kind!r}; the dynamics model "
                             f"{self.model.name} takes {', '.join(self.model.commands)}")
        self.kind = kind

    def controlled(self, state: State) -> tuple[_C, _C]:
        """The position and velocity of the point each agent's command drives (the centre
        unless the model drives another)."""
        return state.p, state.v

    def summary(self) -> dict[str, Any]:
        """What the model did over the run, for summary.json's ``dynamics`` block."""
        return {}

    @abstractmethod
    def command(self, u: _C, out: Actuation) -> None:
        """Write the forces (and torques) of the command ``u`` (of :attr:`kind`) held over
        the control step."""

    @property
    def substep(self) -> SubstepHook | None:
        """The hook run before every substep (None: the forces of :meth:`command` are held
        over the whole step)."""
        return None

    def run_substeps(self, space: int, h: float, substeps: int, bodies: Bodies,
                     substep: NDArray[np.int64]) -> bool:
        """Run a control step's ``substeps`` steps of ``h`` in one compiled call and return
        True, or return False (here) and the world runs them, calling :attr:`substep`
        before each.

        A model with a compiled pass may do it all in compiled code: for each substep,
        write its index into ``substep[0]`` (the world's contact handler stamps times by
        it), run the pass, then ``sim.world.substeps.space_step(SPACE_STEP, space, h)``
        (``space`` is the world's ``cpSpace`` address). It must do what the world's loop
        with its hook does, bit for bit.
        """
        return False
