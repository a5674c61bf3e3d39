"""Equations of motion of the 10-degree-of-freedom aircraft: M(q) u' = f(q, u, t) (note Eq. 5).

A pure, compiled layer: state in, mass matrix and forces out.  The model, term by term, is
``docs/MODEL.md``; the partial velocities are written by hand here and derived a second time
with sympy's KanesMethod in ``tests/oracle_kane.py``.

State ``x`` (21): position of A* in N (3), quaternion of A in N (4, scalar first), q7, q8, q9,
q10, then u1..u10 (indices ``X_*``).  Generalized speed r (1-based in the note) lives at
``x[STATE.U + r - 1]``; the mass matrix uses 0-based rows, so the note's row 9 (m_9s, Eq. 14) is
``M[8]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from deploy_env.physics.aero import fuselage_aero, wing_aero
from deploy_env.physics.kinematics import cross3, dcm_from_quaternion, wing_frames
from deploy_env.physics.local import local_matrix
from deploy_env.physics.params import PARAM
from deploy_env.physics.state import NU, NX, SPEED, STATE
from deploy_env.wind.field import wind_at


# ------------------------------------------------------------------------------ small algebra
@njit(cache=True, inline="always")
def _add_wrench(f, wing, lam, eta, r, arm, F, T):
    """Generalized forces of force F at r (arm = r - p) and torque T on wing ``wing``."""
    f[0] += F[0]
    f[1] += F[1]
    f[2] += F[2]
    mx = r[1] * F[2] - r[2] * F[1] + T[0]
    my = r[2] * F[0] - r[0] * F[2] + T[1]
    mz = r[0] * F[1] - r[1] * F[0] + T[2]
    f[3] += mx
    f[4] += my
    f[5] += mz
    hx = arm[1] * F[2] - arm[2] * F[1] + T[0]
    hy = arm[2] * F[0] - arm[0] * F[2] + T[1]
    hz = arm[0] * F[1] - arm[1] * F[0] + T[2]
    f[SPEED.U9 + wing] += lam[0] * hx + lam[1] * hy + lam[2] * hz
    f[SPEED.U7 + wing] += eta[0] * hx + eta[1] * hy + eta[2] * hz


@njit(cache=True)
def mass_matrix_and_forces_into(x, t, P, W, M, f):
    """Fill M (10, 10) and f (10) of M u' = f for the unconstrained 10-DOF system at (x, t)."""
    # one work array on this function's stack (local.py); the small vectors (its rows) and
    # 3 x 3 frames (three rows each) below are views into it (row views: no reshape, which
    # numba makes a call of)
    buf = local_matrix(28, 3)
    C = buf[0:3]
    CBp = buf[3:6]
    CB = buf[6:9]
    IB = buf[9:12]
    wN = buf[12]
    wA = buf[13]
    gA = buf[14]
    wxv = buf[15]
    lam = buf[16]
    p = buf[17]
    eta = buf[18]
    d = buf[19]
    r = buf[20]
    wrel = buf[21]
    a_nl = buf[22]
    al_nl = buf[23]
    t1 = buf[24]
    t2 = buf[25]
    F = buf[26]
    T = buf[27]
    dcm_from_quaternion(x, C)
    v = x[STATE.U : STATE.U + SPEED.W]
    w = x[STATE.U + SPEED.W : STATE.U + SPEED.U7]
    wind_at(W, t, x[0], wN)
    g = P[PARAM.G] * P[PARAM.GRAV_ON]
    for i in range(3):
        wA[i] = C[0, i] * wN[0] + C[1, i] * wN[1] + C[2, i] * wN[2]
        gA[i] = C[2, i] * g
    rho = P[PARAM.RHO]
    aero = P[PARAM.AERO_ON] > 0.5
    M[:, :] = 0.0
    f[:] = 0.0

    # ---- fuselage A: M = diag(m, m, m, I1, I2, I3); velocity terms of F*; gravity
    mA = P[PARAM.M_A]
    cross3(w, v, wxv)
    for i in range(3):
        M[i, i] = mA
        M[3 + i, 3 + i] = P[PARAM.IA + i]
        f[i] += mA * (gA[i] - wxv[i])
    i1 = P[PARAM.IA] * w[0]
    i2 = P[PARAM.IA + 1] * w[1]
    i3 = P[PARAM.IA + 2] * w[2]
    f[3] -= w[1] * i3 - w[2] * i2
    f[4] -= w[2] * i1 - w[0] * i3
    f[5] -= w[0] * i2 - w[1] * i1

    # ---- wings B (0) and C (1)
    mW = P[PARAM.M_W]
    for wing in range(2):
        wing_frames(P, x, wing, lam, p, CBp, CB, eta)
        ih = SPEED.U9 + wing
        ie = SPEED.U7 + wing
        uh = x[STATE.U + ih]
        ue = x[STATE.U + ie]
        for i in range(3):
            d[i] = P[PARAM.CG_SPAN] * CB[i, 0] + P[PARAM.CG_CHORD] * CB[i, 1]
            r[i] = p[i] + d[i]
            wrel[i] = uh * lam[i] + ue * eta[i]
        # central inertia in A: C_AB diag(I) C_AB^T
        for i in range(3):
            for j in range(i, 3):
                IB[i, j] = (
                    CB[i, 0] * P[PARAM.IW] * CB[j, 0]
                    + CB[i, 1] * P[PARAM.IW + 1] * CB[j, 1]
                    + CB[i, 2] * P[PARAM.IW + 2] * CB[j, 2]
                )
                IB[j, i] = IB[i, j]
        cross3(lam, d, t1)  # partial velocity of B* for u9: lambda x d
        cross3(eta, d, t2)  # for u7: eta x d
        # M += m V_r . V_s + W_r . I W_s over the wing's non-zero columns (0..5, ie, ih):
        # V = [I | e_j x r | eta x d | lambda x d], W = [0 | I | eta | lambda]
        for i in range(3):
            M[i, i] += mW
        # translation x rotation: m e_i . (e_j x r) = m eps_ijk r_k ... written out
        M[0, 4] += mW * r[2]
        M[0, 5] -= mW * r[1]
        M[1, 3] -= mW * r[2]
        M[1, 5] += mW * r[0]
        M[2, 3] += mW * r[1]
        M[2, 4] -= mW * r[0]
        M[4, 0] += mW * r[2]
        M[5, 0] -= mW * r[1]
        M[3, 1] -= mW * r[2]
        M[5, 1] += mW * r[0]
        M[3, 2] += mW * r[1]
        M[4, 2] -= mW * r[0]
        # rotation x rotation: m (e_i x r).(e_j x r) + I_ij = m (|r|^2 d_ij - r_i r_j) + I_ij
        rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
        for i in range(3):
            for j in range(3):
                val = IB[i, j] - mW * r[i] * r[j]
                if i == j:
                    val += mW * rr
                M[3 + i, 3 + j] += val
        # hinge and elastic columns
        for k in range(2):
            col = ih if k == 0 else ie
            vk = t1 if k == 0 else t2
            ak = lam if k == 0 else eta
            Iak0 = IB[0, 0] * ak[0] + IB[0, 1] * ak[1] + IB[0, 2] * ak[2]
            Iak1 = IB[1, 0] * ak[0] + IB[1, 1] * ak[1] + IB[1, 2] * ak[2]
            Iak2 = IB[2, 0] * ak[0] + IB[2, 1] * ak[1] + IB[2, 2] * ak[2]
            for i in range(3):
                val = mW * vk[i]
                M[i, col] += val
                M[col, i] += val
            # (e_i x r) . vk = e_i . (r x vk)
            c0 = r[1] * vk[2] - r[2] * vk[1]
            c1 = r[2] * vk[0] - r[0] * vk[2]
            c2 = r[0] * vk[1] - r[1] * vk[0]
            M[3, col] += mW * c0 + Iak0
            M[4, col] += mW * c1 + Iak1
            M[5, col] += mW * c2 + Iak2
            M[col, 3] += mW * c0 + Iak0
            M[col, 4] += mW * c1 + Iak1
            M[col, 5] += mW * c2 + Iak2
            for m2 in range(k, 2):
                col2 = ih if m2 == 0 else ie
                vm = t1 if m2 == 0 else t2
                am = lam if m2 == 0 else eta
                val = mW * (vk[0] * vm[0] + vk[1] * vm[1] + vk[2] * vm[2])
                val += am[0] * Iak0 + am[1] * Iak1 + am[2] * Iak2
                M[col, col2] += val
                if col2 != col:
                    M[col2, col] += val
        # velocity terms of the acceleration of B* and the angular acceleration of B:
        # a = w x v + w x (w x r) + 2 w x (wrel x d) + wrel x (wrel x d) + u7 u9 (lam x eta) x d
        # alpha = u7 u9 (lam x eta) + w x wrel
        cross3(lam, eta, t1)
        cross3(w, wrel, t2)
        for i in range(3):
            al_nl[i] = ue * uh * t1[i] + t2[i]
            t1[i] *= ue * uh
        cross3(t1, d, a_nl)
        cross3(wrel, d, t1)  # wrel x d
        cross3(w, t1, t2)
        for i in range(3):
            a_nl[i] += 2.0 * t2[i] + wxv[i]
        cross3(wrel, t1, t2)
        for i in range(3):
            a_nl[i] += t2[i]
        cross3(w, r, t1)
        cross3(w, t1, t2)
        for i in range(3):
            a_nl[i] += t2[i]
            F[i] = mW * (gA[i] - a_nl[i])
        # inertia torque -(IB alpha_nl + wB x IB wB)
        for i in range(3):
            t1[i] = w[i] + wrel[i]
        for i in range(3):
            t2[i] = IB[i, 0] * t1[0] + IB[i, 1] * t1[1] + IB[i, 2] * t1[2]
        cross3(t1, t2, T)
        for i in range(3):
            T[i] = -(T[i] + IB[i, 0] * al_nl[0] + IB[i, 1] * al_nl[1] + IB[i, 2] * al_nl[2])
        _add_wrench(f, wing, lam, eta, r, d, F, T)
        # deployment spring (on B', reaction on A) and elastic spring-damper (B' to B)
        f[ih] += P[PARAM.SPRING_T0] - P[PARAM.SPRING_KT] * x[STATE.Q9 + wing]
        f[ie] += -P[PARAM.K] * x[STATE.Q7 + wing] - P[PARAM.C] * ue
        if aero:
            wing_aero(P, wing, v, w, wA, lam, eta, p, CB, wrel, rho, f)

    if aero:
        fuselage_aero(P, v, w, wA, rho, f)


def mass_matrix_and_forces(x, t, P, W):
    """M (10, 10) and f (10) at state x (21,), time t; P = params.pack(), W = wind vector."""
    M = np.empty((NU, NU))
    f = np.empty(NU)
    mass_matrix_and_forces_into(np.asarray(x, float), float(t), P, W, M, f)
    return M, f


# ------------------------------------------------------------------------------ invariants
@njit(cache=True)
def potential_energy(x, P):
    """Gravitational (z down) + deployment-spring + elastic potential energy, J."""
    g = P[PARAM.G] * P[PARAM.GRAV_ON]
    C = np.empty((3, 3))
    dcm_from_quaternion(x, C)
    lam = np.empty(3)
    p = np.empty(3)
    CBp = np.empty((3, 3))
    CB = np.empty((3, 3))
    eta = np.empty(3)
    e = -P[PARAM.M_A] * g * x[2]
    for wing in range(2):
        wing_frames(P, x, wing, lam, p, CBp, CB, eta)
        zA = 0.0
        for i in range(3):
            di = P[PARAM.CG_SPAN] * CB[i, 0] + P[PARAM.CG_CHORD] * CB[i, 1]
            zA += C[2, i] * (p[i] + di)
        e -= P[PARAM.M_W] * g * (x[2] + zA)
        q = x[STATE.Q9 + wing]
        e += -P[PARAM.SPRING_T0] * q + 0.5 * P[PARAM.SPRING_KT] * q * q
        qe = x[STATE.Q7 + wing]
        e += 0.5 * P[PARAM.K] * qe * qe
    return e


def energy(x, P):
    """Kinetic + potential energy, J (kinetic = u^T M u / 2)."""
    x = np.asarray(x, float)
    M, _ = mass_matrix_and_forces(x, 0.0, _no_force(P), _ZERO_WIND)
    u = x[STATE.U :]
    return 0.5 * float(u @ M @ u) + float(potential_energy(x, P))


def momentum(x, P):
    """Linear momentum and angular momentum about the N origin, both in N components."""
    x = np.asarray(x, float)
    C = np.empty((3, 3))
    dcm_from_quaternion(x, C)
    v = x[STATE.U : STATE.U + SPEED.W]
    w = x[STATE.U + SPEED.W : STATE.U + SPEED.U7]
    pA = P[PARAM.M_A] * v
    hA = np.asarray(P[PARAM.IA : PARAM.IA + 3]) * w  # about A*, A components
    lin = C @ pA
    ang = C @ hA + np.cross(x[:3], lin)
    lam = np.empty(3)
    p = np.empty(3)
    CBp = np.empty((3, 3))
    CB = np.empty((3, 3))
    eta = np.empty(3)
    for wing in range(2):
        wing_frames(P, x, wing, lam, p, CBp, CB, eta)
        uh = x[STATE.U + SPEED.U9 + wing]
        ue = x[STATE.U + SPEED.U7 + wing]
        d = P[PARAM.CG_SPAN] * CB[:, 0] + P[PARAM.CG_CHORD] * CB[:, 1]
        r = p + d
        wrel = uh * lam + ue * eta
        vB = v + np.cross(w, r) + np.cross(wrel, d)
        IB = CB @ np.diag(P[PARAM.IW : PARAM.IW + 3]) @ CB.T
        pB = C @ (P[PARAM.M_W] * vB)
        lin = lin + pB
        rN = x[:3] + C @ r
        ang = ang + np.cross(rN, pB) + C @ (IB @ (w + wrel))
    return lin, ang


_ZERO_WIND = np.zeros(10)


def _no_force(P):
    q = np.array(P, dtype=float)
    q[PARAM.AERO_ON] = 0.0
    q[PARAM.GRAV_ON] = 0.0
    return q


@njit(cache=True, parallel=True)
def _mass_forces_batch(X, T, P, W, M, F):
    for e in prange(X.shape[0]):
        mass_matrix_and_forces_into(X[e], T[e], P[e], W[e], M[e], F[e])


def mass_matrix_and_forces_batch(X, T, P, W):
    """Batched M (N, 10, 10) and f (N, 10): X (N, 21), T (N,), P (N, NP), W (N, NW)."""
    X = np.ascontiguousarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] != NX:
        raise ValueError(f"X must have shape (N, {NX}), got {X.shape}")
    n = X.shape[0]
    T = np.broadcast_to(np.asarray(T, dtype=float), (n,)).copy()
    P = np.ascontiguousarray(np.broadcast_to(P, (n, np.shape(P)[-1])), dtype=float)
    W = np.ascontiguousarray(np.broadcast_to(W, (n, np.shape(W)[-1])), dtype=float)
    M = np.empty((n, NU, NU))
    F = np.empty((n, NU))
    _mass_forces_batch(X, T, P, W, M, F)
    return M, F
