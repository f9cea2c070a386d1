"""A control step's substeps in one compiled call, for a model whose forces are held.

Each substep writes the held forces and torques into the bodies (chipmunk clears them after
every step) and calls ``cpSpaceStep``. From Python that is two calls per substep, and at ten
bodies each costs about what chipmunk's step of them does; :func:`hold` makes the same C
calls, in the same order, from compiled code. chipmunk still calls the world's collision
handlers, in Python, from inside its step: compiled code holds the GIL, which the handlers'
``cffi`` callbacks take again. Before each substep :func:`hold` writes its index into
``substep``, so a handler knows which substep it is called from.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, cast

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic
from numpy.typing import NDArray
from pymunk._chipmunk import ffi, lib

from controllers.kernels.cache import cached_njit
from sim.world.cpbody import apply

__all__ = ["SPACE_STEP", "address", "hold", "space_step"]

#: ``cpSpaceStep``'s address in this process (chipmunk's, as pymunk loaded it).
SPACE_STEP = int(ffi.cast("uintptr_t", ffi.addressof(lib, "cpSpaceStep")))


def address(space: Any) -> int:
    """The ``cpSpace`` address of a ``pymunk.Space``, valid while the space is alive."""
    return int(ffi.cast("uintptr_t", space._space))


@intrinsic
def _space_step(typingctx: Any, function: Any, space: Any, h: Any) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        void_p = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [void_p, ir.DoubleType()])
        step = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(step, [builder.inttoptr(args[1], void_p), args[2]])
        return context.get_dummy_value()

    return types.void(types.uintp, types.uintp, types.float64), codegen


#: ``space_step(SPACE_STEP, space, h)``, in compiled code only: ``cpSpaceStep(space, h)``.
space_step = cast("Callable[[Any, Any, float], None]", _space_step)


@cached_njit
def hold(step: int, space: int, bodies: NDArray[np.uintp], force: NDArray[np.complex128],
         torque: NDArray[np.float64], h: float, substeps: int,
         substep: NDArray[np.int64]) -> None:
    """``substeps`` steps of ``h`` of the space at ``space`` (:func:`address`), each after
    writing ``force`` and ``torque`` into ``bodies`` (:func:`sim.world.cpbody.apply`);
    ``step`` is :data:`SPACE_STEP`, ``substep[0]`` the index of the substep running."""
    for k in range(substeps):
        substep[0] = k
        apply(bodies, force, torque)
        space_step(np.uintp(step), np.uintp(space), h)
