"""The step kernel's arrays as views of two flat buffers, one float64 and one int64.

A compiled call unboxes every array it is given (about 0.1 us each); the batch's step kernel
reads 16 arrays, so it takes the two buffers instead and rebuilds its arrays inside, as
views that own nothing (``numba.carray`` over the buffer's memory: no reshape call, no
reference count).  In Python each named array is a C-contiguous view of its buffer, written in
place and never replaced, so the kernel and the Python side see the same memory.

The int64 buffer starts with the layout, ``SLOT`` entries per array in the kernel's order: its
offset in its buffer, its buffer (0 float64, 1 int64), its number of dimensions, then up to
three dimensions.  :func:`views` rebuilds the named arrays from the two buffers alone (a copy
or an unpickled batch must get views of its own buffers, not copies of the arrays).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from deploy_env.physics.local import borrowed_view

__all__ = ["pack", "views", "flat", "rows", "cube"]

SLOT = 6  # layout entries per array: offset, buffer, ndim, dim 0, dim 1, dim 2
_DTYPES = (np.dtype(np.float64), np.dtype(np.int64))


def pack(arrays: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """(float64 buffer, int64 buffer, the arrays as views of them, in order): each array's
    values copied into its buffer; only float64 and int64 arrays of 1-3 dimensions."""
    layout = np.zeros(SLOT * len(arrays), dtype=np.int64)
    sizes = [0, layout.size]
    for k, a in enumerate(arrays):
        if a.dtype not in _DTYPES or not 1 <= a.ndim <= 3:
            raise ValueError(
                f"kernel array {k}: float64 or int64 of 1-3 dimensions, got {a.dtype} of {a.ndim}"
            )
        kind = _DTYPES.index(a.dtype)
        layout[SLOT * k : SLOT * k + 3] = sizes[kind], kind, a.ndim
        layout[SLOT * k + 3 : SLOT * k + 3 + a.ndim] = a.shape
        sizes[kind] += a.size
    fbuf = np.zeros(sizes[0])
    ibuf = np.zeros(sizes[1], dtype=np.int64)
    ibuf[: layout.size] = layout
    out = views(fbuf, ibuf, len(arrays))
    for a, view in zip(arrays, out, strict=True):
        view[...] = a
    return fbuf, ibuf, out


def views(fbuf: np.ndarray, ibuf: np.ndarray, n: int) -> list[np.ndarray]:
    """The first ``n`` arrays of the layout, as C-contiguous views of the two buffers."""
    out = []
    for k in range(n):
        at, kind, ndim = (int(v) for v in ibuf[SLOT * k : SLOT * k + 3])
        shape = tuple(int(d) for d in ibuf[SLOT * k + 3 : SLOT * k + 3 + ndim])
        size = int(np.prod(shape))
        out.append((fbuf, ibuf)[kind][at : at + size].reshape(shape))
    return out


@njit(cache=True, inline="always")
def flat(buf, layout, k):
    """Array k (1-D) of the layout, a view of ``buf``."""
    return borrowed_view(buf, layout[SLOT * k], (layout[SLOT * k + 3],))


@njit(cache=True, inline="always")
def rows(buf, layout, k):
    """Array k (2-D) of the layout, a view of ``buf``."""
    return borrowed_view(buf, layout[SLOT * k], (layout[SLOT * k + 3], layout[SLOT * k + 4]))


@njit(cache=True, inline="always")
def cube(buf, layout, k):
    """Array k (3-D) of the layout, a view of ``buf``."""
    shape = (layout[SLOT * k + 3], layout[SLOT * k + 4], layout[SLOT * k + 5])
    return borrowed_view(buf, layout[SLOT * k], shape)
