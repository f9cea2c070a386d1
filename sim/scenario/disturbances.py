"""The ``disturbances:`` block: what real robots have that the paper's agents do not.

Every key is optional and a value of 0 is the same as leaving it out: a disturbance that is
not set adds no stage to the control step (:mod:`sim.pipeline.assemble`). Units are SI;
latencies are held in whole control steps, ``k = floor(latency / dt + 1/2)`` (nearest,
halves up). docs/scenarios.md describes each key's semantics.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Annotated, Literal, Union

from annotated_types import Ge, Le, Lt
from pydantic import Discriminator, Field, Strict, Tag, model_validator

from sim.scenario.errors import Where, agent_index, fail
from sim.scenario.fields import AgentRef, Model, NonNeg, Num, Pos, Vec2, is_list, tagger

__all__ = ["EFFECTS", "SLOTS", "STAGES", "Actuation", "Comms", "Disturbances", "Environment",
           "Fault", "Gust", "Sensing", "Stage", "check", "effects", "latency_steps", "stages"]

Probability = Annotated[float, Strict(), Ge(0), Lt(1)]
Seconds = Annotated[float, Strict(), Ge(0), Le(3600.0)]
Span = tuple[Seconds, Seconds]
Latency = Annotated[
    Union[Annotated[Seconds, Tag("number")], Annotated[Span, Tag("range")]],  # noqa: UP007
    Discriminator(
        tagger(number=lambda v: isinstance(v, int | float) and not isinstance(v, bool),
               range=is_list),
        custom_error_type="latency",
        custom_error_message="a latency >= 0 (s) or a range [min, max] with 0 <= min <= max",
    ),
]
BiasAngles = Annotated[
    Union[Annotated[NonNeg, Tag("number")], Annotated[list[Num], Tag("list")]],  # noqa: UP007
    Discriminator(
        tagger(number=lambda v: isinstance(v, int | float) and not isinstance(v, bool),
               list=is_list),
        custom_error_type="heading_bias",
        custom_error_message="a standard deviation >= 0 (rad) or a list of angles (rad), one "
        "per agent",
    ),
]


def latency_steps(seconds: float, dt: float) -> int:
    """A latency in whole control steps: the nearest, halves rounded up."""
    return int(seconds / dt + 0.5)


class Actuation(Model):
    """What the actuators do to the controller's accelerations, in this order."""

    gain_noise: NonNeg = Field(0.0, description="Std of a per-agent gain error, drawn once: "
                               "the actuation is multiplied by 1 + gain_noise * N(0, 1).")
    noise: NonNeg = Field(0.0, description="Std of Gaussian noise added per world axis "
                          "(m/s^2), drawn per control step and held over it.")
    rate_limit: NonNeg = Field(0.0, description="Largest change of the actuation per second "
                               "(m/s^3); 0: none.")
    max_accel: NonNeg = Field(0.0, description="Saturation of |u| (m/s^2); 0: none.")
    latency: Seconds = Field(0.0, description="Actuation delay (s), held in control steps.")


class Sensing(Model):
    """What the sensors report instead of the true state."""

    noise: NonNeg = Field(0.0, description="Std of Gaussian noise (m) per world axis on each "
                          "sensed pose, drawn per agent per step.")
    heading_noise: NonNeg = Field(0.0, description="Std of Gaussian noise (rad) on each "
                                  "sensed heading, per agent per step.")
    dropout: Probability = Field(0.0, description="Probability that a sensed neighbour is "
                                 "missing for a step (its last sensed value is held).")
    latency: Seconds = Field(0.0, description="Sensing delay (s), held in control steps.")
    heading_bias: BiasAngles = Field(0.0, description="Compass misalignment: agent i measures "
                                     "in a frame rotated by theta_i, drawn once from N(0, "
                                     "heading_bias^2), or given as a list (rad).")


class Comms(Model):
    """The channels between agents."""

    latency: Latency = Field(0.0, description="Message latency (s), or [min, max] drawn "
                             "uniformly per message; held in control steps.")
    loss: Probability = Field(0.0, description="Probability that a message is lost.")

    @model_validator(mode="after")
    def _span(self) -> Comms:
        if isinstance(self.latency, tuple) and self.latency[0] > self.latency[1]:
            raise fail(("latency",), list(self.latency), "a range [min, max] with min <= max")
        return self


class Fault(Model):
    """One agent failing at a time."""

    agent: AgentRef = Field(
        description="The failing agent (index or name).")
    at: Seconds = Field(description="When it fails (s), within the run.")
    kind: Literal["halt", "coast", "freeze", "silent"] = Field(
        description="halt: brakes to rest within halt_time, then holds still; coast: no "
        "force, it drifts; freeze: holds its last actuation; silent: moves on, stops sending.")
    halt_time: Pos = Field(1.0, description="halt: seconds to come to rest.")


class Gust(Model):
    """Gusts: an Ornstein-Uhlenbeck process added to the wind, per world axis."""

    std: NonNeg = Field(description="Stationary standard deviation (m/s).")
    tau: Pos = Field(description="Correlation time (s).")


class Environment(Model):
    """Wind: a drag force on each box's projected side, after the actuators."""

    wind: Vec2 = Field((0.0, 0.0), description="Wind velocity [x, y] (m/s).")
    gust: Gust | None = Field(None, description="Gusts {std, tau} added to the wind.")
    drag: Pos = Field(0.6, description="Drag coefficient (kg/m^3): force = drag * projected "
                      "side (m) * |w - v| (w - v), per metre of box height.")


class Disturbances(Model):
    """What hits a run: actuation, sensing, communication, faults, environment."""

    actuation: Actuation = Field(default_factory=Actuation, description="Actuator limits, "
                                 "noise and delay.")
    sensing: Sensing = Field(default_factory=Sensing, description="Sensor noise, dropout, "
                             "delay, compass misalignment.")
    comms: Comms = Field(default_factory=Comms, description="Message latency and loss.")
    faults: list[Fault] = Field(default_factory=list, description="Agents failing mid-run.")
    environment: Environment = Field(default_factory=Environment, description="Wind and "
                                     "gusts.")


def check(d: Disturbances, names: tuple[str, ...], duration: float,
          at: Where) -> tuple[int, ...]:
    """The checks that need the built scenario; returns each fault's agent index.

    Raises
    ------
    ScenarioError
        A latency longer than the run, a fault outside the run, on an agent that does not
        exist or on an agent that already has one, a heading_bias list of the wrong length.
    """
    n = len(names)
    spans = {("actuation", "latency"): d.actuation.latency,
             ("sensing", "latency"): d.sensing.latency}
    comms = d.comms.latency
    spans["comms", "latency"] = comms[1] if isinstance(comms, tuple) else comms
    for path, seconds in spans.items():
        if seconds > duration:
            raise at.error(("disturbances", *path), f"got {seconds:g}; allowed: a latency "
                           f"within the run (<= timing.duration = {duration:g} s)",
                           "disturbances")
    bias = d.sensing.heading_bias
    if isinstance(bias, list) and len(bias) != n:
        raise at.error(("disturbances", "sensing", "heading_bias"), f"got {len(bias)} angles; "
                       f"allowed: a number, or one angle per agent ({n})", "disturbances")
    agents: list[int] = []
    for k, f in enumerate(d.faults):
        where = ("disturbances", "faults", k)
        i = agent_index(f.agent, names, at, (*where, "agent"), "disturbances")
        if i in agents:
            raise at.error((*where, "agent"), f"got {f.agent!r}, which already has a fault; "
                           "allowed: one fault per agent", "disturbances")
        if f.at > duration:
            raise at.error((*where, "at"), f"got {f.at:g}; allowed: a time within the run "
                           f"(0 <= at <= timing.duration = {duration:g} s)", "disturbances")
        agents.append(i)
    return tuple(agents)


#: What a disturbance stage does to the loop: ``noise`` (random errors), ``latency`` (late
#: data), ``loss`` (missing data), ``fault`` (agents failing), ``bound`` (a limit on the
#: actuation, ``max_accel`` among them), ``force`` (a force besides the actuation).
EFFECTS = ("noise", "latency", "loss", "fault", "bound", "force")
#: Where a stage acts in the control step (sim/pipeline/assemble.py): after the world's
#: state is read and before the sensed view is formed, after it, on the messages, on the
#: actuation, on failing agents, on the world.
SLOTS = ("sensing_before", "sensing_after", "comms", "actuation", "faults", "environment")


@dataclass(frozen=True)
class Stage:
    """One kind of disturbance stage: its class (``"package.module:Class"``, imported when a
    run builds it), where it acts (:data:`SLOTS`), what it does (:data:`EFFECTS`) and when a
    ``disturbances:`` block switches it on (``on(block, dt)``)."""

    target: str
    slot: str
    effects: frozenset[str]
    on: Callable[[Disturbances, float], bool]


def _bias(d: Disturbances, dt: float) -> bool:
    b = d.sensing.heading_bias
    return isinstance(b, list) or bool(b)


def _comms(d: Disturbances, dt: float) -> bool:
    c = d.comms
    hi = c.latency[1] if isinstance(c.latency, tuple) else c.latency
    return bool(latency_steps(hi, dt) or c.loss or any(f.kind == "silent" for f in d.faults))


def _wind(d: Disturbances, dt: float) -> bool:
    e = d.environment
    return not (e.wind == (0.0, 0.0) and (e.gust is None or not e.gust.std))


#: The disturbance stages by name, in the order they act within each slot.
STAGES: dict[str, Stage] = {
    "sensing.latency": Stage("sim.pipeline.sensing:SensingDelay", "sensing_before",
                             frozenset({"latency"}),
                             lambda d, dt: bool(latency_steps(d.sensing.latency, dt))),
    "sensing.noise": Stage("sim.pipeline.sensing:PoseNoise", "sensing_before",
                           frozenset({"noise"}),
                           lambda d, dt: bool(d.sensing.noise or d.sensing.heading_noise)),
    "sensing.heading_bias": Stage("sim.pipeline.sensing:HeadingBias", "sensing_after",
                                  frozenset({"noise"}), _bias),
    "sensing.dropout": Stage("sim.pipeline.sensing:Dropout", "sensing_after",
                             frozenset({"loss"}), lambda d, dt: bool(d.sensing.dropout)),
    "comms": Stage("sim.pipeline.network:MessageNetwork", "comms",
                   frozenset({"latency", "loss"}), _comms),
    "actuation.gain_noise": Stage("sim.pipeline.actuation:GainError", "actuation",
                                  frozenset({"noise"}),
                                  lambda d, dt: bool(d.actuation.gain_noise)),
    "actuation.noise": Stage("sim.pipeline.actuation:ActuatorNoise", "actuation",
                             frozenset({"noise"}), lambda d, dt: bool(d.actuation.noise)),
    "actuation.rate_limit": Stage("sim.pipeline.actuation:RateLimit", "actuation",
                                  frozenset({"bound"}),
                                  lambda d, dt: bool(d.actuation.rate_limit)),
    "actuation.max_accel": Stage("sim.pipeline.actuation:Saturation", "actuation",
                                 frozenset({"bound"}),
                                 lambda d, dt: bool(d.actuation.max_accel)),
    "actuation.latency": Stage("sim.pipeline.actuation:ActuationDelay", "actuation",
                               frozenset({"latency"}),
                               lambda d, dt: bool(latency_steps(d.actuation.latency, dt))),
    "faults": Stage("sim.pipeline.faults:Faults", "faults", frozenset({"fault"}),
                    lambda d, dt: bool(d.faults)),
    "environment": Stage("sim.pipeline.environment:Wind", "environment",
                         frozenset({"force"}), _wind),
}


def stages(d: Disturbances | None, dt: float) -> list[str]:
    """The names of the stages ``d`` switches on (:data:`STAGES`), in their order."""
    if d is None:
        return []
    return [name for name, x in STAGES.items() if x.on(d, dt)]


def effects(d: Disturbances | None, dt: float) -> frozenset[str]:
    """What the stages ``d`` switches on do, together (:data:`EFFECTS`)."""
    return frozenset().union(*(STAGES[name].effects for name in stages(d, dt)))
