"""Any scenario as a PettingZoo ``ParallelEnv``: one agent per robot, one env step per
control step of :class:`sim.Simulation`.

The environment steps the scenario's own pipeline: pymunk moves the boxes and judges the
contacts, every ``disturbances:`` block acts, the scenario's controller broadcasts its
messages (the paper's law: p~ and v~ of eq. 4), and the policy's actions replace only the
command the actuators receive (:meth:`sim.Simulation.observe`). docs/env.md shows it in use.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
from gymnasium import logger
from gymnasium.spaces import Box, Dict
from numpy.typing import NDArray
from pettingzoo import ParallelEnv

from controllers.dynamics import VELOCITY
from controllers.laplacian import FormationFit
from controllers.protocol import Observation, Task
from sim.env.actions import Command, acceleration, command_for
from sim.env.observations import Layout
from sim.env.rewards import Progress, Reward, Transition, contact_counts, lost_links
from sim.pipeline.simulation import Simulation, StepInfo, resolve
from sim.pipeline.step import Step
from sim.scenario import Scenario, Setup
from sim.scenario.disturbances import Disturbances

__all__ = ["TERMINATE_ON", "RectformEnv", "parallel_env"]

#: What ends an agent's episode: any contact ends everyone's; a contact ends its agents'
#: (they are then held at rest, obstacles to the others); contacts end nothing.
TERMINATE_ON = ("any_contact", "own_contact", "never")


def parallel_env(scenario: str | Path | Scenario | Setup, seed: int | None = None, *,
                 reward: Reward | None = None,
                 terminate_on: Literal["any_contact", "own_contact", "never"] = "any_contact",
                 max_neighbors: int = 8, u_max: float | None = None,
                 duration: float | None = None,
                 render_mode: Literal["rgb_array"] | None = None,
                 command: str | None = None) -> RectformEnv:
    """A PettingZoo ``ParallelEnv`` over a scenario file, ``Scenario`` or ``Setup``.

    Parameters
    ----------
    scenario : path, Scenario or Setup
        What to simulate; its agents' names are the ``possible_agents``.
    seed : int, optional
        The seed of ``reset()`` without one (default: the scenario's).
    reward : callable, optional
        ``Transition -> (n,) floats`` (:mod:`sim.env.rewards`); default :class:`Progress`.
    terminate_on : {"any_contact", "own_contact", "never"}
        ``any_contact`` (default): a pymunk contact terminates every agent.
        ``own_contact``: only the agents in it, which are then held at rest by their
        actuators (a braking command, what the others meet as an obstacle).
    max_neighbors : int
        K, the rows of nearest agent pairs and of nearest obstacles in an observation.
    u_max : float, optional
        The actuators' limit on ``|u|`` (m/s^2): it bounds the action space and is
        applied as ``disturbances.actuation.max_accel`` (the saturation stage clips and
        counts). Default: the scenario's ``max_accel``, if it sets one; else unbounded.
    duration : float, optional
        Truncate the episode at this time (s) instead of the scenario's ``timing.duration``.
    render_mode : "rgb_array" or None
        ``render()`` returns an RGB frame of the run's renderer.
    command : str, optional
        What an action is, one of the commands the scenario's dynamics model takes
        (:mod:`sim.env.actions`): ``"acceleration"``, or ``"velocity"`` targets
        ``(v, omega)`` for a unicycle fleet. Default: what the scenario's controller
        commands.
    """
    return RectformEnv(scenario, seed=seed, reward=reward, terminate_on=terminate_on,
                       max_neighbors=max_neighbors, u_max=u_max, duration=duration,
                       render_mode=render_mode, command=command)


class RectformEnv(ParallelEnv[str, dict[str, NDArray[np.float64]], NDArray[np.float64]]):
    """A scenario as a ``ParallelEnv``; build it with :func:`parallel_env`.

    Attributes
    ----------
    simulation : Simulation
        The run under way (its :meth:`~sim.Simulation.result` is this episode's summary).
    command : Command
        What an action is (:mod:`sim.env.actions`).
    layout : Layout
        What an observation holds (:mod:`sim.env.observations`).
    state_space : Box
        The space of :meth:`state`.
    """

    metadata: ClassVar[dict[str, Any]] = {"name": "rectform_v0",
                                          "render_modes": ["rgb_array"]}
    simulation: Simulation
    setup: Setup
    task: Task

    def __init__(self, scenario: str | Path | Scenario | Setup, *, seed: int | None,
                 reward: Reward | None, terminate_on: str, max_neighbors: int,
                 u_max: float | None, duration: float | None,
                 render_mode: str | None, command: str | None = None) -> None:
        if terminate_on not in TERMINATE_ON:
            raise ValueError(f"terminate_on = {terminate_on!r}; allowed: "
                             + ", ".join(TERMINATE_ON))
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode = {render_mode!r}; allowed: 'rgb_array' or None")
        if duration is not None and (isinstance(duration, bool)
                                     or not isinstance(duration, int | float)
                                     or not (math.isfinite(duration) and duration > 0)):
            raise ValueError(f"duration = {duration!r}; allowed: a time > 0 (s) or None")
        self._source, self._seed = scenario, seed
        self._reward: Reward = reward if reward is not None else Progress()
        self.terminate_on, self.render_mode = terminate_on, render_mode
        self._u_max, self._duration, self._command = u_max, duration, command
        self._renderer: Any = None
        self._start(seed)
        s = self.setup
        self.possible_agents = list(s.names)
        self.agents = list(self.possible_agents)
        # the spaces are fixed for the environment's life: the graphs, the links and the
        # messages are the scenario's, whatever the seed draws
        self.layout = Layout(self.task, tuple(self._st.inbox), max_neighbors)
        self._obs_spaces = {a: self.layout.space() for a in self.possible_agents}
        self._act_spaces = {a: self.command.space() for a in self.possible_agents}
        self.state_space = Box(-np.inf, np.inf, (s.n, 5), np.float64)

    # -- the ParallelEnv API ---------------------------------------------------------------

    def observation_space(self, agent: str) -> Dict:
        """One agent's observation space (the same object every call)."""
        return self._obs_spaces[self._known(agent)]

    def action_space(self, agent: str) -> Box:
        """One agent's action space (the same object every call)."""
        return self._act_spaces[self._known(agent)]

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, dict[str, NDArray[np.float64]]], dict[str, dict[str, Any]]]:
        """Start an episode: the scenario drawn with ``seed`` (default: the constructor's,
        else the scenario's), at t = 0. ``options`` is accepted and not used."""
        self._start(seed)
        s, st = self.setup, self._st
        assert st.truth is not None
        self.agents = list(self.possible_agents)
        live = list(range(s.n))
        return self._observations(live), self._infos(
            live, None, np.zeros(s.n, np.int64),
            lost_links(st.truth.near, s.links, s.gains.R_m, s.n))

    def _start(self, seed: int | None) -> None:
        """A new run at t = 0, observed up to its first command."""
        setup = self._prepared(resolve(self._source, self._seed if seed is None else seed))
        if hasattr(self, "simulation"):
            self.close()  # another seed may draw other sizes: a renderer of its own
        self.simulation = Simulation(setup)
        self.setup, self.task = setup, self.simulation.sensor.task
        dynamics = self.simulation.world.dynamics
        self.command: Command = command_for(
            dynamics.model, _limit(setup), dynamics.kind if self._command is None
            else self._command)
        dynamics.accept(self.command.kind)  # the actions replace the controller's command
        self._fit = FormationFit(setup.law.beta)
        self._live = np.ones(setup.n, bool)
        self._frozen = np.zeros(setup.n, bool)
        self._st: Step = self.simulation.observe()
        self._error = float(self._fit(self._st.p)[2])

    def step(self, actions: Mapping[str, object]) -> tuple[
            dict[str, dict[str, NDArray[np.float64]]], dict[str, float], dict[str, bool],
            dict[str, bool], dict[str, dict[str, Any]]]:
        """One control step under ``actions`` (one per agent of :attr:`agents`).

        At the duration every agent is truncated and the run is closed as ``rectform run``
        closes it: the command recorded at t = duration, which nothing applies, is the
        scenario controller's.

        Raises
        ------
        SimulationError
            The state became non-finite (the summary then says ``diverged``).
        """
        if not self.agents:
            raise RuntimeError("the episode is over; call reset() to start another")
        s, sim, st = self.setup, self.simulation, self._st
        a = self.command.commands(actions, s.names, self._live)
        # at rest within one step: the braking acceleration, or zero velocity targets
        a[self._frozen] = (0.0 if self.command.kind == VELOCITY
                           else -st.v[self._frozen] / s.dt)
        st.a = a
        info = sim.step()
        st = self._st = sim.observe()
        assert st.truth is not None
        error = float(self._fit(st.p)[2])
        tr = Transition(s, info, st.t, st.p, st.phi, st.v, st.truth.near, st.contacts,
                        self._error, error)
        self._error = error
        rewards = np.asarray(self._reward(tr), float)
        if rewards.shape != (s.n,):
            raise ValueError(f"reward returned shape {rewards.shape}; allowed: ({s.n},), one "
                             "float per agent")
        touched = contact_counts(st.contacts, s.n)
        ended = self._terminated(touched)
        last = st.k >= sim.steps
        live = [i for i in range(s.n) if self._live[i]]
        names = [s.names[i] for i in live]
        out = (self._observations(live), {s.names[i]: float(rewards[i]) for i in live},
               {s.names[i]: bool(ended[i]) for i in live}, dict.fromkeys(names, last),
               self._infos(live, info, touched,
                           lost_links(st.truth.near, s.links, s.gains.R_m, s.n)))
        self._live &= ~ended
        self._frozen |= ended
        if last:
            self._live[:] = False
            sim.step()  # the command at t = duration, which nothing applies: the controller's
        self.agents = [n for n, alive in zip(s.names, self._live, strict=True) if alive]
        return out

    def render(self) -> NDArray[np.uint8] | None:
        """The current state drawn by the run's renderer, (h, w, 3) uint8 RGB."""
        if self.render_mode is None:
            logger.warn("render() without render_mode='rgb_array' draws nothing")
            return None
        from sim.video.frames import scene
        from sim.video.renderer import Renderer
        from sim.video.scene import Frame
        st = self._st
        if self._renderer is None:
            self._renderer = Renderer(scene(self.setup), size=self.setup.video.size)
        assert st.truth is not None and st.report is not None
        frame = Frame(st.t, st.p, st.phi, link_d=st.truth.near.link_d,
                      avoid_active=st.report.active,
                      hud={"formation error": f"{self._error:.3g}"},
                      failed=self._frozen | (st.failed if st.failed.size else False))
        return np.asarray(self._renderer.draw(frame, order="rgb"))

    def close(self) -> None:
        """Drop the pymunk spaces and the renderer."""
        self.simulation.close()
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def state(self) -> NDArray[np.float64]:
        """The fleet's true poses and velocities, rows ``(x, y, phi, vx, vy)``."""
        st = self._st
        return np.column_stack([st.p.real, st.p.imag, st.phi, st.v.real, st.v.imag])

    # -- beyond the API ----------------------------------------------------------------

    @property
    def observation(self) -> Observation:
        """The controller :class:`Observation` of the current step, all agents at once
        (what a centralized policy reads; each agent's observation is its rows of it)."""
        assert self._st.observation is not None
        return self._st.observation

    def _known(self, agent: str) -> str:
        if agent not in self._obs_spaces:
            raise KeyError(f"no agent {agent!r}; allowed: {', '.join(self.possible_agents)}")
        return agent

    def _prepared(self, s: Setup) -> Setup:
        """The setup with this environment's duration and actuator limit."""
        if self._duration is not None:
            s = replace(s, duration=float(self._duration))
        if self._u_max is None:
            return s
        acceleration(self._u_max)  # a valid limit, else ValueError naming u_max
        d = s.disturbances or Disturbances()
        given = d.actuation.max_accel
        if given and given != self._u_max:
            raise ValueError(f"u_max = {self._u_max!r} but the scenario's "
                             f"disturbances.actuation.max_accel is {given!r}; allowed: that "
                             "value or None")
        act = d.actuation.model_copy(update={"max_accel": float(self._u_max)})
        return replace(s, disturbances=d.model_copy(update={"actuation": act}))

    def _terminated(self, touched: NDArray[np.int64]) -> NDArray[np.bool_]:
        """Which live agents this step's contacts end."""
        if self.terminate_on == "never":
            return np.zeros(self.setup.n, bool)
        if self.terminate_on == "any_contact":
            return self._live & bool(touched.any())
        return self._live & (touched > 0)

    def _observations(self, live: list[int]) -> dict[str, dict[str, NDArray[np.float64]]]:
        obs = self.layout.observe(self.observation, live)
        return {self.setup.names[i]: x for i, x in obs.items()}

    def _infos(self, live: list[int], info: StepInfo | None, touched: NDArray[np.int64],
               lost: NDArray[np.int64]) -> dict[str, dict[str, Any]]:
        """What the summary counts of this step, per agent; nothing of wall time."""
        events = {} if info is None else {k: float(x) for k, x in info.events.items()}
        counts = {} if info is None else {k: int(x) for k, x in info.report.counts.items()}
        return {self.setup.names[i]: {
            "t": float(self._st.t), "formation_error": self._error,
            "contacts": int(touched[i]), "links_lost": int(lost[i]),
            "frozen": bool(self._frozen[i]), "events": dict(events), "counts": dict(counts)}
            for i in live}


def _limit(s: Setup) -> float | None:
    """The actuators' limit on ``|u|``: ``disturbances.actuation.max_accel`` (0: none)."""
    given = s.disturbances.actuation.max_accel if s.disturbances is not None else 0.0
    return float(given) if given else None
