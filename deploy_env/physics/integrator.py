"""Fixed-step RK4 with located events: the runtime integrator of the deployment.

Within a mode the motion is smooth, and classical RK4 is used with a sub-step ``dt`` tied to
the stiffest mode present (``default_substep``).  At the end of each sub-step the event
functions are evaluated; a sign change is located inside the step on the *integrator's own*
partial step (so the located state is the one RK4 produces, to 1e-12 s; each trial point the
root of a cubic or parabolic model where the function's slopes are known in closed form,
Illinois regula falsi where they are not), the step is cut there (on the partial step the location ended with,
kept rather than integrated again), the event applied (constraints.py) and the integration
continues.  A crossing that turns back inside the step shows no sign change at its
ends: a hinge angle's turning point (the sign change of u_i) is located too, and the earliest
of the functions that are >= 0 at the cut is taken (``_hidden_angle_crossing``,
``_earliest_crossing``; docs/MODEL.md, "Crossings that turn back inside a step").
Events (docs/MODEL.md section 3):

====  ===========================================  ==========================================
code  event function (crossing from < 0 to >= 0)   effect
====  ===========================================  ==========================================
LOCK  q_i - gamma0, hinge FREE                     lock (plastic); both lock together when
(+i)                                               both are at gamma0 (coupled wings)
STOP  -q_i - 1e-14, hinge FREE                      fold-back stop (plastic) at q = 0
(+i)
LEAVE u_i' with the stop let go, hinge on STOP     leaves the stop (no jump)
(+i)
REL.  (q9 + q10)/2 - gamma_release, engaged        release of the transmission (Eq. 4, 8)
ENG.  (q9 + q10)/2 - gamma_engage, released        engagement (impulsive, J9 = -J10; a clutch
                                                   of finite capacity slips instead)
SLIP  abs(T) - T_s, clutch sticking (T: the        the clutch slips (kinetic torque T_k
      transmission's torque, its multiplier)       against the relative rate)
STICK -s (u9 - u10), slipping with s = sgn         the rates have met: sticks if abs(T) < T_s,
                                                   else slips the other way
====  ===========================================  ==========================================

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
    STOP,
    TRANS_OFF,
    TRANS_SLIP_NEG,
    TRANS_SLIP_POS,
    TRANS_STICK,
    accelerations,
    constrained_solve,
    impose,
    impose_seating,
    slip_sign,
    stop_release_acceleration,
    transmission_torque,
)
from deploy_env.physics.kinematics import euler_321
from deploy_env.physics.params import PARAM
from deploy_env.physics.state import NU, NX, SPEED, STATE

# event codes; the first three kinds have one code per wing (code + wing, wing 0 = B, 1 = C)
EV_LOCK = 0  # q_i reaches gamma0 on a free hinge: plastic lock
EV_STOP = 2  # q_i reaches the fold-back stop at q = 0 on a free hinge
EV_LEAVE_STOP = 4  # a stopped wing is pulled outward: it leaves the stop
EV_RELEASE = 6  # the mean hinge angle reaches the scheduled release angle (Eq. 4)
EV_ENGAGE = 7  # the mean hinge angle reaches the scheduled engagement angle
EV_SLIP = 8  # a sticking clutch's torque reaches its capacity: it slips
EV_STICK = 9  # a slipping clutch's rates meet: it sticks (or slips the other way)
NE = 10
NO_ANGLE = 1e9  # "no angle-triggered engagement or release"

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
TIME_TOL = 1e-12  # s: bracket width of the located event time
STOP_TOL = 1e-14  # rad: a free wing starting on its stop is caught once q < -STOP_TOL
TURN_MARGIN = 1e-2  # rad: slack of the bound on a hinge angle's turn inside one sub-step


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
    k1 = np.empty(NX)
    derivative(x, t, P, W, mode, rigid, k1, cache)
    return rk4_from_k1(x, t, h, P, W, mode, rigid, k1, out)


@njit(cache=True)
def rk4_from_k1(x, t, h, P, W, mode, rigid, k1, out):
    """:func:`rk4_step` given its first stage k1 = x'(x, t): every step that starts at (x, t),
    the full sub-step and each partial step of an event's location, shares it."""
    buf = np.empty(4 * NX + NCACHE)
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


@njit(cache=True, inline="always")
def _angle_event(k, x, P, mode):
    """The hinge-angle event functions (k < EV_LEAVE_STOP) of a free hinge: LOCK q_i - gamma0,
    STOP -q_i - STOP_TOL; -1 for a hinge that is held.  No assembly needed."""
    if k < EV_STOP:
        if mode[k - EV_LOCK] == FREE:
            return x[STATE.Q9 + k - EV_LOCK] - P[PARAM.GAMMA0]
        return -1.0
    i = k - EV_STOP
    if mode[i] == FREE:
        return -x[STATE.Q9 + i] - STOP_TOL
    return -1.0


@njit(cache=True)
def event_function(k, x, t, P, W, mode, rigid, sched, cache=None):
    """Value of event function k at (x, t); an inactive event returns -1.  The clutch's and
    the stops' functions take M and f from the assembly ``cache`` of (x, t)."""
    if k < EV_LEAVE_STOP:
        return _angle_event(k, x, P, mode)
    if cache is None:
        cache = new_cache()
    gamma0 = P[PARAM.GAMMA0]
    if k < EV_RELEASE:
        i = k - EV_LEAVE_STOP
        if mode[i] == STOP:
            return stop_release_acceleration(x, t, P, W, mode, rigid, i, cache)
        return -1.0
    mean_q = 0.5 * (x[STATE.Q9] + x[STATE.Q9 + 1])
    if k == EV_RELEASE:
        # a release angle at or beyond gamma0 is full synchronization: the last lock, not a
        # release, ends the coupling (with a slipping clutch the mean angle reaches gamma0
        # exactly at that lock)
        if mode[MODE_ENGAGED] != 0 and sched[0] < gamma0:
            return mean_q - sched[0]
        return -1.0
    if k == EV_ENGAGE:
        if mode[MODE_ENGAGED] == 0 and sched[1] < NO_ANGLE:
            return mean_q - sched[1]
        return -1.0
    if k == EV_SLIP:
        if mode[MODE_ENGAGED] == TRANS_STICK and (mode[0] == FREE or mode[1] == FREE):
            cap = P[PARAM.TRANS_CAP]
            if cap < math.inf:
                return abs(transmission_torque(x, t, P, W, mode, rigid, cache)) - cap
        return -1.0
    s = slip_sign(mode)
    if s != 0.0:
        return -s * (x[STATE.U + SPEED.U9] - x[STATE.U + SPEED.U9 + 1])
    return -1.0


@njit(cache=True)
def all_events(x, t, P, W, mode, rigid, sched, g, cache):
    """Every event function at (x, t) into g (the assembly ``cache`` of (x, t) shared)."""
    for k in range(NE):
        g[k] = event_function(k, x, t, P, W, mode, rigid, sched, cache)


@njit(cache=True)
def angle_event_rate(k, x):
    """d/dt of the hinge-angle event function k at x: u_i for LOCK (q_i - gamma0), -u_i for
    STOP (-q_i - STOP_TOL); 0 for the other events."""
    if k < EV_STOP:
        return x[STATE.U + SPEED.U9 + k - EV_LOCK]
    if k < EV_LEAVE_STOP:
        return -x[STATE.U + SPEED.U9 + k - EV_STOP]
    return 0.0


@njit(cache=True, inline="always")
def _event_slope(k, y, turn, acc, with_acc, mode):
    """d/dt of event function k (``turn``: of minus its rate) along the motion at state y, in
    closed form: the hinge-angle events' and the mean angle's from the rates in y, the clutch's
    relative rate's (EV_STICK) and a turning point's from the accelerations ``acc`` (when
    ``with_acc``); NaN where it is not known without another assembly."""
    if turn:
        if not with_acc:
            return math.nan
        if k < EV_STOP:
            return -acc[STATE.U + SPEED.U9 + k - EV_LOCK]
        return acc[STATE.U + SPEED.U9 + k - EV_STOP]
    if k < EV_LEAVE_STOP:
        return angle_event_rate(k, y)
    if k == EV_RELEASE or k == EV_ENGAGE:
        return 0.5 * (y[STATE.U + SPEED.U9] + y[STATE.U + SPEED.U9 + 1])
    if k == EV_STICK and with_acc:
        return -slip_sign(mode) * (acc[STATE.U + SPEED.U9] - acc[STATE.U + SPEED.U9 + 1])
    return math.nan


@njit(cache=True, inline="always")
def _model_root(fa, fb, da, db):
    """The root in (0, 1) of the polynomial model of an event function on its bracket, in the
    bracket's unit s: the values fa < 0 <= fb at s = 0, 1 and the slopes da, db (d/ds, NaN
    where unknown): the cubic Hermite interpolant with both, a parabola with one, the secant
    with none.  Safeguarded Newton on the model (no physics is evaluated)."""
    s = fa / (fa - fb)
    if math.isnan(da) and math.isnan(db):
        return s
    if math.isnan(db):  # p(0) = fa, p'(0) = da, p(1) = fb
        c0, c1, c2, c3 = fa, da, fb - fa - da, 0.0
    elif math.isnan(da):  # p(0) = fa, p(1) = fb, p'(1) = db
        c0, c1, c2, c3 = fa, 2.0 * (fb - fa) - db, db - (fb - fa), 0.0
    else:  # cubic Hermite
        c0, c1 = fa, da
        c2 = 3.0 * (fb - fa) - 2.0 * da - db
        c3 = 2.0 * (fa - fb) + da + db
    lo = 0.0
    hi = 1.0
    for _ in range(40):
        ps = c0 + s * (c1 + s * (c2 + s * c3))
        if ps < 0.0:
            lo = s
        else:
            hi = s
        dps = c1 + s * (2.0 * c2 + 3.0 * s * c3)
        sn = s - ps / dps if dps != 0.0 else -1.0
        if not (sn > lo and sn < hi):
            sn = 0.5 * (lo + hi)
        if abs(sn - s) <= 1e-16:
            return sn
        s = sn
    return s


@njit(cache=True, inline="always")
def _anchored_root(g0, s0, a, fa, b, fb):
    """The root in (a, b) of the cubic through (0, g0) with slope s0 and through (a, fa),
    (b, fb), 0 < a < b, fa < 0 <= fb: the model of an event function whose slope is known at
    the step's start only, once the bracket has left it.  Safeguarded Newton on the cubic."""
    ra = fa - g0 - s0 * a
    rb = fb - g0 - s0 * b
    det = a * a * b * b * (b - a)
    c2 = (ra * b * b * b - rb * a * a * a) / det
    c3 = (rb * a * a - ra * b * b) / det
    t = (a * fb - b * fa) / (fb - fa)
    lo = a
    hi = b
    for _ in range(40):
        pt = g0 + t * (s0 + t * (c2 + t * c3))
        if pt < 0.0:
            lo = t
        else:
            hi = t
        dpt = s0 + t * (2.0 * c2 + 3.0 * t * c3)
        tn = t - pt / dpt if dpt != 0.0 else -1.0
        if not (tn > lo and tn < hi):
            tn = 0.5 * (lo + hi)
        if abs(tn - t) <= 1e-16 * b:
            return tn
        t = tn
    return t


@njit(cache=True)
def _locate(k, x, t, h, ga, gb, P, W, mode, rigid, sched, turn, k1, yh, wh, yb):
    """The crossing of event k in (0, h]: returns the right end b of a bracket of width at
    most TIME_TOL and the clutch's work over (0, b], with the state at b in ``yb``.

    Each trial point is the root of a polynomial model of the event function on the bracket
    (``_model_root``: its values at the ends and its slopes where they are known in closed form,
    ``_event_slope``; ``_anchored_root``: the step start's value and slope with the ends' values,
    once the bracket has left the start), and regula falsi with the Illinois rule where no
    slope is known.
    ``turn``: the function is minus the rate of hinge-angle event k (``angle_event_rate``),
    whose crossing is the turning point (maximum) of that event function.  ``k1``: x'(x, t),
    the first stage of every partial step.  ``yh``, ``wh``: the state at h and the work over
    (0, h] (the caller has them); the partial step to b is the one the bracket's end was
    evaluated at, so the caller cuts the step there without integrating it again (``yb`` may be
    ``yh``)."""
    a = 0.0
    b = h
    fa = ga
    fb = gb
    sa = _event_slope(k, x, turn, k1, True, mode)
    sb = _event_slope(k, yh, turn, k1, False, mode)
    s0 = sa  # the slope at the step's start, kept as the model's anchor
    ia = fa  # the Illinois-scaled end values of regula falsi
    ib = fb
    side = 0
    y = np.empty(NX)
    at_y = new_cache()
    yb[:] = yh  # (a copy onto itself when yb is yh)
    wb = wh
    for _ in range(100):
        if b - a <= TIME_TOL:
            break
        if math.isnan(sa) and math.isnan(sb):
            if a > 0.0 and not math.isnan(s0):
                c = _anchored_root(ga, s0, a, fa, b, fb)
            else:
                c = (a * ib - b * ia) / (ib - ia)
        else:
            c = a + (b - a) * _model_root(fa, fb, (b - a) * sa, (b - a) * sb)
        if not math.isfinite(c):
            c = 0.5 * (a + b)
        # at least TIME_TOL / 2 inside the bracket: a root next to one end (or at it, to
        # rounding) is closed in by a point on its far side, not crept up on from one side
        c = min(max(c, a + 0.5 * TIME_TOL), b - 0.5 * TIME_TOL)
        wc = rk4_from_k1(x, t, c, P, W, mode, rigid, k1, y)
        if turn:
            fc = -angle_event_rate(k, y)
        else:
            fc = event_function(k, y, t + c, P, W, mode, rigid, sched, at_y)
        sc = _event_slope(k, y, turn, k1, False, mode)
        if fc >= 0.0:
            b = c
            fb = fc
            ib = fc
            sb = sc
            yb[:] = y
            wb = wc
            if side == 1:
                ia *= 0.5
            side = 1
        else:
            a = c
            fa = fc
            ia = fc
            sa = sc
            if side == -1:
                ib *= 0.5
            side = -1
    return b, wb


@njit(cache=True)
def _hidden_angle_crossing(k, x, xn, wn, t, h, g0k, P, W, mode, rigid, sched, k1, yk):
    """The crossing of hinge-angle event k (LOCK or STOP of a free hinge) that the sub-step's
    ends do not show: q_i passes its stop (or gamma0) and turns back inside (0, h), so the event
    function is < 0 at both ends.  Its rate turning from > 0 to < 0 brackets its maximum; if
    the function is >= 0 there, the first crossing lies in (0, t_max].  Returns its located
    time and the clutch's work up to it (the state there in ``yk``), or -1.0 if there is none.
    ``xn``, ``wn``: the state at h and the work over the sub-step."""
    if k >= EV_LEAVE_STOP:
        return -1.0, 0.0
    wing = k - EV_LOCK if k < EV_STOP else k - EV_STOP
    if mode[wing] != FREE:
        return -1.0, 0.0
    r0 = angle_event_rate(k, x)
    r1 = angle_event_rate(k, xn)
    if not (r0 > 0.0 and r1 < 0.0):
        return -1.0, 0.0
    # far from the crossing, the turn cannot reach it: over the step the function rises above
    # its larger end value by less than h (|r0| + |r1|) + h^2 |g''(0)| (a Taylor bound with a
    # factor of two on each term) plus TURN_MARGIN for the higher terms; then there is no
    # crossing, and the located maximum (3-4 partial steps) would show the same
    g1k = _angle_event(k, xn, P, mode)
    accel = k1[STATE.U + SPEED.U9 + wing]
    reach = h * (r0 - r1) + h * h * abs(accel) + TURN_MARGIN
    if max(g0k, g1k) + reach < 0.0:
        return -1.0, 0.0
    t_max, w_max = _locate(k, x, t, h, -r0, -r1, P, W, mode, rigid, sched, True, k1, xn, wn, yk)
    g_max = _angle_event(k, yk, P, mode)  # yk: the state at t_max
    if g_max < 0.0:
        return -1.0, 0.0
    return _locate(k, x, t, t_max, g0k, g_max, P, W, mode, rigid, sched, False, k1, yk, w_max, yk)


@njit(cache=True)
def _earliest_crossing(first, th, x, t, g0, g1, P, W, mode, rigid, sched, k1, ycut, wcut):
    """The step is cut at th for event ``first``; an event function that is < 0 at both ends of
    the sub-step but >= 0 at th crossed unseen before th (and turned back): it comes first.
    Located on (0, th] and repeated until no function has crossed before the cut.  ``ycut``,
    ``wcut``: the state at th and the work up to it, updated with the cut; returns the event,
    the cut and the work."""
    g = np.empty(NE)
    yk = np.empty(NX)
    at_y = new_cache()
    for _ in range(NE):
        clear(at_y)
        all_events(ycut, t + th, P, W, mode, rigid, sched, g, at_y)
        earlier = False
        for k in range(NE):
            if k != first and g0[k] < 0.0 and g1[k] < 0.0 and g[k] >= 0.0:
                tk, wk = _locate(
                    k, x, t, th, g0[k], g[k], P, W, mode, rigid, sched, False, k1, ycut, wcut, yk
                )
                if tk < th:
                    first = k
                    th = tk
                    ycut[:] = yk
                    wcut = wk
                    earlier = True
        if not earlier:
            break
    return first, th, wcut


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
        trial = mode.copy()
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
        torque = transmission_torque(x, t, P, W, mode, rigid, cache)
        if abs(torque) >= cap:
            mode[MODE_ENGAGED] = TRANS_SLIP_NEG if torque > 0.0 else TRANS_SLIP_POS
            _count_switch(t, tr, mode[MODE_ENGAGED], met)
            return True
        return False
    s = slip_sign(mode)
    if free_any and s * rel > 0.0:
        return False
    mode[MODE_ENGAGED] = TRANS_STICK
    if rel != 0.0:
        J = np.empty(NU)
        impose(x, t, P, W, mode, rigid, J, cache)
        met[METRIC.TRANS_IMPULSE] += abs(J[SPEED.U9]) if mode[0] == FREE else abs(J[SPEED.U9 + 1])
    if free_any:
        torque = transmission_torque(x, t, P, W, mode, rigid, cache)
        if abs(torque) >= cap:
            mode[MODE_ENGAGED] = TRANS_SLIP_NEG if torque > 0.0 else TRANS_SLIP_POS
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
    J = np.empty(NU)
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
    J = np.empty(NU)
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
    udot = np.empty(NU)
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
    J = np.empty(NU)
    if k < EV_STOP:
        # a rigid transmission clamps the other wing; a finite-torque clutch passes no impulse
        engaged = mode[MODE_ENGAGED] != TRANS_OFF and not _finite_clutch(P)
        locking = np.zeros(2, dtype=np.bool_)
        for i in range(2):
            if mode[i] == FREE and (i == k - EV_LOCK or x[STATE.Q9 + i] >= gamma0 - LOCK_TOL):
                locking[i] = True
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
    g0 = np.empty(NE)
    g1 = np.empty(NE)
    xn = np.empty(NX)
    k1 = np.empty(NX)
    yk = np.empty(NX)  # the state at a located crossing
    ycut = np.empty(NX)  # the state at the cut (the earliest crossing)
    at_end = new_cache()  # the assembly at the sub-step's end, if its events needed one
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
                tk, wk = _locate(
                    k, x, t, h, g0[k], g1[k], P, W, mode, rigid, sched, False, k1, xn, work, yk
                )
            elif g0[k] < 0.0:
                tk, wk = _hidden_angle_crossing(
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
            first, th, wcut = _earliest_crossing(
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
