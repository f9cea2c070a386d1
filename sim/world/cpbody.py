"""chipmunk's bodies read and written in place by compiled code.

``pymunk.batch`` copies a body's fields through a C callback per body into records, and
back; a read or write that runs every step or substep (the state, the forces, a model's
velocities, the audit's placement of its copies) spends more on that copy than on its own
arithmetic. Compiled code can reach
the fields themselves: :func:`addresses` gives each body's ``cpBody`` and :func:`words`
makes one a pointer to its C doubles in compiled code.

pymunk's cffi interface leaves ``cpBody`` opaque, so the word offsets below are those of
``struct cpBody`` in the chipmunk pymunk 7 bundles (Munk2D, ``chipmunk_structs.h``: two
function pointers, then ``m, m_inv, i, i_inv, cog, p, v, f, a, w, t, transform``, every
float a C double). :func:`check_layout` compares them with pymunk's own accessors when
this module is imported, so a pymunk with another layout fails there, naming the field,
before any world steps.

Writing a field straight sets what pymunk's setters set (``cpBodySetVelocity`` and its
siblings also wake a sleeping body; a world never lets its bodies sleep).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, cast

import numpy as np
import pymunk
from numba import types
from numba.extending import intrinsic
from numpy.typing import NDArray
from pymunk._chipmunk import ffi

from controllers.kernels.cache import cached_njit

__all__ = ["ANGLE", "ANGULAR_VELOCITY", "CENTRE", "CENTRE_OF_GRAVITY", "FORCE", "ROTATION",
           "TORQUE", "TRANSLATION", "VELOCITY", "LayoutError", "addresses", "apply",
           "check_layout", "place", "pointer", "read_state", "words"]

#: Word (C double) offsets in ``struct cpBody``; vectors take two words, x then y.
#: ``cog``: the centre of gravity in body coordinates; ``p``: its position in the world.
CENTRE_OF_GRAVITY = 6
CENTRE = 8
VELOCITY = 10
FORCE = 12
ANGLE = 14
ANGULAR_VELOCITY = 15
TORQUE = 16
#: The body's transform ``a, b, c, d, tx, ty`` begins ``cos(angle), sin(angle)``: chipmunk
#: computes them whenever the angle changes, with the C library's ``cos`` and ``sin``
#: (numpy's ``exp(1j angle)`` rounds as they do).
ROTATION = 17
#: ``tx, ty``, from which chipmunk's ``cpBodyGetPosition`` (and pymunk's ``position``) gives
#: the body's position: ``(a 0 + c 0) + tx`` (:func:`read_state`).
TRANSLATION = 21


class LayoutError(RuntimeError):
    """The installed pymunk's ``cpBody`` does not hold a field where this module reads it."""


def addresses(bodies: Sequence[pymunk.Body]) -> NDArray[np.uintp]:
    """Each body's ``cpBody`` address, in order. Valid while the bodies are alive: a
    compiled pass must not reach them once their space has removed them."""
    return np.array([int(ffi.cast("uintptr_t", b._body)) for b in bodies], np.uintp)


def pointer(dtype: Any) -> Callable[[np.uintp], Any]:
    """An intrinsic of compiled code only: ``pointer(dtype)(address)`` is the memory at
    ``address`` as a pointer to ``dtype`` (a numba type) that code indexes."""
    typed = types.CPointer(dtype)

    @intrinsic
    def at(typingctx: Any, address: Any) -> Any:
        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return builder.inttoptr(args[0], context.get_value_type(typed))

        return typed(types.uintp), codegen

    return cast("Callable[[np.uintp], Any]", at)


#: ``words(address)``, in compiled code only: the C doubles of the ``cpBody`` at
#: ``address`` (an entry of :func:`addresses`) as a pointer that code indexes;
#: ``words(a)[VELOCITY]`` is the body's x velocity.
words = pointer(types.float64)


@cached_njit
def apply(bodies: NDArray[np.uintp], force: NDArray[np.complex128],
          torque: NDArray[np.float64]) -> None:
    """Give each body (:func:`addresses`) its force (world frame, complex) and torque."""
    for k in range(len(bodies)):
        body = words(bodies[k])
        body[FORCE], body[FORCE + 1], body[TORQUE] = force[k].real, force[k].imag, torque[k]


@cached_njit
def read_state(bodies: NDArray[np.uintp]) -> tuple[NDArray[np.complex128], NDArray[np.float64]]:
    """Each body's (:func:`addresses`) position and velocity (rows of one complex array) and
    angle and angular velocity (rows of one float array: numba boxes each array it returns,
    at about 0.5 us), as pymunk's accessors give them: the position as ``cpBodyGetPosition``
    computes it from the transform, complex values as numpy forms ``x + 1j * y`` (``1j * y``
    rounds to ``0 y - 0 + i y``)."""
    n = len(bodies)
    pv = np.empty((2, n), np.complex128)
    angles = np.empty((2, n))
    for k in range(n):
        body = words(bodies[k])
        x = (body[ROTATION] * 0.0 + body[ROTATION + 2] * 0.0) + body[TRANSLATION]
        y = (body[ROTATION + 1] * 0.0 + body[ROTATION + 3] * 0.0) + body[TRANSLATION + 1]
        pv[0, k] = complex(x + (0.0 * y - 0.0), 0.0 + y)
        angles[0, k] = body[ANGLE]
        x, y = body[VELOCITY], body[VELOCITY + 1]
        pv[1, k] = complex(x + (0.0 * y - 0.0), 0.0 + y)
        angles[1, k] = body[ANGULAR_VELOCITY]
    return pv, angles


@cached_njit
def place(bodies: NDArray[np.uintp], p: NDArray[np.complex128], phi: NDArray[np.float64]
          ) -> None:
    """Put each body (:func:`addresses`) at its position ``p`` and angle ``phi``, at rest,
    as ``pymunk.batch.set_space_bodies`` leaves it, bit for bit: its setters of the angle,
    the position, the velocity and the angular velocity, in that order.

    ``cpBodySetAngle`` sets the angle and the rotation (the C library's ``cos`` and
    ``sin``), ``cpBodySetPosition`` then sets ``p``, the centre of gravity's place, by that
    rotation, and the transform from ``p`` and the angle. Each setter also calls
    ``cpBodyActivate``, which wakes the body and resets its idle time (and those of the
    bodies it touches): that only counts in a space that lets bodies sleep, so the space
    of bodies placed here must not.
    """
    for k in range(len(bodies)):
        body = words(bodies[k])
        cx, cy = body[CENTRE_OF_GRAVITY], body[CENTRE_OF_GRAVITY + 1]
        c, s = math.cos(phi[k]), math.sin(phi[k])
        x = (c * cx + -s * cy) + p[k].real
        y = (s * cx + c * cy) + p[k].imag
        body[ANGLE], body[CENTRE], body[CENTRE + 1] = phi[k], x, y
        body[ROTATION], body[ROTATION + 1], body[ROTATION + 2], body[ROTATION + 3] = c, s, -s, c
        body[TRANSLATION] = x - (cx * c - cy * s)
        body[TRANSLATION + 1] = y - (cx * s + cy * c)
        body[VELOCITY], body[VELOCITY + 1], body[ANGULAR_VELOCITY] = 0.0, 0.0, 0.0


def check_layout() -> None:
    """Set every field this module reads or writes through pymunk on a scratch body and
    read it back from the offsets.

    Raises
    ------
    LayoutError
        A field is not at its offset (naming it, the value pymunk set and the one found).
    """
    body = pymunk.Body(2.0, 3.0)
    body.position = (3.25, -1.5)
    body.angle = 0.625
    body.velocity = (1.25, -2.5)
    body.angular_velocity = 5.5
    body.force = (3.5, -4.75)
    body.torque = -6.25
    expected = {"velocity.x": (VELOCITY, 1.25), "velocity.y": (VELOCITY + 1, -2.5),
                "force.x": (FORCE, 3.5), "force.y": (FORCE + 1, -4.75),
                "angle": (ANGLE, 0.625), "angular_velocity": (ANGULAR_VELOCITY, 5.5),
                "torque": (TORQUE, -6.25), "cos(angle)": (ROTATION, math.cos(0.625)),
                "sin(angle)": (ROTATION + 1, math.sin(0.625)),
                "-sin(angle)": (ROTATION + 2, -math.sin(0.625)),
                "cos(angle) again": (ROTATION + 3, math.cos(0.625)),
                "position.x": (TRANSLATION, 3.25), "position.y": (TRANSLATION + 1, -1.5),
                "p.x": (CENTRE, 3.25), "p.y": (CENTRE + 1, -1.5),
                "center_of_gravity.x": (CENTRE_OF_GRAVITY, 0.0),
                "center_of_gravity.y": (CENTRE_OF_GRAVITY + 1, 0.0)}
    shifted = pymunk.Body(2.0, 3.0)
    shifted.center_of_gravity = (0.375, -0.875)
    checks = [(body, name, offset, value) for name, (offset, value) in expected.items()]
    checks += [(shifted, "center_of_gravity.x (set)", CENTRE_OF_GRAVITY, 0.375),
               (shifted, "center_of_gravity.y (set)", CENTRE_OF_GRAVITY + 1, -0.875)]
    for owner, name, offset, value in checks:
        found = ffi.cast("double *", owner._body)[offset]
        if found != value:
            raise LayoutError(
                f"pymunk {pymunk.version}'s cpBody does not hold {name} at word {offset} "
                f"(set {value!r}, found {found!r}): rectform reads the layout of "
                "pymunk 7's chipmunk; install the versions of requirements.lock")


check_layout()
