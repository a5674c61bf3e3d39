"""Kinematics: small vector algebra, the attitude of A (quaternion, DCM, 3-2-1 Euler angles) and the
frames of the wings (hinge rotation, note Eq. 1, and the elastic rotation).

Written once and used by the dynamics, the task kernel and the renderer.
"""

from __future__ import annotations

import math

from numba import njit

from deploy_env.physics.params import PARAM
from deploy_env.physics.state import STATE


@njit(cache=True, inline="always")
def cross3(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True, inline="always")
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, error_model="numpy")  # (not inlined: the caller's error model would apply)
def dcm_from_quaternion(x, C):
    """C_NA (A components to N components) from the unit-normalised quaternion x[3:7]."""
    w, a, b, c = x[3], x[4], x[5], x[6]
    n = 1.0 / math.sqrt(w * w + a * a + b * b + c * c)
    w *= n
    a *= n
    b *= n
    c *= n
    C[0, 0] = 1.0 - 2.0 * (b * b + c * c)
    C[0, 1] = 2.0 * (a * b - w * c)
    C[0, 2] = 2.0 * (a * c + w * b)
    C[1, 0] = 2.0 * (a * b + w * c)
    C[1, 1] = 1.0 - 2.0 * (a * a + c * c)
    C[1, 2] = 2.0 * (b * c - w * a)
    C[2, 0] = 2.0 * (a * c - w * b)
    C[2, 1] = 2.0 * (b * c + w * a)
    C[2, 2] = 1.0 - 2.0 * (a * a + b * b)


@njit(cache=True, error_model="numpy")
def euler_321(x):
    """Roll, pitch, yaw (rad) of A in N, 3-2-1 sequence, from the quaternion x[3:7]."""
    w, a, b, c = x[3], x[4], x[5], x[6]
    n = 1.0 / math.sqrt(w * w + a * a + b * b + c * c)
    w *= n
    a *= n
    b *= n
    c *= n
    roll = math.atan2(2.0 * (w * a + b * c), 1.0 - 2.0 * (a * a + b * b))
    s = 2.0 * (w * b - c * a)
    s = min(1.0, max(-1.0, s))
    pitch = math.asin(s)
    yaw = math.atan2(2.0 * (w * c + a * b), 1.0 - 2.0 * (b * b + c * c))
    return roll, pitch, yaw


@njit(cache=True, inline="always")
def wing_frames(P, x, wing, lam, p, CBp, CB, eta):
    """Hinge axis, hinge point, C_AB', C_AB and elastic axis (all in A) of wing 0 (B) or 1 (C).

    Port wing: p_C = M p_B, lambda_C = -M lambda_B, S_C = M S_B D, e_C = -e_B (geometry.py).
    """
    my = 1.0 if wing == 0 else -1.0  # M = diag(1, my, 1) for this wing
    lx = my * P[PARAM.LAM]
    ly = P[PARAM.LAM + 1]
    lz = my * P[PARAM.LAM + 2]
    lam[0] = lx
    lam[1] = ly
    lam[2] = lz
    p[0] = P[PARAM.HINGE]
    p[1] = my * P[PARAM.HINGE + 1]
    p[2] = P[PARAM.HINGE + 2]
    # Rodrigues rotation R(lambda, q) times the stowed frame S (S_C = M S_B D)
    q = x[STATE.Q9 + wing]
    s = math.sin(q)
    v = 1.0 - math.cos(q)
    r00 = 1.0 - v * (ly * ly + lz * lz)
    r01 = -s * lz + v * lx * ly
    r02 = s * ly + v * lx * lz
    r10 = s * lz + v * lx * ly
    r11 = 1.0 - v * (lx * lx + lz * lz)
    r12 = -s * lx + v * ly * lz
    r20 = -s * ly + v * lx * lz
    r21 = s * lx + v * ly * lz
    r22 = 1.0 - v * (lx * lx + ly * ly)
    for j in range(3):
        dj = my if j == 2 else 1.0
        s0 = P[PARAM.STOWED + j] * dj
        s1 = my * P[PARAM.STOWED + 3 + j] * dj
        s2 = P[PARAM.STOWED + 6 + j] * dj
        CBp[0, j] = r00 * s0 + r01 * s1 + r02 * s2
        CBp[1, j] = r10 * s0 + r11 * s1 + r12 * s2
        CBp[2, j] = r20 * s0 + r21 * s1 + r22 * s2
    # elastic rotation about e = (0, -my, 0) in the wing frame: R_y(-my q)
    qe = -my * x[STATE.Q7 + wing]
    ce = math.cos(qe)
    se = math.sin(qe)
    for i in range(3):
        c0 = CBp[i, 0]
        c2 = CBp[i, 2]
        CB[i, 0] = c0 * ce - c2 * se
        CB[i, 1] = CBp[i, 1]
        CB[i, 2] = c0 * se + c2 * ce
        eta[i] = -my * CBp[i, 1]
