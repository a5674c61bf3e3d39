"""Fixed-step RK4 with located events: the runtime integrator of the deployment.

Within a mode the motion is smooth, and classical RK4 (rk4.py) is used with a sub-step ``dt``
tied to the stiffest mode present (``default_substep``).  At the end of each sub-step the event
functions are evaluated (events.py, the codes ``EV_*``); a crossing is located inside the step
on the integrator's own partial step, the step is cut there (on the partial step the location
ended with, kept rather than integrated again), the event applied (the impacts, stops,
engagements and clutch switches below; constraints.py) and the integration continues.

A clutch of finite capacity (``transmission_torque_capacity``) passes no impulse: every impact
(lock, fold-back stop) is projected with the transmission free, and the clutch then sticks
(equal rates) or slips (docs/MODEL.md, "Transmission of finite torque").  Infinite capacity is
the rigid transmission, the same arithmetic as before the clutch.

The codes are the constants ``EV_*`` (i = 0 for wing B, 1 for C).  Per-episode metrics (``METRIC_ROWS``) are accumulated in a float64 vector: lock times and lock
impulses of B and C, the transmission impulse (sum of |J9| over engagements and clamps), the
peak |roll|, the release instant, and the clutch's slip time, slip energy (the friction work,
integrated with the RK4 weights of the step) and switches.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from deploy_env.layout import packed_layout
from deploy_env.physics.cache import CACHE, NCACHE, clear, new_cache
from deploy_env.physics.constraints import (
    FREE,
    LOCK,
    MODE_ENGAGED,
    NMODE,
    STOP,
    TRANS_OFF,
    TRANS_SLIP_NEG,
    TRANS_SLIP_POS,
    TRANS_STICK,
    accelerations,
    clutch_under_torque,
    constrained_solve,
    impose,
    impose_seating,
    slip_sign,
    stop_release_acceleration,
    transmission_torque,
)
from deploy_env.physics.events import (
    EV_ENGAGE,
    EV_LEAVE_STOP,
    EV_LOCK,
    EV_RELEASE,
    EV_STOP,
    NE,
    all_events,
    angle_event_wing,
    earliest_crossing,
    hidden_angle_crossing,
    locate_crossing,
    turns_back,
)
from deploy_env.physics.kinematics import euler_321
from deploy_env.physics.local import local_array, local_ints
from deploy_env.physics.params import PARAM
from deploy_env.physics.rk4 import derivative, rk4_from_k1
from deploy_env.physics.state import NU, NX, SPEED, STATE

# per-episode metrics, accumulated in one float64 vector
METRIC_ROWS = (
    ("T_B", 1, "s", "lock time of wing B (-1 until it locks)"),
    ("T_C", 1, "s", "lock time of wing C (-1 until it locks)"),
    ("I_B", 1, "N m s", "lock impulse of B, J_9 (Eq. 14)"),
    ("I_C", 1, "N m s", "lock impulse of C, J_10 (Eq. 15)"),
    ("TRANS_IMPULSE", 1, "N m s", "sum of |J9| over engagements and clamps"),
    ("PEAK_ROLL", 1, "rad", "peak |roll| until both wings have locked"),
    ("T_RELEASE", 1, "s", "instant of the release (-1: none)"),
    ("Q_RELEASE", 1, "rad", "mean hinge angle at the release (-1: none)"),
    ("N_ENGAGE", 1, "count", "impulsive engagements"),
    ("STOP_IMPULSE", 1, "N m s", "sum of |J_i| at the fold-back stops"),
    ("SLIP_TIME", 1, "s", "time the transmission's clutch spent slipping"),
    ("SLIP_ENERGY", 1, "J", "work of the clutch's kinetic friction (dissipated)"),
    ("N_SLIP", 1, "count", "slip phases begun (switches, slipping engagements and impacts)"),
    ("T_SLIP", 1, "s", "first time the clutch began to slip (-1: never)"),
    ("T_STICK", 1, "s", "first time a slipping clutch stuck again (-1: never)"),
)
METRIC, NMET = packed_layout("METRIC", METRIC_ROWS)

LOCK_TOL = 1e-9  # rad: a second wing this close to gamma0 locks in the same event


def new_metrics() -> np.ndarray:
    met = np.zeros(NMET)
    met[METRIC.T_B] = -1.0
    met[METRIC.T_C] = -1.0
    met[METRIC.T_RELEASE] = -1.0
    met[METRIC.Q_RELEASE] = -1.0
    met[METRIC.T_SLIP] = -1.0
    met[METRIC.T_STICK] = -1.0
    return met


@njit(cache=True)
def _track_roll(x, mode, met):
    """Peak |roll| of the deployment: from launch until both wings have locked."""
    if mode[0] == LOCK and mode[1] == LOCK:
        return
    roll, _, _ = euler_321(x)
    if abs(roll) > met[METRIC.PEAK_ROLL]:
        met[METRIC.PEAK_ROLL] = abs(roll)


@njit(cache=True)
def _finite_clutch(P):
    return P[PARAM.TRANS_CAP] < math.inf


@njit(cache=True)
def _count_switch(t, before, after, met):
    """Record a switch of the clutch between sticking and slipping."""
    if after == before or after == TRANS_OFF:
        return
    if after != TRANS_STICK:
        met[METRIC.N_SLIP] += 1.0
        if met[METRIC.T_SLIP] < 0.0:
            met[METRIC.T_SLIP] = t
    elif before != TRANS_OFF and met[METRIC.T_STICK] < 0.0:
        met[METRIC.T_STICK] = t


@njit(cache=True)
def _clutch_from_rates(x, t, mode, met):
    """An engaged clutch of finite capacity after an impact or engagement: it sticks if the
    rates are equal, else slips with s = sgn(u9 - u10)."""
    rel = x[STATE.U + SPEED.U9] - x[STATE.U + SPEED.U9 + 1]
    before = mode[MODE_ENGAGED]
    if rel > 0.0:
        mode[MODE_ENGAGED] = TRANS_SLIP_POS
    elif rel < 0.0:
        mode[MODE_ENGAGED] = TRANS_SLIP_NEG
    else:
        mode[MODE_ENGAGED] = TRANS_STICK
    _count_switch(t, before, mode[MODE_ENGAGED], met)


@njit(cache=True)
def _impact(x, t, P, W, mode, rigid, met, J, seated, cache):
    """Plastic impact into ``mode`` (J = M (u+ - u-)), seating the elastic wings in ``seated``
    (bit 1: B, bit 2: C; docs/MODEL.md 3.1).  A clutch of finite torque passes no impulse: the
    projection treats it as free, then it sticks or slips by the new rates."""
    if mode[MODE_ENGAGED] != TRANS_OFF and _finite_clutch(P):
        trial = local_ints(NMODE)
        trial[:] = mode
        trial[MODE_ENGAGED] = TRANS_SLIP_POS  # any slipping state: hinges independent
        impose_seating(x, t, P, W, trial, rigid, J, seated, cache)
        _clutch_from_rates(x, t, mode, met)
    else:
        impose_seating(x, t, P, W, mode, rigid, J, seated, cache)


@njit(cache=True)
def _seated(P, wings):
    """The wings (bits) a stop seats: all that hit it, unless ``wing_seating`` is off."""
    return wings if P[PARAM.SEATING] > 0.5 else 0


@njit(cache=True)
def _resolve_clutch(x, t, P, W, mode, rigid, met, cache):
    """Make a clutch of finite capacity T_s consistent; returns True if the mode changed.

    Sticking: it slips once abs(T) >= T_s (T its torque on hinge 9, the multiplier of
    u10 - u9 = 0), with s = -sgn(T).  Slipping with the rates met (s (u9 - u10) <= 0, event
    EV_STICK) or both hinges held: the rates are made equal (a residual of the located
    crossing, below 1e-9 rad/s) and it sticks if abs(T) < T_s, else slips the other way."""
    tr = mode[MODE_ENGAGED]
    if tr == TRANS_OFF or not _finite_clutch(P):
        return False
    cap = P[PARAM.TRANS_CAP]
    free_any = mode[0] == FREE or mode[1] == FREE
    rel = x[STATE.U + SPEED.U9] - x[STATE.U + SPEED.U9 + 1]
    if tr == TRANS_STICK:
        if not free_any:
            return False
    else:
        s = slip_sign(mode)
        if free_any and s * rel > 0.0:
            return False
        mode[MODE_ENGAGED] = TRANS_STICK
        if rel != 0.0:
            J = local_array(NU)
            impose(x, t, P, W, mode, rigid, J, cache)
            met[METRIC.TRANS_IMPULSE] += (
                abs(J[SPEED.U9]) if mode[0] == FREE else abs(J[SPEED.U9 + 1])
            )
    if free_any:  # sticking now: it slips if it would have to pass abs(T) >= T_s
        mode[MODE_ENGAGED] = clutch_under_torque(
            transmission_torque(x, t, P, W, mode, rigid, cache), cap
        )
    if mode[MODE_ENGAGED] == tr:
        return False
    _count_switch(t, tr, mode[MODE_ENGAGED], met)
    return True


@njit(cache=True)
def set_transmission(x, t, P, W, mode, met, engaged, cache=None):
    """Engage (impulsive if u9 != u10: J9 = -J10; a clutch of finite capacity slips instead)
    or release (no jump) the transmission."""
    if cache is None:
        cache = new_cache()
    rigid = P[PARAM.RIGID] > 0.5
    if engaged == (mode[MODE_ENGAGED] != 0):
        return
    if not engaged:
        mode[MODE_ENGAGED] = 0
        if met[METRIC.T_RELEASE] < 0.0:
            met[METRIC.T_RELEASE] = t
            met[METRIC.Q_RELEASE] = 0.5 * (x[STATE.Q9] + x[STATE.Q9 + 1])
        resolve_contacts(x, t, P, W, mode, rigid, met, cache)
        return
    if _finite_clutch(P):
        _clutch_from_rates(x, t, mode, met)
        resolve_contacts(x, t, P, W, mode, rigid, met, cache)
        return
    mode[MODE_ENGAGED] = TRANS_STICK
    J = local_array(NU)
    du = abs(x[STATE.U + SPEED.U9] - x[STATE.U + SPEED.U9 + 1])
    impose(x, t, P, W, mode, rigid, J, cache)
    if du > 0.0:
        met[METRIC.N_ENGAGE] += 1.0
    if mode[0] == FREE:
        met[METRIC.TRANS_IMPULSE] += abs(J[SPEED.U9])
    else:
        met[METRIC.TRANS_IMPULSE] += abs(J[SPEED.U9 + 1])
    resolve_contacts(x, t, P, W, mode, rigid, met, cache)


@njit(cache=True, inline="always")
def _seat_hinge(x, mode, i, angle):
    """Hinge angle i onto its lock or stop ``angle``: the located event lies within TIME_TOL
    past the crossing, and seating removes that overshoot (at most the hinge rate times
    TIME_TOL).  A sticking transmission moves the other free wing by the same amount, so that
    the seating keeps the transmission's constraint (q10 - q9 constant while it sticks)."""
    shift = angle - x[STATE.Q9 + i]
    x[STATE.Q9 + i] = angle
    if mode[MODE_ENGAGED] == TRANS_STICK and mode[1 - i] == FREE:
        x[STATE.Q9 + 1 - i] += shift


@njit(cache=True)
def _stop_wing(x, t, P, W, mode, rigid, met, i, cache):
    """Plastic impact of wing i on its fold-back stop at q = 0; with the transmission engaged
    the other wing is stopped through it (that impulse counts as transmission impulse); a
    clutch of finite capacity lets it go on and slips."""
    J = local_array(NU)
    mode[i] = STOP
    _seat_hinge(x, mode, i, 0.0)
    clamps = mode[MODE_ENGAGED] != TRANS_OFF and not _finite_clutch(P)
    _impact(x, t, P, W, mode, rigid, met, J, _seated(P, 1 << i), cache)
    met[METRIC.STOP_IMPULSE] += abs(J[SPEED.U9 + i])
    if clamps:
        met[METRIC.TRANS_IMPULSE] += abs(J[SPEED.U9 + 1 - i])


@njit(cache=True)
def resolve_contacts(x, t, P, W, mode, rigid, met, cache=None):
    """Make the fold-back stops consistent: a free wing at q <= 0 pushed inward is stopped;
    a stopped wing pulled outward is let go.  Called after every event and at launch."""
    if cache is None:
        cache = new_cache()
    udot = local_array(NU)
    for _ in range(6):
        changed = _resolve_clutch(x, t, P, W, mode, rigid, met, cache)
        for i in range(2):
            q = x[STATE.Q9 + i]
            u = x[STATE.U + SPEED.U9 + i]
            if mode[i] == FREE and q <= 0.0 and u <= 0.0:
                accelerations(x, t, P, W, mode, rigid, udot, cache)
                if u < 0.0 or udot[SPEED.U9 + i] < 0.0:
                    _stop_wing(x, t, P, W, mode, rigid, met, i, cache)
                    changed = True
            elif mode[i] == STOP:
                if stop_release_acceleration(x, t, P, W, mode, rigid, i, cache) > 0.0:
                    mode[i] = FREE
                    if mode[MODE_ENGAGED] == TRANS_STICK and mode[1 - i] == STOP:
                        mode[1 - i] = FREE
                    changed = True
        if not changed:
            break


@njit(cache=True)
def apply_event(k, x, t, P, W, mode, rigid, met, cache=None):
    """Apply event k at (x, t): the impact, stop, release, engagement or clutch switch, then
    make the contacts consistent."""
    if cache is None:
        cache = new_cache()
    gamma0 = P[PARAM.GAMMA0]
    J = local_array(NU)
    if k < EV_STOP:
        # a rigid transmission clamps the other wing; a finite-torque clutch passes no impulse
        engaged = mode[MODE_ENGAGED] != TRANS_OFF and not _finite_clutch(P)
        locking = local_ints(2)
        locking[0] = locking[1] = 0
        for i in range(2):
            if mode[i] == FREE and (i == k - EV_LOCK or x[STATE.Q9 + i] >= gamma0 - LOCK_TOL):
                locking[i] = 1
        seated = 0  # the locking wings are seated (docs/MODEL.md, "Stiff-wing locks")
        for i in range(2):
            if locking[i]:
                mode[i] = LOCK
                _seat_hinge(x, mode, i, gamma0)
                seated |= 1 << i
        _impact(x, t, P, W, mode, rigid, met, J, _seated(P, seated), cache)
        for i in range(2):
            if locking[i]:
                impulse = J[SPEED.U9 + i]
                other = 1 - i
                if engaged and not locking[other]:
                    # the transmission clamps the other wing: its impulse passes through it
                    impulse += J[SPEED.U9 + other]
                    met[METRIC.TRANS_IMPULSE] += abs(J[SPEED.U9 + other])
                met[METRIC.T_B + i] = t
                met[METRIC.I_B + i] = impulse
    elif k < EV_LEAVE_STOP:
        _stop_wing(x, t, P, W, mode, rigid, met, k - EV_STOP, cache)
    elif k < EV_RELEASE:
        i = k - EV_LEAVE_STOP
        mode[i] = FREE
        if mode[MODE_ENGAGED] == TRANS_STICK and mode[1 - i] == STOP:
            mode[1 - i] = FREE
    elif k == EV_RELEASE:
        set_transmission(x, t, P, W, mode, met, False, cache)
    elif k == EV_ENGAGE:
        set_transmission(x, t, P, W, mode, met, True, cache)
    # EV_SLIP, EV_STICK (the clutch slips or sticks): resolve_contacts below makes the switch
    resolve_contacts(x, t, P, W, mode, rigid, met, cache)


@njit(cache=True)
def advance(x, mode, met, t, t_end, P, W, dt, sched, cache=None):
    """Integrate one deployment from t to t_end (s) with events; x, mode, met updated in place.

    ``sched`` = (release angle, engage angle) in rad, ``NO_ANGLE`` for none.  ``cache``: the
    deployment's assembly cache (cache.py); kept from call to call, it carries M and f of the
    end state of one sub-step into the first stage of the next.  Returns t_end.
    """
    if cache is None:
        cache = new_cache()
    rigid = P[PARAM.RIGID] > 0.5
    g0 = local_array(NE)  # work arrays on this function's stack (local.py)
    g1 = local_array(NE)
    xn = local_array(NX)
    k1 = local_array(NX)
    yk = local_array(NX)  # the state at a located crossing
    ycut = local_array(NX)  # the state at the cut (the earliest crossing)
    at_end = local_array(NCACHE)  # the assembly at the sub-step's end, if its events needed one
    clear(at_end)
    guard = 0
    fresh = False  # g0 must be evaluated (after an event or at the start)
    while t < t_end and guard < 1000000:
        guard += 1
        h = min(dt, t_end - t)
        if t_end - t - h < 1e-12:
            h = t_end - t
        if not fresh:
            all_events(x, t, P, W, mode, rigid, sched, g0, cache)
        derivative(x, t, P, W, mode, rigid, k1, cache)
        work = rk4_from_k1(x, t, h, P, W, mode, rigid, k1, xn)
        clear(at_end)
        all_events(xn, t + h, P, W, mode, rigid, sched, g1, at_end)
        first = -1
        th = h
        wcut = work
        for k in range(NE):
            if g0[k] < 0.0 and g1[k] >= 0.0:
                tk, wk = locate_crossing(
                    k, x, t, h, g0[k], g1[k], P, W, mode, rigid, sched, False, k1, xn, work, yk
                )
            elif g0[k] < 0.0 and k < EV_LEAVE_STOP:
                wing = angle_event_wing(k)
                iu = STATE.U + SPEED.U9 + wing
                if not turns_back(k, mode[wing], x[iu], xn[iu]):
                    continue  # (its location would find none: skip the call)
                tk, wk = hidden_angle_crossing(
                    k, x, xn, work, t, h, g0[k], P, W, mode, rigid, sched, k1, yk
                )
            else:
                continue
            if tk >= 0.0 and (first < 0 or tk < th):
                first = k
                th = tk
                ycut[:] = yk
                wcut = wk
        if first >= 0:
            first, th, wcut = earliest_crossing(
                first, th, x, t, g0, g1, P, W, mode, rigid, sched, k1, ycut, wcut
            )
        if first < 0:
            x[:] = xn
            if at_end[CACHE.VALID] > 0.5:
                cache[:] = at_end
            if slip_sign(mode) != 0.0:
                met[METRIC.SLIP_TIME] += h
                met[METRIC.SLIP_ENERGY] += work
            t = t + h if h < t_end - t else t_end
            _track_roll(x, mode, met)
            g0[:] = g1
            fresh = True
        else:
            fresh = False
            x[:] = ycut  # the partial step to the cut, integrated where it was located
            if slip_sign(mode) != 0.0:
                met[METRIC.SLIP_TIME] += th
                met[METRIC.SLIP_ENERGY] += wcut
            t = t + th
            _track_roll(x, mode, met)
            apply_event(first, x, t, P, W, mode, rigid, met, cache)
    return t


def default_substep(params) -> float:
    """RK4 sub-step (s) tied to the stiffest mode: 0.6/omega_max, at most 5 ms.

    omega_max is the highest elastic frequency of the linearised, constrained system (the
    generalized eigenproblem K v = omega^2 M v over hinge angles 0..gamma0, hinges free and
    locked): 430 rad/s for k = 500 N m/rad, three times sqrt(k / I_root), because the light
    fuselage rolls against the wing.  At omega dt = 0.6 impulses stay within 0.3 % of the
    reference (at 0.97 they were 0.7 % off).  Rigid wings leave the aerodynamic and roll
    modes, for which 5 ms keeps lock times within 5e-6 s and impulses within 2e-5 of the
    reference (10 ms does not: 0.7 deg of peak roll); see scripts/bench_physics.py.
    """
    dt = 5e-3
    if not params.rigid:
        dt = min(dt, 0.6 / elastic_omega_max(params))
    return dt


_OMEGA_CACHE: dict = {}


def elastic_omega_max(params) -> float:
    """Highest natural frequency (rad/s) of the elastic modes, over the deployment."""
    # M does not depend on k, so omega = sqrt(k) * omega(k = 1): cache per mass geometry
    P = params.pack()
    key = P[: PARAM.SPRING_T0].tobytes() + P[PARAM.GAMMA0 : PARAM.GAMMA0 + 1].tobytes()
    if key not in _OMEGA_CACHE:
        _OMEGA_CACHE[key] = _unit_omega_max(params)
    return _OMEGA_CACHE[key] * math.sqrt(params.wing_stiffness)


def _unit_omega_max(params) -> float:
    """omega_max at k = 1 N m/rad: the largest eigenvalue of K v = omega^2 M v over the sweep.

    K = E E^T has only the two elastic rows (u7, u8), so the nonzero omega^2 are the
    eigenvalues of the 2 x 2 block G = E^T M^-1 E; its columns come from the engine's own
    Cholesky solve (``constrained_solve``, hinges free: C = I; locked: the first 8 rows) and
    its largest eigenvalue in closed form.  No LAPACK: its kernels differ between CPUs in the
    last bit, and with them the sub-step and every elastic trajectory (``np.linalg.eigvals``
    gave omega 2 ulp apart on two machines)."""
    e7, e8 = SPEED.U7, SPEED.U7 + 1
    h = np.eye(2)  # the hinge columns of C when both hinges are free: (u9), (u10)
    A, y = np.empty((NU, NU)), np.empty(NU)
    g7, g8, rhs = np.empty(NU), np.empty(NU), np.zeros(NU)
    omega2 = 0.0
    for M in sweep_mass_matrices(params):
        nh = M.shape[0] - 8
        for e, g in ((e7, g7), (e8, g8)):
            rhs[:] = 0.0
            rhs[e] = 1.0
            constrained_solve(M, rhs, 8, h, nh, g, A, y)
        a, b, d = g7[e7], 0.5 * (g7[e8] + g8[e7]), g8[e8]
        half = 0.5 * (a - d)
        omega2 = max(omega2, 0.5 * (a + d) + math.sqrt(half * half + b * b))
    return math.sqrt(omega2)


def sweep_mass_matrices(params):
    """The mass matrices omega_max is taken over: the wings together at 13 hinge angles from 0
    to gamma0, each with the hinges free (10 x 10) and locked (8 x 8, u9 and u10 removed)."""
    from deploy_env.physics.dynamics import mass_matrix_and_forces
    from deploy_env.wind.field import wind_vector

    P = params.pack()
    P[PARAM.AERO_ON] = 0.0
    W = wind_vector()
    for q in np.linspace(0.0, params.gamma0, 13):
        x = np.zeros(NX)
        x[3] = 1.0
        x[STATE.Q9] = x[STATE.Q9 + 1] = q
        M, _ = mass_matrix_and_forces(x, 0.0, P, W)
        yield M
        yield np.ascontiguousarray(M[:8, :8])


@njit(cache=True, parallel=True)
def _derivative_batch(X, T, P, W, MODE, rigid, XD):
    for e in prange(X.shape[0]):
        derivative(X[e], T[e], P[e], W[e], MODE[e], rigid[e], XD[e], new_cache())


def derivative_batch(X, T, P, W, MODE):
    """Batched state derivative x' (N, 21) of states X (N, 21) in modes MODE (N, 3)."""
    X = np.ascontiguousarray(X, dtype=float)
    n = X.shape[0]
    T = np.broadcast_to(np.asarray(T, dtype=float), (n,)).copy()
    P = np.ascontiguousarray(np.broadcast_to(P, (n, np.shape(P)[-1])), dtype=float)
    W = np.ascontiguousarray(np.broadcast_to(W, (n, np.shape(W)[-1])), dtype=float)
    MODE = np.ascontiguousarray(np.broadcast_to(MODE, (n, 3)), dtype=np.int64)
    rigid = P[:, PARAM.RIGID] > 0.5
    XD = np.empty_like(X)
    _derivative_batch(X, T, P, W, MODE, rigid, XD)
    return XD
