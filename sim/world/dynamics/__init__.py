"""Dynamics models: how a body turns the command a controller returns into pymunk forces
and torques (docs/design.md, "Dynamics models").

One model per module; :data:`MODELS` names each by the ``dynamics.model`` of a scenario
file, so a new model is one module and one row here. The controllers' view of a model (its
command, its sampled map) is :class:`controllers.dynamics.Model`.
"""

from __future__ import annotations

import importlib

from sim.world.dynamics.base import Actuation, Bodies, Dynamics, Fleet, State, SubstepHook

__all__ = ["MODELS", "Actuation", "Bodies", "Dynamics", "Fleet", "State", "SubstepHook", "load"]

#: ``dynamics.model`` -> ``"module:Class"`` of a :class:`Dynamics` subclass.
MODELS: dict[str, str] = {
    "double_integrator": "sim.world.dynamics.double_integrator:DoubleIntegrator",
    "unicycle": "sim.world.dynamics.unicycle:Unicycle",
}


def load(name: str) -> type[Dynamics]:
    """The :class:`Dynamics` class of model ``name`` (a key of :data:`MODELS`).

    Raises
    ------
    KeyError
        ``name`` is not in the table (the scenario's validation names the allowed ones).
    """
    module, cls = MODELS[name].split(":")
    model: type[Dynamics] = getattr(importlib.import_module(module), cls)
    return model
