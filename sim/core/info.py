""":class:`StepInfo`, the one thing a control step hands out (the recorder, the video and
any caller of :meth:`~sim.pipeline.simulation.Simulation.step` read it)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from controllers.protocol import Observation, Report
from controllers.sensing import Near

if TYPE_CHECKING:  # the world's records, named in annotations only: core imports no layer
    from sim.world.space import Clearance, Contact

__all__ = ["StepInfo"]


@dataclass(frozen=True)
class StepInfo:
    """One control step: the state read back from pymunk at ``t`` and the control computed.

    Attributes
    ----------
    t : float
        Time of the step (s).
    p, v : numpy.ndarray of complex, shape (n,)
        Centres and velocities read from the bodies.
    phi : numpy.ndarray of float, shape (n,)
        Headings.
    u : numpy.ndarray of complex, shape (n,)
        Accelerations the controller commands over ``[t, t + dt)``.
    applied : numpy.ndarray of complex, shape (n,)
        Accelerations the actuators deliver over ``[t, t + dt)``: ``u`` itself unless an
        actuation disturbance or a fault acts (the environment's push is not included).
    p_tilde, v_tilde : numpy.ndarray of complex, shape (n,)
        The formation law's auxiliary states at ``t`` (eq. 4), as broadcast.
    observation : Observation
        What the agents knew: own states, sensed relative positions, the signed distances of
        every pair within the sensing radius and of the links, the messages heard.
    report : Report
        What the controller said: agents whose safety term acted, event counts (e.g. QP
        infeasibilities), and ``detail`` (the paper's law: its ``Diagnostics``, the three
        control terms, G and zeta).
    near : Near
        The true distances of the state (``observation.near`` itself unless a sensing
        disturbance acts): what the records measure.
    clearance : Clearance
        pymunk's clearance of every pair within the audit radius.
    contacts : tuple of Contact
        pymunk ``begin`` events since the previous step.
    stalled_since : float or None
        Start of the stall under way (the formation error stopped improving while a barrier
        holds some agents), None when there is none.
    events : mapping of str to float
        What the disturbances did this step (``saturated``: agents whose actuation was
        limited, ``messages_lost``, ``dropouts``, ``message_age``: the oldest message held,
        s); empty without disturbances.
    failed : numpy.ndarray of bool, shape (n,) or (0,)
        Agents whose fault has struck by ``t``; empty without faults.
    """

    t: float
    p: NDArray[np.complex128]
    phi: NDArray[np.float64]
    v: NDArray[np.complex128]
    u: NDArray[np.complex128]
    applied: NDArray[np.complex128]
    p_tilde: NDArray[np.complex128]
    v_tilde: NDArray[np.complex128]
    observation: Observation
    report: Report
    near: Near
    clearance: Clearance
    contacts: tuple[Contact, ...]
    stalled_since: float | None
    events: Mapping[str, float]
    failed: NDArray[np.bool_]
