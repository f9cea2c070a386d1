"""What the stages of one control step hand each other: :class:`Step`, the :class:`Stage`
protocol, and :class:`SimulationError` with the checks that raise it."""

from __future__ import annotations

import cmath
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from controllers.protocol import Measurement, Observation, Report
from sim.core.errors import shown
from sim.world.space import Clearance, Contact

__all__ = ["SimulationError", "Stage", "Step", "check_finite", "checked_control"]

_C = NDArray[np.complex128]
_F = NDArray[np.float64]
_NONE_C: _C = np.zeros(0, complex)
_NONE_F: _F = np.zeros(0)


class SimulationError(RuntimeError):
    """The state or the control became non-finite, or a controller broke the protocol; the
    run stops, keeping its records."""


@dataclass(slots=True, eq=False)
class Step:
    """The values of one control step, written by the stages in pipeline order.

    One object lives for a run: ``u`` (the actuation held over ``[t, t + dt)``) carries
    over to the next step's physics. Stages replace arrays, never write into them: a
    :class:`~sim.core.info.StepInfo` keeps the ones of its step.

    Attributes
    ----------
    k, t : int, float
        Step index and time (s).
    p, phi, v, omega : ndarray
        The true state at ``t`` (physics; ``omega`` the angular velocities).
    seen_p, seen_phi, seen_v : ndarray
        The state the sensors see (physics sets the true state; a sensing stage may delay
        or perturb it).
    truth, measured : Measurement
        Distances and relative positions of the true state (for the records) and what the
        sensors report (the same object unless a sensing stage acts).
    messages, inbox : dict of str to ndarray
        What the agents broadcast, and what each channel delivered.
    observation, report, a
        What the controller saw, said and wanted (accelerations).
    u : ndarray of complex
        What the actuators do over ``[t, t + dt)`` (``a`` unless an actuation stage acts).
    push : ndarray of complex or None
        Accelerations the environment adds over ``[t, t + dt)`` (None: none).
    clearance, contacts
        pymunk's audit at ``t`` and its contacts over the interval that ended at ``t``.
    events : dict of str to float
        What the disturbances did this step (e.g. saturated agents, messages lost).
    failed : ndarray of bool, (n,) or (0,)
        Agents whose fault has struck (empty without faults).
    """

    k: int = 0
    t: float = 0.0
    p: _C = field(default_factory=lambda: _NONE_C)
    phi: _F = field(default_factory=lambda: _NONE_F)
    v: _C = field(default_factory=lambda: _NONE_C)
    omega: _F = field(default_factory=lambda: _NONE_F)
    seen_p: _C = field(default_factory=lambda: _NONE_C)
    seen_phi: _F = field(default_factory=lambda: _NONE_F)
    seen_v: _C = field(default_factory=lambda: _NONE_C)
    truth: Measurement | None = None
    measured: Measurement | None = None
    messages: dict[str, _C] = field(default_factory=dict)
    inbox: dict[str, _C] = field(default_factory=dict)
    observation: Observation | None = None
    report: Report | None = None
    a: _C = field(default_factory=lambda: _NONE_C)
    u: _C | None = None
    push: _C | None = None
    clearance: Clearance | None = None
    contacts: tuple[Contact, ...] = ()
    events: dict[str, float] = field(default_factory=dict)
    failed: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, bool))


class Stage(Protocol):
    """One job of the control step: reads and writes fields of the :class:`Step`."""

    def __call__(self, s: Step) -> None: ...


def checked_control(t: float, returned: object, n: int, who: str) -> tuple[_C, Report]:
    """What the controller's ``step`` returned: its accelerations as ``(n,)`` complex, finite,
    and its :class:`Report` (else SimulationError)."""
    if not (isinstance(returned, tuple) and len(returned) == 2
            and isinstance(returned[1], Report)):
        raise SimulationError(f"{who}.step returned {shown(returned)} at t = {t:.4f} s; "
                              "allowed: a tuple (accelerations, Report)")
    a, report = returned
    out = np.asarray(a)
    if out.shape != (n,) or out.dtype.kind not in "iufcm":  # np.issubdtype(np.number)
        raise SimulationError(f"{who}.step returned accelerations of shape {out.shape} and "
                              f"dtype {out.dtype} at t = {t:.4f} s; allowed: ({n},) complex")
    check_finite(t, "control", out)
    return out.astype(np.complex128, copy=False), report


def check_finite(t: float, what: str, *arrays: NDArray[np.generic]) -> None:
    """Raise :class:`SimulationError` naming the first agent with a non-finite value."""
    # One sum per array: finite unless some value is not (or a sum overflowed, which the
    # element test below then clears). np.add.reduce: ndarray.sum's Python wrapper costs
    # more than the sum at small n.
    total = 0j
    for x in arrays:
        total += np.add.reduce(x, axis=None)
    if cmath.isfinite(total):
        return
    for x in arrays:
        bad = np.flatnonzero(~np.isfinite(x))
        if len(bad):
            raise SimulationError(
                f"non-finite {what} at t = {t:.4f} s for agent {int(bad[0])} "
                f"({len(bad)} value(s)); the run stopped and kept what it recorded. "
                "Try a smaller timing.dt, more timing.substeps, or a larger gains.eps.")
