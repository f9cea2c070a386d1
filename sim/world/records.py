"""pymunk's batch records of the audit's arbiters, fetched and decoded in compiled code.

``pymunk.batch`` moves every arbiter's fields in one C call, as rows of flat int and float
buffers; turning those rows into the audit's arrays took a dozen numpy calls per control
step, which at ten agents cost more than the physics. :func:`audit_pairs` is that work in
one compiled call, with the same numbers as the numpy expressions it replaces.

:func:`measure` is the audit's whole control step in one call: it places the copies, steps
their space, has pymunk's batch callback copy every cached arbiter into the buffers of a
:class:`Transfer` (the C calls ``pymunk.batch.get_space_arbiters`` makes) and decodes the
rows. From Python those are five calls, and at ten agents each crossing costs about what
chipmunk's work on them does. The buffers' lengths and data are read at the offsets cffi
gives for pymunk's ``pmIntArray`` and ``pmFloatArray``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, cast

import numpy as np
import pymunk
import pymunk.batch as batch
from llvmlite import ir
from numba import carray, types
from numba.extending import intrinsic, register_jitable
from numpy.typing import NDArray
from pymunk._chipmunk import ffi, lib

from controllers.kernels.cache import cached_njit
from sim.world.cpbody import LayoutError, place, pointer
from sim.world.substeps import SPACE_STEP, space_step

__all__ = ["Transfer", "audit_pairs", "check_layout", "code_table", "measure"]

#: ``cpSpaceEachCachedArbiter`` and pymunk's batch callback, which appends an arbiter's
#: fields to the buffers of a ``pmBatchedData``, at their addresses in this process.
EACH_CACHED_ARBITER = int(ffi.cast("uintptr_t", ffi.addressof(lib, "cpSpaceEachCachedArbiter")))
BATCHED = int(ffi.cast("uintptr_t", ffi.addressof(lib, "pmSpaceArbiterIteratorFuncBatched")))
#: Byte offsets of a ``pmIntArray``'s (and ``pmFloatArray``'s) length (a C int) and data
#: pointer: constants of the compiled code, so checked against cffi's layout on import.
_LENGTH, _DATA = np.uintp(0), np.uintp(8)


def check_layout() -> None:
    """Compare :data:`_LENGTH` and :data:`_DATA` with cffi's layout of pymunk's buffers.

    Raises
    ------
    LayoutError
        Where they differ, naming the struct (a pymunk this module cannot read).
    """
    for name in ("pmIntArray", "pmFloatArray"):
        found = (ffi.offsetof(name, "num"), ffi.offsetof(name, "arr"), ffi.sizeof("int"),
                 ffi.sizeof("void *"))
        if found != (_LENGTH, _DATA, 4, 8):
            raise LayoutError(
                f"pymunk's {name} has its length at byte {found[0]} and its data at byte "
                f"{found[1]} (int of {found[2]} bytes, pointers of {found[3]}); the audit's "
                f"compiled transfer reads them at {_LENGTH} and {_DATA} (4, 8)")


check_layout()
_int32s, _uintps = pointer(types.int32), pointer(types.uintp)
_doubles = pointer(types.float64)


class Transfer:
    """The buffers of one ``pymunk.batch`` transfer of a space's arbiters (``fields``),
    and :attr:`calls`, what :func:`measure` reaches them and the space by."""

    def __init__(self, space: pymunk.Space, fields: batch.ArbiterFields) -> None:
        self.buffer = batch.Buffer()
        self._data = ffi.new("pmBatchedData *")
        self._data.fields = fields.value
        self._data.floatArray = self.buffer._float_arr
        self._data.intArray = self.buffer._int_arr
        #: the addresses of ``cpSpaceStep``, ``cpSpaceEachCachedArbiter``, the batch
        #: callback, the space, the batch data and its int and float buffers
        self.calls = np.array([SPACE_STEP, EACH_CACHED_ARBITER, BATCHED, *(
            int(ffi.cast("uintptr_t", x)) for x in (space._space, self._data,
                                                    self.buffer._int_arr,
                                                    self.buffer._float_arr))], np.uintp)


@intrinsic
def _each(typingctx: Any, function: Any, space: Any, callback: Any, data: Any) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        void_p = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [void_p, void_p, void_p])
        each = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(each, [builder.inttoptr(a, void_p) for a in args[1:]])
        return context.get_dummy_value()

    return types.void(types.uintp, types.uintp, types.uintp, types.uintp), codegen


#: ``each_cached_arbiter(EACH_CACHED_ARBITER, space, callback, data)``, in compiled code
#: only: ``cpSpaceEachCachedArbiter(space, callback, data)``.
each_cached_arbiter = cast("Callable[[Any, Any, Any, Any], None]", _each)


@register_jitable
def _slot(table: np.ndarray, key: np.int64) -> np.int64:
    """The slot of ``key`` in the open-addressing ``table`` (length a power of two), or the
    empty slot (0) where it would go: body addresses, 16-byte aligned, probed linearly."""
    mask = len(table) - 1
    h = (key >> 4) & mask
    while table[h] != 0 and table[h] != key:
        h = (h + 1) & mask
    return h


@cached_njit
def code_table(ids: np.ndarray, code: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A hash table from body ids (addresses, none 0) to codes: its keys and its values,
    at least four slots per body."""
    size = 16
    while size < 4 * len(ids):
        size *= 2
    keys, values = np.zeros(size, np.int64), np.full(size, -1, np.int64)
    for q in range(len(ids)):
        h = _slot(keys, np.int64(ids[q]))
        keys[h], values[h] = np.int64(ids[q]), code[q]
    return keys, values


@register_jitable
def _sorted(a: np.ndarray, b: np.ndarray, d: np.ndarray, codes: int, keep: np.ndarray,
            offset: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows ``(a, b - offset, d)`` where ``keep``, sorted by ``(a, b)`` (codes below
    ``codes``): counted into runs by ``a``, each run sorted by ``b`` (a handful of rows)."""
    start = np.zeros(codes + 1, np.int64)
    for q in range(len(a)):
        if keep[q]:
            start[a[q] + 1] += 1
    for x in range(codes):
        start[x + 1] += start[x]
    rows = np.empty(start[codes], np.int64)
    fill = start[:codes].copy()
    for q in range(len(a)):
        if keep[q]:
            rows[fill[a[q]]] = q
            fill[a[q]] += 1
    for x in range(codes):
        for r in range(start[x] + 1, start[x + 1]):
            q, t = rows[r], r
            while t > start[x] and b[rows[t - 1]] > b[q]:
                rows[t] = rows[t - 1]
                t -= 1
            rows[t] = q
    m = len(rows)
    i, j, dd = np.empty(m, np.int64), np.empty(m, np.int64), np.empty(m)
    for q in range(m):
        r = rows[q]
        i[q], j[q], dd[q] = a[r], b[r] - offset, d[r]
    return i, j, dd


@cached_njit
def audit_pairs(ints: np.ndarray, flts: np.ndarray, int_stride: int, float_stride: int,
                body_a: int, count_col: int, d1: int, d2: int, table: np.ndarray,
                codes: np.ndarray, n: int, k: int, two_h: float) -> tuple:
    """Every touching arbiter of the audit space as a clearance row, sorted by pair.

    Bodies map to codes (agent a -> a, obstacle o -> n + o) through the hash table of
    :func:`code_table` (``table``, ``codes``);
    the clearance is ``min(distance_1, distance_2 if 2 points) + 2 h``. Returns
    ``i, j, oi, ok`` end to end in one int64 array (agent pairs i < j, then agent and
    obstacle), ``d, od`` in one float array, and the number of agent pairs: one array per
    type, as :func:`controllers.kernels.law.near`.
    """
    m = len(ints) // int_stride
    lo, hi, d = np.empty(m, np.int64), np.empty(m, np.int64), np.empty(m)
    count = 0
    for q in range(m):
        c = ints[q * int_stride + count_col]
        if c == 0:
            continue
        a = codes[_slot(table, np.int64(ints[q * int_stride + body_a]))]
        b = codes[_slot(table, np.int64(ints[q * int_stride + body_a + 1]))]
        second = flts[q * float_stride + d2] if c > 1 else np.inf
        d[count] = min(flts[q * float_stride + d1], second) + two_h
        lo[count], hi[count] = min(a, b), max(a, b)
        count += 1
    lo, hi, d = lo[:count], hi[:count], d[:count]
    agent = hi < n
    i, j, dd = _sorted(lo, hi, d, n + k, agent, 0)
    oi, ok, od = _sorted(lo, hi, d, n + k, ~agent, n)
    return np.concatenate((i, j, oi, ok)), np.concatenate((dd, od)), len(i)


@cached_njit
def measure(calls: NDArray[np.uintp], layout: NDArray[np.int64], bodies: NDArray[np.uintp],
            p: NDArray[np.complex128], phi: NDArray[np.float64], advance: bool,
            table: np.ndarray, codes: np.ndarray, two_h: float) -> tuple:
    """:func:`audit_pairs` of the space's arbiters now, after placing ``bodies`` at ``p``,
    ``phi`` (:func:`sim.world.cpbody.place`) and stepping the space by 1 with ``advance``.

    ``calls``: :attr:`Transfer.calls`; ``layout``: ``int_stride, float_stride, body_a,
    count_col, d1, d2, n, k`` as :func:`audit_pairs` takes them. The buffers are cleared
    first (``pymunk.batch.Buffer.clear``).
    """
    if advance:
        place(bodies, p, phi)
        space_step(calls[0], calls[3], 1.0)
    ints_at, floats_at = calls[5], calls[6]
    _int32s(ints_at + _LENGTH)[0] = 0
    _int32s(floats_at + _LENGTH)[0] = 0
    each_cached_arbiter(calls[1], calls[3], calls[2], calls[4])
    ints = carray(_uintps(_uintps(ints_at + _DATA)[0]), _int32s(ints_at + _LENGTH)[0])
    flts = carray(_doubles(_uintps(floats_at + _DATA)[0]), _int32s(floats_at + _LENGTH)[0])
    return audit_pairs(ints, flts, layout[0], layout[1], layout[2], layout[3], layout[4],
                       layout[5], table, codes, layout[6], layout[7], two_h)
