"""The built scenario: :class:`Setup`, everything a run needs."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Generic, TypeVar

import numpy as np
from numpy.typing import NDArray

from controllers.composite import Rectangles, SafetyGains
from controllers.formation import FormationLaw
from controllers.protocol import Task
from sim.scenario.controller import ControllerSpec
from sim.scenario.disturbances import Disturbances
from sim.scenario.document import ScenarioSpec
from sim.scenario.dynamics import DynamicsSpec
from sim.scenario.settings import Expect, Video
from sim.scenario.trajectory import Trajectory

__all__ = ["S", "Setup"]

#: The class of the scenario a Setup was built from (a Scenario, for every loaded file).
S = TypeVar("S", bound=ScenarioSpec)


@dataclass(frozen=True)
class Setup(Generic[S]):
    """A built scenario: everything a run needs (arrays are read-only).

    Generic in the class of the scenario it was built from: ``Setup[Scenario]`` for a loaded
    file, so ``setup.scenario.build(seed)`` rebuilds it with another seed.

    Attributes
    ----------
    name : str
        Scenario name (the file stem unless ``name:`` is given).
    source : pathlib.Path or None
        The file it was loaded from.
    seed : int
        The seed it was built with.
    p0, v0 : numpy.ndarray of complex, shape (n,)
        Initial positions and velocities.
    phi0 : numpy.ndarray of float, shape (n,)
        Initial headings.
    lengths, widths, masses : numpy.ndarray of float, shape (n,)
        Box sizes (after any randomize draw) and masses.
    colours : numpy.ndarray of uint8, shape (n, 3)
        RGB colours.
    names : tuple of str
        Agent names.
    law : FormationLaw
        The formation law (eq. 4).
    gains : SafetyGains
        Avoidance and maintenance gains, mu1 and mu2 resolved.
    obstacles : Rectangles
        Static obstacles.
    obstacle_names : tuple of str
        Their names.
    links : numpy.ndarray of int64, shape (K, 2)
        Maintained pairs ``i < j`` (the undirected union of the sensing and communication
        pairs), sorted.
    leaders : tuple of (int, Trajectory)
        Leader-follower mode: leader indices and their reference trajectories.
    leader_kp, leader_kd : float
        Leader tracking gains.
    p_tilde0, v_tilde0 : numpy.ndarray of complex, shape (n,)
        Initial p~ and v~ (leaders: 0 and their reference velocity).
    duration, dt : float
        Simulated time and control step.
    substeps : int
        Physics substeps per control step.
    sample_hz : float
        Sampling rate of the recorded trajectory.
    clearance_radius : float
        Pairs closer than this are audited.
    expect : Expect
        The expectations.
    video : Video
        Rendering settings.
    scenario : Scenario
        The model it was built from.
    controller : ControllerSpec
        What computes the accelerations (the ``controller:`` block).
    drawn : dict of str to float
        What the ``randomize:`` block drew for this run, as flat scalars: each drawn gain by
        its name, and for each perturbation in the block the RMS and largest magnitude
        (``position_rms``, ``position_max``, ``velocity_*``, ``heading_*``, ``size_*``; see
        :func:`sim.scenario.randomize.magnitudes`). Empty without a ``randomize:`` block.
    disturbances : Disturbances or None
        The ``disturbances:`` block (None without one).
    fault_agents : tuple of int
        The agent index of each of ``disturbances.faults``.
    dynamics : tuple of DynamicsSpec
        The ``dynamics:`` block, one resolved block per agent (none: the double
        integrator, :func:`~sim.scenario.dynamics.per_agent`).
    """

    name: str
    source: Path | None
    seed: int
    p0: NDArray[np.complex128]
    phi0: NDArray[np.float64]
    v0: NDArray[np.complex128]
    lengths: NDArray[np.float64]
    widths: NDArray[np.float64]
    masses: NDArray[np.float64]
    colours: NDArray[np.uint8]
    names: tuple[str, ...]
    law: FormationLaw
    gains: SafetyGains
    obstacles: Rectangles
    obstacle_names: tuple[str, ...]
    links: NDArray[np.int64]
    leaders: tuple[tuple[int, Trajectory], ...]
    leader_kp: float
    leader_kd: float
    p_tilde0: NDArray[np.complex128]
    v_tilde0: NDArray[np.complex128]
    duration: float
    dt: float
    substeps: int
    sample_hz: float
    clearance_radius: float
    expect: Expect
    video: Video
    scenario: S
    controller: ControllerSpec
    drawn: dict[str, float]
    disturbances: Disturbances | None = None
    fault_agents: tuple[int, ...] = ()
    dynamics: tuple[DynamicsSpec, ...] = ()

    @property
    def n(self) -> int:
        """Number of agents."""
        return int(self.p0.size)

    def task(self) -> Task:
        """What the controller is told at reset (controllers.protocol.Task)."""
        return Task(self.law, self.gains, self.lengths, self.widths, self.links, self.obstacles,
                    dt=self.dt, report_radius=self.clearance_radius, p_tilde0=self.p_tilde0,
                    v_tilde0=self.v_tilde0, leader_kp=self.leader_kp,
                    leader_kd=self.leader_kd, substeps=self.substeps, p0=self.p0,
                    accel_limit=(self.disturbances.actuation.max_accel or None
                                 if self.disturbances is not None else None))
