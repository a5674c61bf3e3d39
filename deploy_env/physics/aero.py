"""Aerodynamics: strip-theory wings (cross-flow principle) and the fuselage with its tail planes.

Each function adds generalized active forces (note Eq. 5, F_r) into ``f``; the model, term by term
with its sources, is docs/MODEL.md ("Active forces").
"""

from __future__ import annotations

import math

from numba import njit

from deploy_env.physics.bodyflow import crossflow_perturbation_at, munk_loads
from deploy_env.physics.params import PARAM
from deploy_env.physics.state import SPEED


@njit(cache=True, inline="always")
def normal_coefficient(sa, ca_abs, slope, sin_stall, cn90, blend):
    """C_N over +-180 deg: attached slope blended into Hoerner's flat plate (docs/MODEL.md)."""
    sigma = 1.0 / (1.0 + math.exp(-blend * (abs(sa) - sin_stall)))
    post = cn90 * 0.505 * sa / (0.222 * abs(sa) + 0.283)
    return (1.0 - sigma) * slope * sa * ca_abs + sigma * post


@njit(cache=True, inline="always")
def wing_aero(P, wing, v, w, wA, lam, eta, p, CB, wrel, rho, f):
    """Strip-theory wing aerodynamics (cross-flow principle), generalized forces into f."""
    n = int(P[PARAM.NSTRIP])
    span = P[PARAM.SPAN]
    chord = P[PARAM.CHORD]
    ds = span / n
    slope = P[PARAM.CLA]
    sin_stall = P[PARAM.SIN_ASTALL]
    cn90 = P[PARAM.CN90]
    cf = P[PARAM.CF]
    blend = P[PARAM.BLEND]
    b10, b11, b12 = CB[0, 0], CB[1, 0], CB[2, 0]
    b20, b21, b22 = CB[0, 1], CB[1, 1], CB[2, 1]
    b30, b31, b32 = CB[0, 2], CB[1, 2], CB[2, 2]
    # velocity of a hinge-line point at span s: v + w x p + s (w x b1 + wrel x b1)
    v0 = v[0] + w[1] * p[2] - w[2] * p[1]
    v1 = v[1] + w[2] * p[0] - w[0] * p[2]
    v2 = v[2] + w[0] * p[1] - w[1] * p[0]
    o0 = w[0] + wrel[0]
    o1 = w[1] + wrel[1]
    o2 = w[2] + wrel[2]
    d0 = o1 * b12 - o2 * b11
    d1 = o2 * b10 - o0 * b12
    d2 = o0 * b11 - o1 * b10
    half_rho_area = 0.5 * rho * chord * ds
    body_flow = P[PARAM.BODY_FLOW] > 0.5
    radius = 0.5 * P[PARAM.FDIAM]
    half_length = 0.5 * P[PARAM.FLEN]
    # the body flow's inputs as scalars: the strip loop reads no array (no reference counting)
    wA0, wA1, wA2 = wA[0], wA[1], wA[2]
    ux_body = wA0 - v[0]
    vb1, vb2, wb1, wb2 = v[1], v[2], w[1], w[2]
    wake_ratio, wake_len = P[PARAM.WAKE_RATIO], P[PARAM.WAKE_LEN]
    px, py, pz = p[0], p[1], p[2]
    fs0 = fs1 = fs2 = 0.0
    mh0 = mh1 = mh2 = 0.0
    for j in range(n):
        s = (j + 0.5) * ds
        Vx = wA0 - (v0 + s * d0)
        Vy = wA1 - (v1 + s * d1)
        Vz = wA2 - (v2 + s * d2)
        if body_flow:  # the fuselage's cross-flow at the strip's hinge-line point (MODEL.md 2.4)
            dy, dz = crossflow_perturbation_at(
                px + s * b10,
                py + s * b11,
                pz + s * b12,
                ux_body,
                wA1,
                wA2,
                vb1,
                vb2,
                wb1,
                wb2,
                wake_ratio,
                wake_len,
                radius,
                half_length,
            )
            Vy += dy
            Vz += dz
        Vc = Vx * b20 + Vy * b21 + Vz * b22
        Vn = Vx * b30 + Vy * b31 + Vz * b32
        vp2 = Vc * Vc + Vn * Vn
        if vp2 <= 0.0:
            continue
        vp = math.sqrt(vp2)
        sa = Vn / vp
        ca = -Vc / vp
        cn = normal_coefficient(sa, abs(ca), slope, sin_stall, cn90, blend)
        qn = half_rho_area * vp2 * cn
        qt = half_rho_area * vp * cf * Vc
        F0 = qn * b30 + qt * b20
        F1 = qn * b31 + qt * b21
        F2 = qn * b32 + qt * b22
        xcp = 0.25 * chord * ca  # centre of pressure ahead of the hinge line
        a0 = s * b10 + xcp * b20
        a1 = s * b11 + xcp * b21
        a2 = s * b12 + xcp * b22
        fs0 += F0
        fs1 += F1
        fs2 += F2
        mh0 += a1 * F2 - a2 * F1
        mh1 += a2 * F0 - a0 * F2
        mh2 += a0 * F1 - a1 * F0
    # moment about A* = p x Fs + Mh; hinge and elastic generalized forces from Mh
    f[0] += fs0
    f[1] += fs1
    f[2] += fs2
    f[3] += p[1] * fs2 - p[2] * fs1 + mh0
    f[4] += p[2] * fs0 - p[0] * fs2 + mh1
    f[5] += p[0] * fs1 - p[1] * fs0 + mh2
    f[SPEED.U9 + wing] += lam[0] * mh0 + lam[1] * mh1 + lam[2] * mh2
    f[SPEED.U7 + wing] += eta[0] * mh0 + eta[1] * mh1 + eta[2] * mh2


@njit(cache=True, inline="always")
def fuselage_aero(P, v, w, wA, rho, f):
    """Axial and cross-flow drag at A*, tail planes at (x_t, 0, 0), rotational damping."""
    d = P[PARAM.FDIAM]
    Va0 = v[0] - wA[0]
    Va1 = v[1] - wA[1]
    Va2 = v[2] - wA[2]
    f[0] += -0.5 * rho * P[PARAM.CDX] * (0.25 * math.pi * d * d) * abs(Va0) * Va0
    vperp = math.sqrt(Va1 * Va1 + Va2 * Va2)
    kc = -0.5 * rho * P[PARAM.CDC] * d * P[PARAM.FLEN] * vperp
    f[1] += kc * Va1
    f[2] += kc * Va2
    # tail planes: velocity of r_t = (x_t, 0, 0) is v + w x r_t
    xt = P[PARAM.TAILX]
    Vx = wA[0] - v[0]
    Vy = wA[1] - (v[1] + w[2] * xt)
    Vz = wA[2] - (v[2] - w[1] * xt)
    slope = P[PARAM.TAILCLA]
    sin_stall = P[PARAM.SIN_TAILSTALL]
    cn90 = P[PARAM.CN90]
    blend = P[PARAM.BLEND]
    area = P[PARAM.TAILS]
    # horizontal plane: chord a1, normal -a3: V_c = Vx, V_n = -Vz
    vp2 = Vx * Vx + Vz * Vz
    if vp2 > 0.0:
        vp = math.sqrt(vp2)
        cn = normal_coefficient(-Vz / vp, abs(Vx) / vp, slope, sin_stall, cn90, blend)
        Fz = -0.5 * rho * vp2 * area * cn  # along -a3
        f[2] += Fz
        f[4] += -xt * Fz  # (r_t x F)_y = z F_x - x F_z
    # vertical plane: chord a1, normal a2: V_c = Vx, V_n = Vy
    vp2 = Vx * Vx + Vy * Vy
    if vp2 > 0.0:
        vp = math.sqrt(vp2)
        cn = normal_coefficient(Vy / vp, abs(Vx) / vp, slope, sin_stall, cn90, blend)
        Fy = 0.5 * rho * vp2 * area * cn
        f[1] += Fy
        f[5] += xt * Fy  # (r_t x F)_z = x F_y - y F_x
    speed = math.sqrt(Va0 * Va0 + Va1 * Va1 + Va2 * Va2)
    for i in range(3):
        f[3 + i] -= 0.5 * rho * speed * P[PARAM.DAMP + i] * w[i]
    munk_loads(P, Va0, Va1, Va2, speed, rho, f)
