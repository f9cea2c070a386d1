"""The controller protocol: what a controller is told, what it sees, what it returns.

A controller computes one acceleration per agent per control step (docs/controllers.md):

* :meth:`Controller.reset` gets the :class:`Task`, fixed for the run: the formation law,
  the gains, the agents' sizes, the maintained links, the obstacles, the control period.
* :meth:`Controller.broadcast` returns what each agent sends its neighbours this step.
* :meth:`Controller.step` gets an :class:`Observation`, what the paper's agents may know:
  their own state; the relative positions of the agents they sense (the sensing graph);
  the signed distances, gradients and relative velocities of every agent and obstacle
  within the sensing radius and of their maintained links; the messages they hear. It
  returns the accelerations and a :class:`Report`.

What a controller returns is its :attr:`Controller.command`, one of the commands the
scenario's dynamics model accepts (``controllers.dynamics``): the double integrator takes
:data:`~controllers.dynamics.ACCELERATION` (the box's, world frame); the unicycle takes
:data:`~controllers.dynamics.ACCELERATION` (its projected point's) or
:data:`~controllers.dynamics.VELOCITY` targets ``v* + i omega*`` (forward speed, angular
rate), which it tracks with ``F = m k_v (v* - v)``, ``tau = I k_omega (omega* - omega)``
under its ``max_force`` and ``max_torque``. A model that does not take a controller's
command refuses the run before it starts.

Arrays hold all agents at once (one row per agent, one row per sensed pair), so that a
controller can be vectorized; an agent's own view is its rows. :class:`Sensor` builds the
observation from the world's state. Pure numpy + scipy: no simulator imports.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar, TypeVar

import numpy as np
from numpy.typing import NDArray

from controllers.composite import SafetyGains
from controllers.dynamics import ACCELERATION
from controllers.formation import FormationLaw
from controllers.graph import unique_edges
from controllers.sensing import Near, Proximity, Rectangles

__all__ = [
    "Controller",
    "EntryRule",
    "Inapplicable",
    "Measurement",
    "Observation",
    "Report",
    "Sensor",
    "Task",
    "observed",
    "parse_options",
    "safety_counts",
]

LeaderRef = tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.complex128]]


_O = TypeVar("_O")


class Inapplicable(ValueError):
    """The controller has no input to give from this start (``reset`` raises it): a finding
    about the controller, which a comparison or sweep records as the run's status
    ``inapplicable`` instead of running it, not an invalid scenario."""


def parse_options(cls: type[_O], kind: str, options: Mapping[str, Any]) -> _O:
    """``cls(**options)``, a controller's options dataclass; an unknown option is a
    ValueError naming the options given and the known ones."""
    try:
        return cls(**options)
    except TypeError as exc:
        known = ", ".join(getattr(cls, "__dataclass_fields__", {}))
        raise ValueError(f"{kind} options {sorted(options)}: unknown option "
                         f"(known: {known})") from exc


@dataclass(frozen=True, eq=False)
class Task:
    """What a controller is told once, at :meth:`Controller.reset`.

    Attributes
    ----------
    law : FormationLaw
        The formation (eq. 4): desired shape, sensing and communication graphs, weights.
    gains : SafetyGains
        Avoidance and maintenance parameters (docs/paper.md §4); other controllers may read
        the radii (``r_a``, ``R_a``, ``R_m``) as their safety distances.
    lengths, widths : ndarray of float, (n,)
        Agent box sizes.
    links : ndarray of int64, (K, 2)
        Maintained pairs ``i < j``.
    obstacles : Rectangles
        Static obstacles (the observation reports the ones within range).
    dt : float
        Control period (s): the acceleration is held over ``[t, t + dt)``.
    report_radius : float
        Pairs closer than :attr:`radius` are observed; see there.
    p_tilde0, v_tilde0 : ndarray of complex, (n,), optional
        Initial auxiliary states of eq. (4) (default 0).
    leader_kp, leader_kd : float
        Tracking gains of the leaders in leader-follower mode.
    substeps : int
        Physics substeps per control period over which the acceleration is held.
    accel_limit : float or None
        The actuators' saturation ``|u| <= accel_limit`` (m/s^2), None when none.
    p0 : ndarray of complex, (n,), optional
        The agents' initial positions, for a controller that must check its start.
    """

    law: FormationLaw
    gains: SafetyGains
    lengths: NDArray[np.float64]
    widths: NDArray[np.float64]
    links: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    obstacles: Rectangles = field(default_factory=Rectangles)
    dt: float = 0.01
    report_radius: float = 0.0
    p_tilde0: NDArray[np.complex128] | None = None
    v_tilde0: NDArray[np.complex128] | None = None
    leader_kp: float = 4.0
    leader_kd: float = 4.0
    substeps: int = 1
    accel_limit: float | None = None
    p0: NDArray[np.complex128] | None = None

    def __post_init__(self) -> None:
        n = self.law.n
        for name in ("lengths", "widths"):
            x = np.asarray(getattr(self, name), float)
            if x.shape != (n,) or not np.all(x > 0):
                raise ValueError(f"Task.{name} must be {n} positive sizes, got {x!r}")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"Task.dt = {self.dt!r} must be a positive time step (s)")

    @property
    def n(self) -> int:
        """Number of agents."""
        return self.law.n

    @property
    def radius(self) -> float:
        """Sensing radius: ``max(report_radius, gains.R_a)`` (the avoidance region at least)."""
        return max(float(self.report_radius), self.gains.R_a)

    @property
    def channels(self) -> NDArray[np.int64]:
        """Rows ``(i, j)``: agent i hears agent j, sorted.

        The communication graph (``j in M_i``) and the reverse sensing graph (``j`` senses
        ``i``), the two ways messages travel in eq. (4).
        """
        return unique_edges(np.concatenate([self.law.comm, self.law.sensing[:, ::-1]]), self.n)


@dataclass(frozen=True, eq=False)
class Observation:
    """What the agents know at one control step (all agents at once).

    Attributes
    ----------
    t, dt : float
        Time and control period (s).
    p, v : ndarray of complex, (n,)
        Each agent's own position and velocity (world frame, complex ``x + 1j*y``).
    phi : ndarray of float, (n,)
        Each agent's own heading.
    omega : ndarray of float, (n,)
        Each agent's own angular rate (rad/s).
    lengths, widths : ndarray of float, (n,)
        Box sizes (each agent knows its own, and those of the agents it senses).
    sensing : ndarray of int64, (E, 2)
        The sensing graph: row ``(i, j)`` means agent i senses agent j (``law.sensing``).
    sensed : ndarray of complex, (E,)
        ``p_j - p_i`` for each sensing row: the relative positions eq. (4) uses.
    near : Near
        Every agent pair and agent-obstacle pair within the sensing radius (a superset:
        filter on ``near.sd``), with signed distance and gradient ``d sd / d p_i``, and the
        maintained links (``near.link_d``, ``near.link_n`` in the order of ``Task.links``).
        A pair row ``(i, j)`` is known to both i and j.
    near_dv : ndarray of complex, (P,)
        ``v_i - v_j`` for each agent pair of ``near`` (``d sd / dt = n . dv`` with
        headings held fixed); against an obstacle it is ``v[near.oi]``.
    channels : ndarray of int64, (C, 2)
        Row ``(i, j)``: agent i hears agent j (:attr:`Task.channels`).
    inbox : dict of str to ndarray of complex, (C,)
        Per message name, what each channel carried: ``broadcast()[name][j]`` for row
        ``(i, j)``.
    leader_ref : tuple of ndarray or None
        ``(p_ref, v_ref, a_ref)`` of ``law.leaders`` in leader-follower mode, else None.
    radius : float
        The sensing radius (:attr:`Task.radius`).
    """

    t: float
    dt: float
    p: NDArray[np.complex128]
    v: NDArray[np.complex128]
    phi: NDArray[np.float64]
    omega: NDArray[np.float64]
    lengths: NDArray[np.float64]
    widths: NDArray[np.float64]
    sensing: NDArray[np.int64]
    sensed: NDArray[np.complex128]
    near: Near
    near_dv: NDArray[np.complex128]
    channels: NDArray[np.int64]
    inbox: dict[str, NDArray[np.complex128]]
    leader_ref: LeaderRef | None
    radius: float


@dataclass(frozen=True, eq=False)
class Report:
    """What a controller says about one step, beside the accelerations.

    Attributes
    ----------
    active : ndarray of bool, (n,)
        Agents whose safety term acted this step (drawn highlighted in videos).
    counts : dict of str to int
        Events this step; a run sums each over its steps (e.g. ``"qp_infeasible"``).
    maxima : dict of str to float
        Magnitudes this step; a run keeps the largest of each (e.g. ``"qp_slack"``).
    detail : object
        Anything else, controller-specific (the built-ins' docstrings say what).
    """

    active: NDArray[np.bool_]
    counts: Mapping[str, int] = field(default_factory=dict)
    maxima: Mapping[str, float] = field(default_factory=dict)
    detail: Any = None


@dataclass(frozen=True)
class EntryRule:
    """A controller's rule for the speed at which a pair may come within its reach: the
    failure cause it names when broken, the radius (m of signed distance) whose crossing
    counts as the entry, and the largest safe closing speed there (m/s) between agents and
    between an agent and an obstacle (:meth:`Controller.entry_rule`)."""

    cause: str
    radius: float
    limit: float
    limit_obstacle: float


class Controller(ABC):
    """Base class of a controller: :meth:`reset`, then :meth:`broadcast` and :meth:`step`
    once per control step.

    Options come as keyword arguments of the constructor (the scenario's
    ``controller.options``); a bad option raises ``ValueError`` naming it.
    """

    #: What :meth:`step` returns (module docstring): :data:`~controllers.dynamics.ACCELERATION`
    #: or, for a unicycle fleet, :data:`~controllers.dynamics.VELOCITY`.
    command: ClassVar[str] = ACCELERATION

    @abstractmethod
    def reset(self, task: Task) -> None:
        """Start a run: everything fixed for its duration."""

    def sensing_radius(self, task: Task) -> float:
        """Signed distance (m) below which this controller needs a pair observed: the
        simulator observes every pair below the larger of it and the audit radius
        (:attr:`Task.radius`). Default: the avoidance region ``gains.R_a``."""
        return float(task.gains.R_a)

    def entry_rule(self) -> EntryRule | None:
        """After :meth:`reset`: the entry-speed rule the run's failure causes check
        (``sim/record/causes.py``), or None when the controller has none (the default)."""
        return None

    def broadcast(self) -> dict[str, NDArray[np.complex128]]:
        """Messages each agent sends this step, ``{name: (n,) complex}``, before :meth:`step`.

        They arrive in the same step's observation (``Observation.inbox``). Default: none.
        """
        return {}

    @abstractmethod
    def step(self, obs: Observation) -> tuple[NDArray[np.complex128], Report]:
        """The :attr:`command` ``(n,)`` complex held over ``[t, t + dt)``: accelerations
        (world frame, m/s^2), or velocity targets ``v* + i omega*`` (m/s, rad/s)."""


def observed(task: Task, controller: Controller) -> Task:
    """``task`` observing every pair ``controller`` needs: its report radius raised to the
    controller's :meth:`~Controller.sensing_radius`."""
    return replace(task, report_radius=max(task.report_radius,
                                           controller.sensing_radius(task)))


@dataclass(frozen=True, eq=False)
class Measurement:
    """What the agents' sensors report at one step (:meth:`Sensor.measure`).

    Attributes
    ----------
    near : Near
        As :attr:`Observation.near`.
    sensed : ndarray of complex, (E,)
        As :attr:`Observation.sensed`.
    near_dv : ndarray of complex, (P,)
        As :attr:`Observation.near_dv`.
    """

    near: Near
    sensed: NDArray[np.complex128]
    near_dv: NDArray[np.complex128]


class Sensor:
    """Builds each step's :class:`Observation` from the world's state.

    :meth:`observe` is :meth:`measure` (the sensors), :meth:`deliver` (the channels) and
    :meth:`observation` (the two put together); a simulator may alter what the first two
    return before the third (noise, delays, lost messages).

    Parameters
    ----------
    task : Task
        The run's task (sizes, obstacles, links, graphs, sensing radius).
    proximity : type of Proximity
        What measures the distances: the numpy reference or a subclass with the same
        outputs (``controllers.kernels.controller.CompiledProximity``).
    """

    def __init__(self, task: Task, proximity: type[Proximity] = Proximity) -> None:
        self.task = task
        self.proximity = proximity(task.lengths, task.widths, task.obstacles, task.links,
                                   task.radius)
        self.channels = task.channels
        self._lengths = np.asarray(task.lengths, float)
        self._widths = np.asarray(task.widths, float)

    def observe(self, t: float, p: NDArray[np.complex128], phi: NDArray[np.float64],
                v: NDArray[np.complex128],
                messages: Mapping[str, NDArray[np.complex128]] | None = None,
                leader_ref: LeaderRef | None = None, *,
                omega: NDArray[np.float64] | None = None) -> Observation:
        """The observation at time ``t`` of poses ``(p, phi)``, velocities ``v`` and
        angular rates ``omega`` (None: headings that do not turn, 0).

        ``messages`` is what :meth:`Controller.broadcast` returned for this step.
        """
        return self.observation(t, p, phi, v, self.measure(p, phi, v),
                                self.deliver(messages or {}), leader_ref, omega=omega)

    def measure(self, p: NDArray[np.complex128], phi: NDArray[np.float64],
                v: NDArray[np.complex128]) -> Measurement:
        """The distances, relative positions and relative velocities of poses ``(p, phi)``
        and velocities ``v``."""
        near = self.proximity(p, phi)
        sens = self.task.law.sensing
        return Measurement(near, p[sens[:, 1]] - p[sens[:, 0]], v[near.i] - v[near.j])

    def deliver(self, messages: Mapping[str, NDArray[np.complex128]]
                ) -> dict[str, NDArray[np.complex128]]:
        """Per message name, what each channel carries: ``messages[name][j]`` for row
        ``(i, j)`` of :attr:`channels`."""
        n = self.task.n
        hear = self.channels[:, 1]
        inbox = {}
        for name, x in messages.items():
            x = np.asarray(x)
            if x.shape != (n,):
                raise ValueError(f"broadcast()[{name!r}] must have shape ({n},) (one value "
                                 f"per agent), got {x.shape}")
            inbox[name] = x[hear]
        return inbox

    def observation(self, t: float, p: NDArray[np.complex128], phi: NDArray[np.float64],
                    v: NDArray[np.complex128], measured: Measurement,
                    inbox: dict[str, NDArray[np.complex128]],
                    leader_ref: LeaderRef | None = None, *,
                    omega: NDArray[np.float64] | None = None) -> Observation:
        """The observation of agents at own poses ``(p, phi)``, velocities ``v`` and
        angular rates ``omega`` (None: 0) that measured ``measured`` and heard ``inbox``."""
        task = self.task
        rates = np.zeros(task.n) if omega is None else np.asarray(omega, float)
        return Observation(
            t=t, dt=task.dt, p=p, v=v, phi=phi, omega=rates, lengths=self._lengths,
            widths=self._widths,
            sensing=task.law.sensing, sensed=measured.sensed, near=measured.near,
            near_dv=measured.near_dv, channels=self.channels, inbox=inbox,
            leader_ref=leader_ref, radius=task.radius)


def safety_counts(near: Near, gains: SafetyGains) -> dict[str, int]:
    """``avoid_violations`` (agent and agent-obstacle pairs at ``sd <= r_a``) and
    ``maint_violations`` (links at ``sd >= R_m``), as the paper's law counts them."""
    return {"avoid_violations": int(np.count_nonzero(near.sd <= gains.r_a)
                                    + np.count_nonzero(near.osd <= gains.r_a)),
            "maint_violations": int(np.count_nonzero(near.link_d >= gains.R_m))}
