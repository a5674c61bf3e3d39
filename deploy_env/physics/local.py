"""Work arrays on the compiled function's own stack: no allocation, no reference count.

``np.empty`` in a compiled function allocates from the heap and counts references on every view
of the result (an atomic increment and decrement each); the step of the environment made about
30 such allocations per env-step and some 1,600 reference counts.  ``local_array(n)``
(float64, n), ``local_ints(n)`` (int64, n) and ``local_matrix(rows, cols)`` (float64, rows x
cols, C order) are ``numba.carray``s over memory reserved in the entry block of the compiled
function that calls them, as ``numba.cuda.local.array`` is on a GPU: like ``np.empty``, their
values are undefined until written.  The sizes must be compile-time constants (integer literals or module-level integer
constants); anything else is refused when the caller compiles.

The rule of their use: a local array lives as long as the compiled function that made it.  It
may be passed down to any function it calls, never returned or stored in something that
outlives the call.  (A function inlined into its caller, ``inline="always"``, makes its local
arrays in the caller's frame.)  As plain Python (``NUMBA_DISABLE_JIT=1``) they are
``np.empty``.

``borrowed(a)`` is a view of a C-contiguous 1-D array that owns nothing (a ``carray`` over its
memory), so that its own views count no references either; it must not outlive ``a``.  A
compiled loop that takes its arrays from Python (``simulate``'s record loop) borrows them
once at its start; ``borrowed_view(buf, at, shape)`` is such a view of part of a buffer in
any shape (the batch's arrays in its two buffers, M in an assembly cache).
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import carray, types
from numba.core import errors
from numba.extending import intrinsic, overload

__all__ = ["borrowed", "borrowed_view", "local_array", "local_ints", "local_matrix"]


def _literal_size(name, value):
    """The value of a positive integer literal type, else a typing error naming ``name``."""
    if not isinstance(value, types.IntegerLiteral) or value.literal_value < 1:
        raise errors.TypingError(
            f"{name} must be a positive compile-time integer constant, got {value}"
        )
    return value.literal_value


def _stack(dtype):
    """An intrinsic: a pointer to ``size`` elements of ``dtype`` reserved in the calling
    function's entry block (uninitialised)."""

    @intrinsic
    def stack(typingctx, size):
        n = _literal_size("size", size)

        def codegen(context, builder, signature, args):
            element = context.get_value_type(dtype)
            with builder.goto_entry_block():
                return builder.alloca(element, size=ir.Constant(ir.IntType(64), n))

        return types.CPointer(dtype)(size), codegen

    return stack


_stack_float64 = _stack(types.float64)
_stack_int64 = _stack(types.int64)


def local_array(n):
    """n float64 on the calling compiled function's stack (values undefined, as np.empty)."""
    return np.empty(n)


def local_matrix(rows, cols):
    """rows x cols float64 (C order) on the calling compiled function's stack."""
    return np.empty((rows, cols))


def local_ints(n):
    """n int64 on the calling compiled function's stack (values undefined, as np.empty)."""
    return np.empty(n, dtype=np.int64)


def _overload_vector(function, stack):
    """The compiled form of ``function(n)``: a C-contiguous vector of n over ``stack``."""

    @overload(function, inline="always")
    def compiled(n):
        size = _literal_size(f"{function.__name__}'s n", n)

        def impl(n):
            return carray(stack(size), (size,))

        return impl


_overload_vector(local_array, _stack_float64)
_overload_vector(local_ints, _stack_int64)


@overload(local_matrix, inline="always")
def _local_matrix(rows, cols):
    r = _literal_size("local_matrix's rows", rows)
    c = _literal_size("local_matrix's cols", cols)
    size = r * c

    def impl(rows, cols):
        return carray(_stack_float64(size), (r, c))

    return impl


@intrinsic
def _data_pointer(typingctx, arr):
    """The data pointer of an array (for ``numba.carray``)."""
    sig = types.CPointer(arr.dtype)(arr)

    def codegen(context, builder, signature, args):
        return context.make_array(signature.args[0])(context, builder, value=args[0]).data

    return sig, codegen


def borrowed(a):
    """``a`` itself as plain Python; compiled, a view of it that owns nothing (below)."""
    return a


@overload(borrowed, inline="always")
def _borrowed(a):
    if isinstance(a, types.Array) and a.ndim == 1 and a.layout == "C":

        def impl(a):
            return carray(_data_pointer(a), a.shape)

        return impl

    def same(a):  # not a C-contiguous vector: a itself, counted as before
        return a

    return same


def borrowed_view(buf, at, shape):
    """``buf[at:]`` as a C-contiguous array of ``shape`` (a tuple): compiled, a ``carray`` over
    its memory that owns nothing (no reshape call, no reference count; it must not outlive
    ``buf``); as plain Python (``NUMBA_DISABLE_JIT=1``), the same view by slicing."""
    return buf[at : at + int(np.prod(shape))].reshape(shape)


@overload(borrowed_view, inline="always")
def _borrowed_view(buf, at, shape):
    if not (isinstance(buf, types.Array) and buf.ndim == 1 and buf.layout == "C"):
        raise errors.TypingError(f"borrowed_view needs a C-contiguous 1-D array, got {buf}")

    def view(buf, at, shape):
        return carray(_data_pointer(buf[at:]), shape)

    return view
