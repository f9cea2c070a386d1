"""A controller held to the protocol before it is compared: ``rectform check-controller``.

A run already stops on a return it cannot use (:func:`sim.pipeline.step.checked_control`);
this also checks what a run cannot see by itself, as gymnasium's environment checker does
for environments:

``protocol``
    every ``step`` returns ``(n,)`` finite accelerations and a :class:`Report` whose
    ``active`` is ``(n,)`` bool, ``counts`` ints and ``maxima`` numbers by name, and every
    ``broadcast`` ``(n,)`` finite complex messages by name;
``observation``
    neither leaves a change in the observation it was given (the arrays are the run's);
``deterministic``
    a second instance, reset with the same task and given the same calls in the same
    order, returns the same bits (a run is reproducible only with such a controller).

The controller runs a scenario (by default :data:`SCENARIO`, six boxes swapping into a
hexagon) in the simulator as a run would, its calls recorded.
"""

from __future__ import annotations

import copy
import dataclasses
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from controllers.protocol import Controller, observed
from controllers.registry import make_controller
from sim.compare.contenders import Contender, parse_controllers
from sim.compare.errors import CompareError
from sim.core.errors import shown
from sim.pipeline.simulation import Simulation
from sim.pipeline.step import SimulationError
from sim.scenario import ScenarioError, load, loads

__all__ = ["SCENARIO", "Finding", "check_controller"]

#: Six boxes reach a hexagon, two of them starting swapped, beside a post: within the first
#: second two boxes come, and one box starts, within ``R_a``, where the barriers act.
SCENARIO = """\
name: check_controller
seed: 3
agents: {generator: formation, count: 6, size: [0.6, 0.3], scale: 1.2, swap: [[0, 1]]}
formation: {polygon: {radius: 1.0}}
sensing: {circulant: [1, 2]}
gains: {alpha: auto, mu1: auto, mu2: auto, mu3: 5.0, mu4: 1.0, r_a: 0.1, R_a: 0.6,
        r_m: 4.5, R_m: 6.0, eps: 0.2}
obstacles: [{centre: [2.1, 0.0], size: [0.4, 1.0], name: post}]
timing: {duration: 2.0, dt: 0.01}
"""


@dataclass(frozen=True)
class Finding:
    """One check: its name, whether it held, and what was seen."""

    name: str
    passed: bool
    detail: str


def check_controller(spec: str, scenario: str | Path | None = None,
                     steps: int = 100) -> list[Finding]:
    """Run the controller ``spec`` (a word of ``rectform compare --controllers``: ``cbf``,
    ``cbf:braking``, ``package.module:Class``) for ``steps`` control steps of ``scenario``
    (a file; default :data:`SCENARIO`) and check it (the module's docstring).

    Raises
    ------
    CompareError
        ``spec`` names no controller, or the controller or scenario refuses the other.
    """
    base = loads(SCENARIO, source="check_controller") if scenario is None else load(scenario)
    contenders = parse_controllers(spec, base)
    if len(contenders) != 1:
        raise CompareError(f"got {spec!r}; allowed: one controller to check, a word of "
                           "rectform compare's --controllers")
    (c,) = contenders
    with warnings.catch_warnings():  # what the scenario's checks say is not the controller's
        warnings.simplefilter("ignore")
        try:
            sim = Simulation(base.with_controller(c.kind, c.target, dict(c.options)))
        except ScenarioError as exc:
            raise CompareError(str(exc)) from None
        calls = _Recorder(sim.controller)
        failure = None
        try:
            for _ in range(min(steps, sim.steps)):
                sim.step()
        except (SimulationError, ValueError) as exc:  # the run's checks of what it was given
            failure = str(exc)
        twin = _replay(c, sim, calls.log)
    n = sim.setup.n
    bad = failure or next(filter(None, (_problem(kind, out, n) for kind, _, out in calls.log)),
                          None)
    return [
        Finding("protocol", bad is None, bad or f"{calls.steps} steps and broadcasts of "
                f"{n} agents: (n,) finite accelerations and a Report, messages (n,) complex"),
        Finding("observation", calls.changed is None,
                calls.changed or "every observation was left as it was given"),
        twin,
    ]


class _Recorder:
    """Wraps a controller's ``step`` and ``broadcast`` on the instance: each call's
    observation (a copy, taken before) and return are logged, and the first change a call
    left in its observation noted."""

    def __init__(self, ctrl: Controller) -> None:
        self.log: list[tuple[str, Any, Any]] = []
        self.changed: str | None = None
        self.steps = 0
        step, broadcast = ctrl.step, ctrl.broadcast

        def logged_step(obs: Any) -> Any:
            before = copy.deepcopy(obs)
            out = step(obs)
            self._note(f"step at t = {obs.t:.4f} s", before, obs)
            self.log.append(("step", before, copy.deepcopy(out)))
            self.steps += 1
            return out

        def logged_broadcast() -> Any:
            out = broadcast()
            self.log.append(("broadcast", None, copy.deepcopy(out)))
            return out

        ctrl.step, ctrl.broadcast = logged_step, logged_broadcast  # type: ignore[method-assign]

    def _note(self, call: str, before: Any, after: Any) -> None:
        where = _difference(before, after, "obs")
        if where is not None and self.changed is None:
            self.changed = f"{call} changed {where} of its observation"


def _replay(c: Contender, sim: Simulation, log: list[tuple[str, Any, Any]]) -> Finding:
    """A fresh instance given the logged calls: the first return that differs, if any."""
    twin = make_controller(c.kind, c.target, dict(c.options), engine=sim.engine.law)
    twin.reset(observed(sim.setup.task(), twin))
    for k, (kind, obs, out) in enumerate(log):
        again = twin.step(copy.deepcopy(obs)) if kind == "step" else twin.broadcast()
        where = _difference(out, again, kind)
        if where is not None:
            return Finding("deterministic", False, f"call {k + 1} ({kind}) returned other bits "
                           f"the second time, at {where}, from the same task and calls")
    return Finding("deterministic", True, f"a second instance returned the same bits in all "
                   f"{len(log)} calls")


def _problem(kind: str, out: Any, n: int) -> str | None:
    """What is wrong with a ``step`` or ``broadcast`` return of ``n`` agents, if anything."""
    if kind == "broadcast":
        if not isinstance(out, dict):
            return f"broadcast returned {shown(out)}; allowed: a dict of messages by name"
        for name, x in out.items():  # the shape: the sensor refuses another as it delivers
            a = np.asarray(x)
            if not isinstance(name, str) or a.dtype.kind not in "iufc" \
                    or not np.isfinite(a).all():
                return (f"broadcast message {shown(name)} is {shown(x)}; allowed: ({n},) "
                        "finite numbers by a str name")
        return None
    report = out[1]
    if not (isinstance(report.active, np.ndarray) and report.active.shape == (n,)
            and report.active.dtype == bool):
        return f"Report.active is {shown(report.active)}; allowed: ({n},) bool"
    for field, kinds in (("counts", (int, np.integer)), ("maxima", (int, float, np.number))):
        for name, x in getattr(report, field).items():
            if not isinstance(name, str) or isinstance(x, bool) or not isinstance(x, kinds):
                return (f"Report.{field}[{shown(name)}] is {shown(x)}; allowed: "
                        f"{'an int' if field == 'counts' else 'a number'} by a str name")
    return None


def _difference(a: Any, b: Any, path: str) -> str | None:
    """The first place where ``a`` and ``b`` differ, bit for bit (None if nowhere)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        same = a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
        return None if same else path
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            return path
        for f in dataclasses.fields(a):
            where = _difference(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
            if where is not None:
                return where
        return None
    if isinstance(a, dict | tuple | list):
        if type(a) is not type(b) or len(a) != len(b):
            return path
        keys = list(a) if isinstance(a, dict) else range(len(a))
        if isinstance(a, dict) and set(a) != set(b):
            return path
        for key in keys:
            where = _difference(a[key], b[key], f"{path}[{key!r}]")
            if where is not None:
                return where
        return None
    if a is None or isinstance(a, bool | int | float | complex | str | np.generic):
        same = type(a) is type(b) and (a == b or (a != a and b != b))  # NaN is NaN here
        return None if same else path
    if type(a) is not type(b):
        return path
    if hasattr(a, "__dict__"):  # a controller's own detail object: its attributes
        return _difference(vars(a), vars(b), path)
    return None if repr(a) == repr(b) else path
