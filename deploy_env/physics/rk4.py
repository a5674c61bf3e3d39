"""Classical RK4 on the deployment's state: x' (kinematics and the constrained accelerations)
and one step from a state, or from its first stage (which every step from that state shares:
the full sub-step and each partial step of an event's location, events.py).

The assembly of M and f of a state is taken from its cache (cache.py) and reused.  The
clutch's dissipated work is integrated with the same RK4 weights.
"""

from __future__ import annotations

import math

from numba import njit

from deploy_env.physics.cache import NCACHE, clear, new_cache
from deploy_env.physics.constraints import accelerations, slip_sign
from deploy_env.physics.local import local_array
from deploy_env.physics.params import PARAM
from deploy_env.physics.state import NX, SPEED, STATE


@njit(cache=True)
def derivative(x, t, P, W, mode, rigid, xd, cache=None):
    """x' in ``mode``: kinematics (position, quaternion, q7..q10) and u' from the constraints;
    M and f from the assembly ``cache`` (cache.py: reused if it holds (x, t), else assembled
    there)."""
    if cache is None:
        cache = new_cache()
    qw, qx, qy, qz = x[3], x[4], x[5], x[6]
    n2 = qw * qw + qx * qx + qy * qy + qz * qz
    v0, v1, v2 = x[STATE.U], x[STATE.U + SPEED.V + 1], x[STATE.U + SPEED.V + 2]
    # r_N' = C_NA v (C_NA of the normalised quaternion)
    xd[0] = (
        (qw * qw + qx * qx - qy * qy - qz * qz) * v0
        + 2.0 * (qx * qy - qw * qz) * v1
        + 2.0 * (qx * qz + qw * qy) * v2
    ) / n2
    xd[1] = (
        2.0 * (qx * qy + qw * qz) * v0
        + (qw * qw - qx * qx + qy * qy - qz * qz) * v1
        + 2.0 * (qy * qz - qw * qx) * v2
    ) / n2
    xd[2] = (
        2.0 * (qx * qz - qw * qy) * v0
        + 2.0 * (qy * qz + qw * qx) * v1
        + (qw * qw - qx * qx - qy * qy + qz * qz) * v2
    ) / n2
    wx, wy, wz = x[STATE.U + SPEED.W], x[STATE.U + SPEED.W + 1], x[STATE.U + SPEED.W + 2]
    xd[3] = -0.5 * (qx * wx + qy * wy + qz * wz)
    xd[4] = 0.5 * (qw * wx + qy * wz - qz * wy)
    xd[5] = 0.5 * (qw * wy + qz * wx - qx * wz)
    xd[6] = 0.5 * (qw * wz + qx * wy - qy * wx)
    for i in range(4):
        xd[7 + i] = x[STATE.U + SPEED.U7 + i]
    accelerations(x, t, P, W, mode, rigid, xd[STATE.U :], cache)


@njit(cache=True)
def rk4_step(x, t, h, P, W, mode, rigid, out, cache=None):
    """One classical RK4 step of length h from (x, t) into out; quaternion renormalised.

    Returns the work the slipping clutch dissipates over the step, T_k s (u9 - u10) integrated
    with the same RK4 weights (the quadrature of the augmented state W' = T_k abs(u9 - u10)),
    0 when it does not slip.  ``cache``: the assembly cache of (x, t) (cache.py)."""
    if cache is None:
        cache = new_cache()
    k1 = local_array(NX)
    derivative(x, t, P, W, mode, rigid, k1, cache)
    return rk4_from_k1(x, t, h, P, W, mode, rigid, k1, out)


_STAGES = 4 * NX + NCACHE  # k2, k3, k4, the stage state and its assembly cache


@njit(cache=True)
def rk4_from_k1(x, t, h, P, W, mode, rigid, k1, out):
    """:func:`rk4_step` given its first stage k1 = x'(x, t): every step that starts at (x, t),
    the full sub-step and each partial step of an event's location, shares it."""
    buf = local_array(_STAGES)
    k2 = buf[0:NX]
    k3 = buf[NX : 2 * NX]
    k4 = buf[2 * NX : 3 * NX]
    y = buf[3 * NX : 4 * NX]
    stage = buf[4 * NX :]  # the stages' states are new each time: their own cache
    clear(stage)
    i9 = STATE.U + SPEED.U9
    rel = x[i9] - x[i9 + 1]
    for i in range(NX):
        y[i] = x[i] + 0.5 * h * k1[i]
    rel += 2.0 * (y[i9] - y[i9 + 1])
    derivative(y, t + 0.5 * h, P, W, mode, rigid, k2, stage)
    for i in range(NX):
        y[i] = x[i] + 0.5 * h * k2[i]
    rel += 2.0 * (y[i9] - y[i9 + 1])
    derivative(y, t + 0.5 * h, P, W, mode, rigid, k3, stage)
    for i in range(NX):
        y[i] = x[i] + h * k3[i]
    rel += y[i9] - y[i9 + 1]
    derivative(y, t + h, P, W, mode, rigid, k4, stage)
    h6 = h / 6.0
    for i in range(NX):
        out[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    n = math.sqrt(out[3] ** 2 + out[4] ** 2 + out[5] ** 2 + out[6] ** 2)
    for i in range(3, 7):
        out[i] /= n
    s = slip_sign(mode)
    if s == 0.0:
        return 0.0
    return P[PARAM.TRANS_KINETIC] * s * h6 * rel
