"""The step kernel's arrays as views of two flat buffers, one float64 and one int64.

A compiled call unboxes every array it is given (about 0.1 us each); the batch's step kernel
reads 16 arrays, so it takes the two buffers instead and rebuilds its arrays inside, as
views that own nothing (``numba.carray`` over the buffer's memory: no reshape call, no
reference count).  In Python each named array is a C-contiguous view of its buffer, written in
place and never replaced, so the kernel and the Python side see the same memory.

The int64 buffer starts with the layout: four entries per array (offset in its buffer, then
up to three dimensions), in the kernel's order.
"""

from __future__ import annotations

import numpy as np
from numba import carray, njit, types
from numba.extending import intrinsic

__all__ = ["pack", "flat", "rows", "cube"]

SLOT = 4  # layout entries per array: offset, dim 0, dim 1, dim 2


def pack(arrays: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """(float64 buffer, int64 buffer, the arrays as views of them, in order): each array's
    values copied into its buffer; only float64 and int64 arrays of 1-3 dimensions."""
    layout = np.zeros(SLOT * len(arrays), dtype=np.int64)
    sizes = {np.dtype(np.float64): 0, np.dtype(np.int64): layout.size}
    offsets = []
    for k, a in enumerate(arrays):
        if a.dtype not in sizes or not 1 <= a.ndim <= 3:
            raise ValueError(
                f"kernel array {k}: float64 or int64 of 1-3 dimensions, got {a.dtype} of {a.ndim}"
            )
        offsets.append(sizes[a.dtype])
        layout[SLOT * k] = sizes[a.dtype]
        layout[SLOT * k + 1 : SLOT * k + 1 + a.ndim] = a.shape
        sizes[a.dtype] += a.size
    fbuf = np.zeros(sizes[np.dtype(np.float64)])
    ibuf = np.zeros(sizes[np.dtype(np.int64)], dtype=np.int64)
    ibuf[: layout.size] = layout
    views = []
    for a, at in zip(arrays, offsets, strict=True):
        buf = fbuf if a.dtype == np.float64 else ibuf
        view = buf[at : at + a.size].reshape(a.shape)
        view[...] = a
        views.append(view)
    return fbuf, ibuf, views


@intrinsic
def _data(typingctx, arr):
    """The data pointer of a 1-D array (for ``carray``)."""
    sig = types.CPointer(arr.dtype)(arr)

    def codegen(context, builder, signature, args):
        return context.make_array(signature.args[0])(context, builder, value=args[0]).data

    return sig, codegen


@njit(cache=True, inline="always")
def flat(buf, layout, k):
    """Array k (1-D) of the layout, a view of ``buf``."""
    at = layout[SLOT * k]
    return carray(_data(buf[at:]), (layout[SLOT * k + 1],))


@njit(cache=True, inline="always")
def rows(buf, layout, k):
    """Array k (2-D) of the layout, a view of ``buf``."""
    at = layout[SLOT * k]
    return carray(_data(buf[at:]), (layout[SLOT * k + 1], layout[SLOT * k + 2]))


@njit(cache=True, inline="always")
def cube(buf, layout, k):
    """Array k (3-D) of the layout, a view of ``buf``."""
    at = layout[SLOT * k]
    shape = (layout[SLOT * k + 1], layout[SLOT * k + 2], layout[SLOT * k + 3])
    return carray(_data(buf[at:]), shape)
