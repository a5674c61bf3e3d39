"""Constraint imposition and relaxation (docs/MODEL.md section 3; note Eqs. 3, 6-8, 14-15).

One rule serves every event.  In a *mode* the allowed speeds are u = C u~ with a constant
matrix C whose columns are unit vectors or, for the engaged transmission (u10 = u9, Eq. 3),
e9 + e10.  Motion in the mode: (C^T M C) u~' = C^T f, u' = C u~' (Eqs. 6-7 when engaged).
An impulsive change into a new mode: u+ = C (C^T M C)^-1 C^T M u-, generalized impulse
J = M (u+ - u-) (the lock impulse of Eq. 14 is J_9, of Eq. 15 J_10).  Relaxing a constraint
(release of the transmission, Eq. 8; a wing leaving its fold-back stop) changes no speed.

Mode: int64 array ``(hinge_B, hinge_C, transmission)``; hinge states FREE, STOP (on the plastic
fold-back stop at q = 0) and LOCK (locked at gamma0).  Rigid wings add u7 = u8 = 0.
Transmission states: TRANS_OFF (released), TRANS_STICK (engaged, u10 = u9 imposed) and, for a
slip clutch of finite capacity (docs/MODEL.md, "Transmission of finite torque"), TRANS_SLIP_POS
/ TRANS_SLIP_NEG (engaged and slipping with u9 - u10 > 0 / < 0: no constraint, a kinetic
friction torque -T_k sgn(u9 - u10) on hinge 9 and +T_k sgn(u9 - u10) on hinge 10).  "Engaged"
is any state but TRANS_OFF.

C is never formed in the hot path: its first n0 columns are e1..e6 (and e7, e8 for elastic
wings), the remaining nh <= 2 columns combine e9 and e10 with coefficients ``h``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from deploy_env.physics.cache import assembled, new_cache
from deploy_env.physics.local import local_array, local_ints, local_matrix
from deploy_env.physics.params import PARAM
from deploy_env.physics.state import NU, SPEED, STATE

FREE = 0
STOP = 1
LOCK = 2
MODE_ENGAGED = 2
NMODE = 3  # a mode's entries: hinge B, hinge C, transmission
TRANS_OFF = 0
TRANS_STICK = 1
TRANS_SLIP_POS = 2
TRANS_SLIP_NEG = 3


@njit(cache=True, inline="always")
def transmission_slip_sign(engaged):
    """sgn(u9 - u10) of a clutch in transmission state ``engaged`` (a mode's MODE_ENGAGED
    entry) if it slips, 0.0 when it does not."""
    if engaged == TRANS_SLIP_POS:
        return 1.0
    if engaged == TRANS_SLIP_NEG:
        return -1.0
    return 0.0


@njit(cache=True, inline="always")
def clutch_under_torque(torque, cap):
    """The transmission state of an engaged clutch of capacity T_s = ``cap`` that has to pass
    the torque T (on hinge 9, the multiplier of u10 - u9 = 0): TRANS_STICK while abs(T) < T_s,
    else slipping against it, sgn(u9 - u10) = -sgn(T)."""
    if abs(torque) < cap:
        return TRANS_STICK
    return TRANS_SLIP_NEG if torque > 0.0 else TRANS_SLIP_POS


@njit(cache=True, inline="always")
def slip_sign(mode):
    """sgn(u9 - u10) of a slipping clutch, 0.0 when not slipping."""
    return transmission_slip_sign(mode[MODE_ENGAGED])


@njit(cache=True, inline="always")
def add_clutch_friction(mode, P, f):
    """The slipping clutch's kinetic torque T_k, equal and opposite on the two hinges, against
    the relative rate: F_9 -= T_k s, F_10 += T_k s, s = sgn(u9 - u10) (its reaction on the
    fuselage is contained in the generalized forces, as for the springs)."""
    s = slip_sign(mode)
    if s != 0.0:
        tk = P[PARAM.TRANS_KINETIC]
        f[SPEED.U9] -= tk * s
        f[SPEED.U9 + 1] += tk * s


@njit(cache=True, inline="always")
def hinge_columns(mode, h):
    """Columns of C in the (u9, u10) plane for this mode: h[k] = (c9, c10); returns nh."""
    free_b = mode[0] == FREE
    free_c = mode[1] == FREE
    nh = 0
    if mode[MODE_ENGAGED] == TRANS_STICK:
        if free_b and free_c:
            h[0, 0] = 1.0
            h[0, 1] = 1.0
            nh = 1
    else:
        if free_b:
            h[nh, 0] = 1.0
            h[nh, 1] = 0.0
            nh += 1
        if free_c:
            h[nh, 0] = 0.0
            h[nh, 1] = 1.0
            nh += 1
    return nh


def basis_matrix(mode, rigid: bool, arrest: int = 0) -> np.ndarray:
    """The explicit C (10 x m) of a mode, for tests and documentation; ``arrest`` (bit 1: B,
    bit 2: C) drops e7 / e8 as ``impose_seating`` does during a seating impact."""
    C = np.zeros((NU, NU))
    m = _seating_basis(np.asarray(mode, dtype=np.int64), rigid, arrest, C)
    return C[:, :m].copy()


@njit(cache=True)
def _seating_basis(mode, rigid, arrest, C):
    """Fill the first m columns of C (10 x 10, zeroed here) with the basis of ``mode`` less the
    elastic speeds of the wings in ``arrest``; returns m."""
    h = np.empty((2, 2))
    nh = hinge_columns(mode, h)
    C[:, :] = 0.0
    m = 0
    for i in range(6 if rigid else 8):
        if i >= SPEED.U7 and arrest & (1 << (i - SPEED.U7)):
            continue
        C[i, m] = 1.0
        m += 1
    for k in range(nh):
        C[SPEED.U9, m] = h[k, 0]
        C[SPEED.U9 + 1, m] = h[k, 1]
        m += 1
    return m


@njit(cache=True, inline="always")
def constrained_solve(M, rhs, n0, h, nh, out, A, y):
    """out = C (C^T M C)^-1 C^T rhs  (rhs = f for accelerations, = M u- for an impact).

    A (10 x 10) and y (10) are scratch.  Cholesky factorisation of the SPD C^T M C.
    """
    m = n0 + nh
    for a in range(n0):
        for b in range(a + 1):
            A[a, b] = M[a, b]
        y[a] = rhs[a]
    for k in range(nh):
        c9 = h[k, 0]
        c10 = h[k, 1]
        row = n0 + k
        for b in range(n0):
            A[row, b] = c9 * M[SPEED.U9, b] + c10 * M[SPEED.U9 + 1, b]
        for k2 in range(k + 1):
            d9 = h[k2, 0]
            d10 = h[k2, 1]
            A[row, n0 + k2] = c9 * (
                d9 * M[SPEED.U9, SPEED.U9] + d10 * M[SPEED.U9, SPEED.U9 + 1]
            ) + c10 * (d9 * M[SPEED.U9 + 1, SPEED.U9] + d10 * M[SPEED.U9 + 1, SPEED.U9 + 1])
        y[row] = c9 * rhs[SPEED.U9] + c10 * rhs[SPEED.U9 + 1]
    # Cholesky on the lower triangle, then forward and back substitution
    for j in range(m):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if not s > 0.0:
            if math.isfinite(s):
                raise ValueError("mass matrix is not positive definite in this mode")
            for i in range(NU):  # a diverged state: let the NaN reach the end check
                out[i] = math.nan
            return
        dj = math.sqrt(s)
        A[j, j] = dj
        for i in range(j + 1, m):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / dj
    for i in range(m):
        s = y[i]
        for k in range(i):
            s -= A[i, k] * y[k]
        y[i] = s / A[i, i]
    for i in range(m - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, m):
            s -= A[k, i] * y[k]
        y[i] = s / A[i, i]
    for i in range(NU):
        out[i] = 0.0
    for i in range(n0):
        out[i] = y[i]
    for k in range(nh):
        out[SPEED.U9] += h[k, 0] * y[n0 + k]
        out[SPEED.U9 + 1] += h[k, 1] * y[n0 + k]


SOLVE_ROWS = NU + 5
"""Rows of one constrained solve's work array (NU columns): :func:`_solve_scratch`."""


@njit(cache=True, inline="always")
def _solve_scratch(buf):
    """Scratch of one constrained solve: A (NU x NU), three NU-vectors and h (2 x 2), row views
    of ``buf`` (SOLVE_ROWS x NU, the caller's local array; no reshape: numba compiles a reshape
    into a call)."""
    return buf[0:NU], buf[NU], buf[NU + 1], buf[NU + 2], buf[NU + 3 : NU + 5, 0:2]


@njit(cache=True)
def solve_in_mode(M, f, P, mode, rigid, udot):
    """u' = C (C^T M C)^-1 C^T f in ``mode`` into ``udot``, f with the slipping clutch's
    friction added (f itself is not changed)."""
    A, fm, y, _, h = _solve_scratch(local_matrix(SOLVE_ROWS, NU))
    for i in range(NU):
        fm[i] = f[i]
    add_clutch_friction(mode, P, fm)
    nh = hinge_columns(mode, h)
    constrained_solve(M, fm, 6 if rigid else 8, h, nh, udot, A, y)


@njit(cache=True)
def accelerations(x, t, P, W, mode, rigid, udot, cache=None):
    """u' in the given mode at (x, t); M and f from the assembly ``cache`` (cache.py)."""
    if cache is None:
        cache = new_cache()
    M, f = assembled(x, t, P, W, cache)
    solve_in_mode(M, f, P, mode, rigid, udot)


@njit(cache=True)
def torque_in_mode(M, f, P, mode, rigid):
    """The sticking transmission's torque on hinge 9 (hinge 10 gets its negative) from M and f:
    the Lagrange multiplier of u10 - u9 = 0, from the residual r = M u' - f of the constrained
    solve (r_9 = -r_10 with both hinges free, Eq. 6).  With one hinge on its stop or lock the
    transmission alone holds the other: T = r_9 (B free) or -r_10 (C free); 0 when neither is
    free or the transmission does not stick."""
    free_b = mode[0] == FREE
    free_c = mode[1] == FREE
    if mode[MODE_ENGAGED] != TRANS_STICK or not (free_b or free_c):
        return 0.0
    udot = local_array(NU)
    solve_in_mode(M, f, P, mode, rigid, udot)
    return _hinge_reaction(M, f, udot, free_b)


@njit(cache=True)
def transmission_torque(x, t, P, W, mode, rigid, cache=None):
    """:func:`torque_in_mode` at (x, t), M and f from the assembly ``cache``."""
    if cache is None:
        cache = new_cache()
    free_b = mode[0] == FREE
    if mode[MODE_ENGAGED] != TRANS_STICK or not (free_b or mode[1] == FREE):
        return 0.0
    M, f = assembled(x, t, P, W, cache)
    return torque_in_mode(M, f, P, mode, rigid)


@njit(cache=True)
def _hinge_reaction(M, f, udot, free_b):
    """The sticking transmission's torque on hinge 9 from the residual r = M u' - f of hinge 9
    (B free) or, B held, of hinge 10 (its negative)."""
    row = SPEED.U9 if free_b else SPEED.U9 + 1
    r = -f[row]
    for j in range(NU):
        r += M[row, j] * udot[j]
    return r if free_b else -r


@njit(cache=True)
def accelerations_and_torque(x, t, P, W, mode, rigid, udot, cache=None):
    """u' in ``mode`` into ``udot`` (as :func:`accelerations`) and the torque the transmission
    applies to hinge 9 (hinge 10 gets its negative), from one assembly of M and f.

    Sticking with a hinge free: the multiplier of u10 - u9 = 0 (as :func:`transmission_torque`);
    slipping: the kinetic torque -T_k sgn(u9 - u10); released, or sticking with neither hinge
    free (both held: the transmission is redundant with the locks and stops and is taken to
    carry nothing): 0."""
    if cache is None:
        cache = new_cache()
    M, f = assembled(x, t, P, W, cache)
    solve_in_mode(M, f, P, mode, rigid, udot)
    s = slip_sign(mode)
    if s != 0.0:
        return -P[PARAM.TRANS_KINETIC] * s
    free_b = mode[0] == FREE
    if mode[MODE_ENGAGED] != TRANS_STICK or not (free_b or mode[1] == FREE):
        return 0.0
    return _hinge_reaction(M, f, udot, free_b)


@njit(cache=True)
def impose(x, t, P, W, mode, rigid, J, cache=None):
    """Project x's speeds onto the allowed set of ``mode`` (plastic impact); J = M (u+ - u-)."""
    if cache is None:
        cache = new_cache()
    A, y, Mu, up, h = _solve_scratch(local_matrix(SOLVE_ROWS, NU))
    M, _ = assembled(x, t, P, W, cache)
    nh = hinge_columns(mode, h)
    for i in range(NU):
        s = 0.0
        for j in range(NU):
            s += M[i, j] * x[STATE.U + j]
        Mu[i] = s
    constrained_solve(M, Mu, 6 if rigid else 8, h, nh, up, A, y)
    for i in range(NU):
        J[i] = 0.0
        for j in range(NU):
            J[i] += M[i, j] * up[j]
        J[i] -= Mu[i]
    for i in range(NU):
        x[STATE.U + i] = up[i]


@njit(cache=True)
def impose_seating(x, t, P, W, mode, rigid, J, arrest, cache=None):
    """``impose`` for an impact that seats elastic wings on a stop (bit 1 of ``arrest``: B,
    bit 2: C): during the impact their elastic speeds are held too (u7 = 0 for B), so the wing
    is stopped as a whole (docs/MODEL.md, "Stiff-wing locks"); after it they are free again
    (a relaxation, Eq. 8: no jump).  Rigid wings or ``arrest = 0``: exactly ``impose``."""
    if cache is None:
        cache = new_cache()
    if rigid or arrest == 0:
        impose(x, t, P, W, mode, rigid, J, cache)
        return
    C = np.empty((NU, NU))
    M, _ = assembled(x, t, P, W, cache)
    m = _seating_basis(mode, rigid, arrest, C)
    Mu = M @ x[STATE.U : STATE.U + NU]
    Cm = C[:, :m].copy()
    A = Cm.T @ M @ Cm  # SPD: C has full column rank, M is SPD
    up = Cm @ np.linalg.solve(A, Cm.T @ Mu)
    J[:] = M @ up - Mu
    x[STATE.U : STATE.U + NU] = up


@njit(cache=True)
def stop_release_acceleration(x, t, P, W, mode, rigid, wing, cache=None):
    """u' of hinge ``wing`` if its fold-back stop (and, when sticking, its partner's) let go.

    A sticking clutch of finite capacity T_s in the trial slips if it would have to pass
    abs(T) >= T_s (then u' is the slipping one).  While it holds the wing at rest against a
    partner that is itself held (locked, or on its stop), u' = 0; the function is then
    abs(T) - T_s < 0 if slipping would open the wing (so that its crossing is the release),
    -1 otherwise.  A partner on its stop let go with the wing (the clutch sticking) stays on
    it if the trial's clutch slips and the partner's own u' is < 0 (pressed into its stop):
    :func:`resolve_contacts` would seat it again and the clutch stick, so the wing is then a
    wing held against a partner on its stop (docs/MODEL.md, "Locks and stops")."""
    if cache is None:
        cache = new_cache()
    trial = local_ints(NMODE)
    trial[:] = mode
    trial[wing] = FREE
    partner = 1 - wing
    with_partner = mode[MODE_ENGAGED] == TRANS_STICK and trial[partner] == STOP
    if with_partner:
        trial[partner] = FREE
    cap = P[PARAM.TRANS_CAP]
    if trial[MODE_ENGAGED] == TRANS_STICK and cap < math.inf:
        torque = transmission_torque(x, t, P, W, trial, rigid, cache)
        trial[MODE_ENGAGED] = clutch_under_torque(torque, cap)
        if trial[MODE_ENGAGED] != TRANS_STICK and with_partner:
            udot = local_array(NU)
            accelerations(x, t, P, W, trial, rigid, udot, cache)
            if udot[SPEED.U9 + partner] >= 0.0:
                return udot[SPEED.U9 + wing]
            # the partner is pressed into its stop: it stays there, the clutch sticks
            trial[partner] = STOP
            trial[MODE_ENGAGED] = TRANS_STICK
            torque = transmission_torque(x, t, P, W, trial, rigid, cache)
            trial[MODE_ENGAGED] = clutch_under_torque(torque, cap)
        if trial[MODE_ENGAGED] == TRANS_STICK and trial[partner] != FREE:
            # slipping would give the wing the rate sign -sgn(T) (B) or sgn(T) (C)
            opens = torque < 0.0 if wing == 0 else torque > 0.0
            return abs(torque) - cap if opens else -1.0
    udot = local_array(NU)
    accelerations(x, t, P, W, trial, rigid, udot, cache)
    return udot[SPEED.U9 + wing]
