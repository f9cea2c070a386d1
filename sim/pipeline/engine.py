"""What computes the law and the distances: the compiled kernels or the numpy reference.

A :class:`~sim.pipeline.simulation.Simulation` takes an :class:`Engine`; both give the same
numbers on every shipped scenario (``tests/sim/pipeline/test_compiled_runs.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

from controllers.composite import CompositeController
from controllers.kernels import CompiledController
from controllers.kernels import prediction as compiled_prediction
from controllers.kernels.controller import CompiledProximity
from controllers.prediction import NUMPY, Separation
from controllers.sensing import Proximity

__all__ = ["COMPILED", "REFERENCE", "Engine"]


@dataclass(frozen=True)
class Engine:
    """The class that computes the built-in controllers' law, the sensor's distances, and
    the tests of the prediction's scale bisections."""

    law: type[CompositeController]
    proximity: type[Proximity]
    separation: Separation


#: The numba kernels (the default).
COMPILED = Engine(CompiledController, CompiledProximity, compiled_prediction.COMPILED)
#: The numpy reference.
REFERENCE = Engine(CompositeController, Proximity, NUMPY)
