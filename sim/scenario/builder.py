"""A validated scenario resolved into a :class:`Setup`: :func:`build`.

Randomness: the seed (the file's ``seed``, or the ``seed`` argument) governs every random
choice through three independent streams spawned from one ``numpy.random.SeedSequence``:
the agent generators, the complex weights of the formation law, and the ``randomize:``
draws. With a ``randomize:`` block, draws are tried until one passes every check (at most
``max_attempts``); checks that no draw can change run once, before the first draw.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

import sim.scenario.bodies as bodies
import sim.scenario.checks as checks
import sim.scenario.disturbances as disturbances
import sim.scenario.law as law
import sim.scenario.memory as memory
from controllers.composite import Rectangles, SafetyGains
from controllers.formation import FormationLaw
from sim.scenario.document import ScenarioSpec
from sim.scenario.dynamics import per_agent
from sim.scenario.errors import ScenarioError, Where, fmt
from sim.scenario.gains import GainsSpec
from sim.scenario.leaders import LinearSpec, WaypointsSpec
from sim.scenario.randomize import Draw, draw, magnitudes
from sim.scenario.setup import S, Setup
from sim.scenario.trajectory import Linear, Trajectory, Waypoints

__all__ = ["build"]


@dataclass(frozen=True)
class _Resolved:
    """What every draw shares: the nominal agents, obstacles, graphs, leaders, observers."""

    beta: NDArray[np.complex128]
    nominal: bodies.Bodies
    obstacles: Rectangles
    obstacle_names: tuple[str, ...]
    sensing: NDArray[np.int64]
    comm: NDArray[np.int64] | None
    a: NDArray[np.float64] | None
    leaders: tuple[int, ...]
    p_tilde0: NDArray[np.complex128]
    v_tilde0: NDArray[np.complex128]
    weights_seed: np.random.SeedSequence
    at: Where

    @property
    def n(self) -> int:
        return self.beta.size

    def law(self, alpha: float | Literal["auto"]) -> FormationLaw:
        return law.formation_law(self.beta, self.sensing, self.comm, self.a, alpha,
                                 self.leaders, self.weights_seed, self.at)


@dataclass(frozen=True)
class _Accepted:
    """The draw that passed every check, and what it resolved to."""

    agents: bodies.Bodies
    gains: GainsSpec
    safety: SafetyGains
    law: FormationLaw
    links: NDArray[np.int64]
    draw: Draw


def build(scenario: S, seed: int | None = None) -> Setup[S]:
    """Resolve a scenario into arrays, the law and the gains, after every check.

    Parameters
    ----------
    scenario : Scenario
        The validated scenario.
    seed : int, optional
        Overrides the file's ``seed`` (``rectform run --seed``, sweeps).

    Returns
    -------
    Setup
        Everything a run needs.

    Raises
    ------
    ScenarioError
        When a semantic check fails (each names the field, the value and what is
        allowed), or when no ``randomize:`` draw in ``max_attempts`` is valid.

    Warns
    -----
    ScenarioWarning
        When mu3 is below the safety bound of docs/paper.md §4 for the initial closing speeds,
        or when two boxes start within r_a of each other.
    """
    at = scenario.where()
    seed = _seed(seed, scenario.seed, at)
    ss_agents, ss_weights, ss_draws = np.random.SeedSequence(seed).spawn(3)
    fixed = _resolve(scenario, np.random.default_rng(ss_agents), ss_weights, at)
    checks.check_expect(scenario.expect, law.link_pairs(fixed.sensing, fixed.comm), at)
    accepted = _draw_until_valid(scenario, fixed, np.random.default_rng(ss_draws), at)
    checks.warn(accepted.agents, accepted.safety, fixed.obstacles, at, fixed.obstacle_names)
    setup = _setup(scenario, seed, fixed, accepted)
    checks.controller(setup, at)
    return setup


def _seed(seed: object, default: int, at: Where) -> int:
    if seed is None:
        return default
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not (
        0 <= seed < 2**63
    ):
        raise at.error(("seed",), f"got {fmt(seed)} (seed argument); allowed: an integer "
                       "0 <= seed < 2^63", "seed")
    return int(seed)


def _per_agent(value: tuple[float, float] | list[tuple[float, float]], n: int,
               path: tuple[str, ...], at: Where) -> NDArray[np.complex128]:
    """``[x, y]`` for every agent, or one ``[x, y]`` per agent, as complex numbers."""
    if isinstance(value, tuple):
        return np.full(n, complex(value[0], value[1]))
    if len(value) != n:
        raise at.error(path, f"got {len(value)} vectors; allowed: one [x, y] for all agents "
                       f"or one per agent ({n})", "count")
    return np.array([complex(x, y) for x, y in value], complex).reshape(n)


def _resolve(sc: ScenarioSpec, rng: np.random.Generator, weights_seed: np.random.SeedSequence,
             at: Where) -> _Resolved:
    n = len(sc.agents) if isinstance(sc.agents, list) else sc.agents.count
    memory.check(n, sc.timing, at)
    beta = law.beta(sc.formation, n, at)
    nominal = bodies.agents(sc.agents, beta, rng, at)
    obstacles, obstacle_names = bodies.obstacles(sc.obstacles)
    checks.check_names(nominal, obstacle_names, at)
    sensing = law.sensing(sc.sensing, n, at)
    comm, a = law.communication(sc.communication, n, sensing, at)
    leaders = law.leader_indices(sc.leaders, nominal.names, at)
    return _Resolved(
        beta=beta, nominal=nominal, obstacles=obstacles, obstacle_names=obstacle_names,
        sensing=sensing, comm=comm, a=a, leaders=leaders,
        p_tilde0=_per_agent(sc.initial.p_tilde, n, ("initial", "p_tilde"), at),
        v_tilde0=_per_agent(sc.initial.v_tilde, n, ("initial", "v_tilde"), at),
        weights_seed=weights_seed, at=at,
    )


def _fixed_checks(sc: ScenarioSpec, r: _Resolved, at: Where) -> FormationLaw | None:
    """Before the first draw, the checks no draw can change; the law when no draw can."""
    rz = sc.randomize
    assert rz is not None
    fixed_law = None
    if not rz.gains:
        checks.safety(sc.gains, frozenset(), at)
    if "alpha" not in rz.gains:
        fixed_law = r.law(sc.gains.alpha)
    if not (rz.position or rz.heading or rz.size or "R_m" in rz.gains):
        checks.check_geometry(r.nominal, checks.safety(sc.gains, frozenset(), at),
                              law.links(fixed_law or r.law(sc.gains.alpha)), r.obstacles, at,
                              r.obstacle_names)
    return fixed_law


def _attempt(sc: ScenarioSpec, r: _Resolved, d: Draw, fixed_law: FormationLaw | None,
             at: Where) -> _Accepted:
    """One draw through every check (ScenarioError when it fails one)."""
    agents = r.nominal if sc.randomize is None else bodies.perturbed(r.nominal, d, at)
    gains = checks.drawn_gains(sc.gains, d.gains, at)
    safety = checks.safety(gains, frozenset(d.gains), at)
    the_law = fixed_law if fixed_law is not None else r.law(gains.alpha)
    links = law.links(the_law)
    checks.check_geometry(agents, safety, links, r.obstacles, at, r.obstacle_names)
    return _Accepted(agents, gains, safety, the_law, links, d)


def _draw_until_valid(sc: ScenarioSpec, r: _Resolved, rng: np.random.Generator,
                      at: Where) -> _Accepted:
    rz = sc.randomize
    if rz is None:
        return _attempt(sc, r, Draw.identity(r.n), None, at)
    fixed_law = _fixed_checks(sc, r, at)
    failures: Counter[str] = Counter()
    last: ScenarioError | None = None
    for _ in range(rz.max_attempts):
        try:
            return _attempt(sc, r, draw(rz, r.n, rng), fixed_law, at)
        except ScenarioError as e:
            failures[e.issues[0].code] += 1
            last = e
    assert last is not None
    tally = ", ".join(f"{k}: {c}" for k, c in failures.most_common())
    raise at.error(
        ("randomize",),
        f"no valid draw in {rz.max_attempts} attempts ({tally}); allowed: a randomize "
        "block that can produce a valid scenario (smaller spreads or more "
        f"max_attempts); the last draw failed with: {last.issues[0]}",
        "randomize",
    )


def _trajectory(spec: LinearSpec | WaypointsSpec, p0: complex) -> Trajectory:
    if isinstance(spec, LinearSpec):
        return Linear(p0, complex(*spec.velocity))
    return Waypoints(np.array(spec.points, float))


def _stem(source: str) -> str:
    return "scenario" if source.startswith("<") else Path(source).stem


def _setup(sc: S, seed: int, r: _Resolved, acc: _Accepted) -> Setup[S]:
    ro = bodies.read_only
    ag = acc.agents
    leaders = tuple(
        (idx, _trajectory(spec.trajectory, complex(ag.p[idx])))
        for idx, spec in zip(r.leaders, sc.leaders or (), strict=True)
    )
    p_tilde0, v_tilde0 = r.p_tilde0.copy(), r.v_tilde0.copy()
    for idx, traj in leaders:
        p_tilde0[idx] = 0.0
        v_tilde0[idx] = traj.reference(0.0)[1]
    timing = sc.timing
    return Setup(
        name=sc.name or (sc.path.stem if sc.path else _stem(sc.source)),
        source=sc.path, seed=seed,
        p0=ro(ag.p), phi0=ro(ag.phi), v0=ro(ag.v), lengths=ro(ag.l), widths=ro(ag.w),
        masses=ro(ag.m), colours=ro(ag.colours), names=ag.names,
        law=acc.law, gains=acc.safety,
        obstacles=r.obstacles, obstacle_names=r.obstacle_names, links=ro(acc.links),
        leaders=leaders, leader_kp=acc.gains.leader_kp, leader_kd=acc.gains.leader_kd,
        p_tilde0=ro(p_tilde0), v_tilde0=ro(v_tilde0),
        duration=timing.duration, dt=timing.dt, substeps=timing.substeps,
        sample_hz=timing.sample_hz,
        clearance_radius=(sc.audit.clearance_radius
                          if sc.audit.clearance_radius is not None else acc.safety.R_a),
        expect=sc.expect, video=sc.video, scenario=sc, controller=sc.controller,
        drawn=magnitudes(sc.randomize, acc.draw) if sc.randomize is not None else {},
        disturbances=sc.disturbances,
        dynamics=per_agent(sc.dynamics, len(ag.names), sc.where()),
        fault_agents=(() if sc.disturbances is None else
                      disturbances.check(sc.disturbances, ag.names, timing.duration,
                                         sc.where())),
    )
