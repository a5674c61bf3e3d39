"""The assembled M and f of one state, kept so that the next use at the same state is free.

Assembling M(q) and f(q, u, t) (``dynamics.mass_matrix_and_forces_into``) is most of the cost
of a right-hand side, and the integrator needs it at the same state several times: the event
functions at the end of a sub-step (the clutch torque), the first stage of the next sub-step,
the located partial steps (which all start at the step's start), the observation's
accelerations.  An *assembly cache* is a float64 vector holding (x, t) and M, f at them;
:func:`assembled` returns M and f for (x, t), assembling only when the cache holds another
state.  The key is compared bit for bit (the sign of a zero included), so a cached M and f are
exactly the ones a fresh assembly gives: reuse changes no number.  P and W are not in the key:
a cache belongs to one deployment with fixed parameters and wind, and is cleared
(:func:`clear`) whenever they change (a reset).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from deploy_env.layout import packed_layout
from deploy_env.physics.dynamics import mass_matrix_and_forces_into
from deploy_env.physics.local import borrowed_view
from deploy_env.physics.state import NU, NX

CACHE_ROWS = (
    ("VALID", 1, "flag", "1: M and f below are those of (T, X)"),
    ("T", 1, "s", "time of the cached assembly"),
    ("X", NX, "(see STATE)", "state of the cached assembly"),
    ("M", NU * NU, "(see MODEL.md)", "mass matrix M(q), row-major"),
    ("F", NU, "(see MODEL.md)", "generalized forces f(q, u, t), clutch friction not included"),
)
CACHE, NCACHE = packed_layout("CACHE", CACHE_ROWS)


@njit(cache=True)
def new_cache():
    """An empty assembly cache."""
    return np.zeros(NCACHE)


@njit(cache=True, inline="always")
def clear(cache):
    cache[CACHE.VALID] = 0.0


@njit(cache=True, inline="always")
def _same(a, b):
    """a and b are the same float64, bit for bit (0.0 and -0.0 differ, NaN never matches)."""
    if a != b:
        return False
    return a != 0.0 or math.copysign(1.0, a) == math.copysign(1.0, b)


@njit(cache=True, inline="always")
def holds(cache, x, t):
    """True if the cache holds the assembly at (x, t)."""
    if cache[CACHE.VALID] < 0.5 or not _same(cache[CACHE.T], t):
        return False
    for i in range(NX):
        if not _same(cache[CACHE.X + i], x[i]):
            return False
    return True


@njit(cache=True, inline="always")
def assembled(x, t, P, W, cache):
    """(M, f) at (x, t): views into ``cache``, assembled there unless it already holds them.
    The caller must not write into them."""
    M = borrowed_view(cache, CACHE.M, (NU, NU))  # (a reshape would be a call)
    f = cache[CACHE.F : CACHE.F + NU]
    if not holds(cache, x, t):
        mass_matrix_and_forces_into(x, t, P, W, M, f)
        cache[CACHE.T] = t
        for i in range(NX):
            cache[CACHE.X + i] = x[i]
        cache[CACHE.VALID] = 1.0
    return M, f
