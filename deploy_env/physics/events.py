"""The deployment's events: their functions of the state and their location inside one RK4
sub-step (integrator.py cuts the sub-step at the earliest).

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

Each event function crosses from < 0 to >= 0.  A sign change over a sub-step is located on
the integrator's own partial step from the sub-step's start (``locate_crossing``, to a bracket
of ``TIME_TOL``): each trial point is the root of a polynomial model of the function
(docs/MODEL.md section 3), and the partial step to the bracket's right end is kept for the
cut.  A crossing that turns back inside the step shows no sign change at its ends: a hinge
angle's turning point (the sign change of u_i) is located too (``hidden_angle_crossing``), and
the earliest of the functions that are >= 0 at the cut is taken (``earliest_crossing``;
docs/MODEL.md, "Crossings that turn back inside a step").
"""

from __future__ import annotations

import math

from numba import njit

from deploy_env.physics.cache import NCACHE, clear, new_cache
from deploy_env.physics.constraints import (
    FREE,
    MODE_ENGAGED,
    STOP,
    TRANS_STICK,
    slip_sign,
    stop_release_acceleration,
    transmission_slip_sign,
    transmission_torque,
)
from deploy_env.physics.local import local_array
from deploy_env.physics.params import PARAM
from deploy_env.physics.rk4 import rk4_from_k1
from deploy_env.physics.state import NX, SPEED, STATE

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
TIME_TOL = 1e-12  # s: bracket width of the located event time
STOP_TOL = 1e-14  # rad: a free wing starting on its stop is caught once q < -STOP_TOL
TURN_MARGIN = 1e-2  # rad: slack of the bound on a hinge angle's turn inside one sub-step


@njit(cache=True, inline="always")
def angle_event_wing(k):
    """The hinge (0: wing B, 1: wing C) of hinge-angle event k (k < EV_LEAVE_STOP)."""
    return k - EV_LOCK if k < EV_STOP else k - EV_STOP


@njit(cache=True, inline="always")
def _hinge_event(k, q9, q10, gamma0, mode_b, mode_c):
    """The hinge-angle event functions (k < EV_LEAVE_STOP) of a free hinge: LOCK q_i - gamma0,
    STOP -q_i - STOP_TOL; -1 for a hinge that is held.  No assembly needed."""
    wing = angle_event_wing(k)
    if (mode_b if wing == 0 else mode_c) != FREE:
        return -1.0
    q = q9 if wing == 0 else q10
    return q - gamma0 if k < EV_STOP else -q - STOP_TOL


@njit(cache=True, inline="always")
def _angle_event(k, x, P, mode):
    """:func:`_hinge_event` of state x."""
    return _hinge_event(k, x[STATE.Q9], x[STATE.Q9 + 1], P[PARAM.GAMMA0], mode[0], mode[1])


@njit(cache=True, inline="always")
def _needs_assembly(k, mode_b, mode_c, engaged, capacity):
    """True if event function k is the one of a stopped hinge's release (LEAVE_STOP) or of a
    sticking clutch's capacity (SLIP): those take M and f; every other one is a function of
    the hinge angles and rates."""
    if k == EV_LEAVE_STOP:
        return mode_b == STOP
    if k == EV_LEAVE_STOP + 1:
        return mode_c == STOP
    if k == EV_SLIP:
        return engaged == TRANS_STICK and (mode_b == FREE or mode_c == FREE) and capacity < math.inf
    return False


@njit(cache=True, inline="always")
def _plain_event(k, q9, q10, u9, u10, gamma0, mode_b, mode_c, engaged, release_at, engage_at):
    """Event function k where it needs no assembly (not :func:`_needs_assembly`), from
    scalars; -1 for an inactive event."""
    if k < EV_LEAVE_STOP:
        return _hinge_event(k, q9, q10, gamma0, mode_b, mode_c)
    if k == EV_RELEASE:
        # a release angle at or beyond gamma0 is full synchronization: the last lock, not a
        # release, ends the coupling (with a slipping clutch the mean angle reaches gamma0
        # exactly at that lock)
        if engaged != 0 and release_at < gamma0:
            return 0.5 * (q9 + q10) - release_at
        return -1.0
    if k == EV_ENGAGE:
        if engaged == 0 and engage_at < NO_ANGLE:
            return 0.5 * (q9 + q10) - engage_at
        return -1.0
    if k == EV_STICK:
        s = transmission_slip_sign(engaged)
        if s != 0.0:
            return -s * (u9 - u10)
    return -1.0  # LEAVE_STOP off the stop, SLIP without a sticking clutch of finite capacity


@njit(cache=True)
def _assembled_event(k, x, t, P, W, mode, rigid, cache):
    """Event function k where :func:`_needs_assembly`: a stopped hinge's acceleration with the
    stop let go, or the excess of the clutch's torque over its capacity."""
    if k < EV_RELEASE:
        return stop_release_acceleration(x, t, P, W, mode, rigid, k - EV_LEAVE_STOP, cache)
    return abs(transmission_torque(x, t, P, W, mode, rigid, cache)) - P[PARAM.TRANS_CAP]


@njit(cache=True)
def event_function(k, x, t, P, W, mode, rigid, sched, cache=None):
    """Value of event function k at (x, t); an inactive event returns -1.  The clutch's and
    the stops' functions take M and f from the assembly ``cache`` of (x, t)."""
    if _needs_assembly(k, mode[0], mode[1], mode[MODE_ENGAGED], P[PARAM.TRANS_CAP]):
        if cache is None:
            cache = new_cache()
        return _assembled_event(k, x, t, P, W, mode, rigid, cache)
    i = STATE.U + SPEED.U9
    return _plain_event(
        k,
        x[STATE.Q9],
        x[STATE.Q9 + 1],
        x[i],
        x[i + 1],
        P[PARAM.GAMMA0],
        mode[0],
        mode[1],
        mode[MODE_ENGAGED],
        sched[0],
        sched[1],
    )


@njit(cache=True)
def all_events(x, t, P, W, mode, rigid, sched, g, cache):
    """Every event function at (x, t) into g (the assembly ``cache`` of (x, t) shared).  The
    state's scalars are read once and the functions without an assembly evaluated on them:
    no call per event, whose seven arrays would each be reference-counted."""
    i = STATE.U + SPEED.U9
    q9, q10, u9, u10 = x[STATE.Q9], x[STATE.Q9 + 1], x[i], x[i + 1]
    gamma0, capacity = P[PARAM.GAMMA0], P[PARAM.TRANS_CAP]
    mode_b, mode_c, engaged = mode[0], mode[1], mode[MODE_ENGAGED]
    release_at, engage_at = sched[0], sched[1]
    for k in range(NE):
        if _needs_assembly(k, mode_b, mode_c, engaged, capacity):
            g[k] = _assembled_event(k, x, t, P, W, mode, rigid, cache)
        else:
            g[k] = _plain_event(
                k, q9, q10, u9, u10, gamma0, mode_b, mode_c, engaged, release_at, engage_at
            )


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
def _cubic_root(c0, c1, c2, c3, x, lo, hi, tol):
    """The root in (lo, hi) of c0 + c1 x + c2 x^2 + c3 x^3, negative at lo and >= 0 at hi:
    Newton from x, bisection of the bracket where a step would leave it, stopped once a step
    is at most ``tol``."""
    for _ in range(40):
        px = c0 + x * (c1 + x * (c2 + x * c3))
        if px < 0.0:
            lo = x
        else:
            hi = x
        dpx = c1 + x * (2.0 * c2 + 3.0 * x * c3)
        xn = x - px / dpx if dpx != 0.0 else -1.0
        if not (xn > lo and xn < hi):
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= tol:
            return xn
        x = xn
    return x


@njit(cache=True, inline="always")
def _model_root(fa, fb, da, db):
    """The root in (0, 1) of the polynomial model of an event function on its bracket, in the
    bracket's unit s: the values fa < 0 <= fb at s = 0, 1 and the slopes da, db (d/ds, NaN
    where unknown): the cubic Hermite interpolant with both, a parabola with one, the secant
    with none (no physics is evaluated)."""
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
    return _cubic_root(c0, c1, c2, c3, s, 0.0, 1.0, 1e-16)


@njit(cache=True, inline="always")
def _anchored_root(g0, s0, a, fa, b, fb):
    """The root in (a, b) of the cubic through (0, g0) with slope s0 and through (a, fa),
    (b, fb), 0 < a < b, fa < 0 <= fb: the model of an event function whose slope is known at
    the step's start only, once the bracket has left it."""
    ra = fa - g0 - s0 * a
    rb = fb - g0 - s0 * b
    det = a * a * b * b * (b - a)
    c2 = (ra * b * b * b - rb * a * a * a) / det
    c3 = (rb * a * a - ra * b * b) / det
    return _cubic_root(g0, s0, c2, c3, (a * fb - b * fa) / (fb - fa), a, b, 1e-16 * b)


@njit(cache=True)
def locate_crossing(k, x, t, h, ga, gb, P, W, mode, rigid, sched, turn, k1, yh, wh, yb):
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
    y = local_array(NX)
    at_y = local_array(NCACHE)
    clear(at_y)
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


@njit(cache=True, inline="always")
def turns_back(k, hinge_mode, u_start, u_end):
    """The precondition of :func:`hidden_angle_crossing` on scalars, for hinge-angle event k
    (k < EV_LEAVE_STOP): the hinge is free in ``hinge_mode`` and the event function's rate (u
    for LOCK, -u for STOP; u_start, u_end: the hinge's rate at the sub-step's ends) turns from
    > 0 to < 0.  The integrator calls the location only then: a call costs the reference
    counting of its arrays, and most events are inactive or far from turning."""
    if hinge_mode != FREE:
        return False
    if k < EV_STOP:
        return u_start > 0.0 and u_end < 0.0
    return -u_start > 0.0 and -u_end < 0.0


@njit(cache=True)
def hidden_angle_crossing(k, x, xn, wn, t, h, g0k, P, W, mode, rigid, sched, k1, yk):
    """The crossing of hinge-angle event k (LOCK or STOP of a free hinge) that the sub-step's
    ends do not show: q_i passes its stop (or gamma0) and turns back inside (0, h), so the event
    function is < 0 at both ends.  Its rate turning from > 0 to < 0 brackets its maximum; if
    the function is >= 0 there, the first crossing lies in (0, t_max].  Returns its located
    time and the clutch's work up to it (the state there in ``yk``), or -1.0 if there is none.
    ``xn``, ``wn``: the state at h and the work over the sub-step."""
    if k >= EV_LEAVE_STOP:
        return -1.0, 0.0
    wing = angle_event_wing(k)
    iu = STATE.U + SPEED.U9 + wing
    if not turns_back(k, mode[wing], x[iu], xn[iu]):
        return -1.0, 0.0
    r0 = angle_event_rate(k, x)
    r1 = angle_event_rate(k, xn)
    # far from the crossing, the turn cannot reach it: over the step the function rises above
    # its larger end value by less than h (|r0| + |r1|) + h^2 |g''(0)| (a Taylor bound with a
    # factor of two on each term) plus TURN_MARGIN for the higher terms; then there is no
    # crossing, and the located maximum (3-4 partial steps) would show the same
    g1k = _angle_event(k, xn, P, mode)
    accel = k1[iu]
    reach = h * (r0 - r1) + h * h * abs(accel) + TURN_MARGIN
    if max(g0k, g1k) + reach < 0.0:
        return -1.0, 0.0
    t_max, w_max = locate_crossing(
        k, x, t, h, -r0, -r1, P, W, mode, rigid, sched, True, k1, xn, wn, yk
    )
    g_max = _angle_event(k, yk, P, mode)  # yk: the state at t_max
    if g_max < 0.0:
        return -1.0, 0.0
    return locate_crossing(
        k, x, t, t_max, g0k, g_max, P, W, mode, rigid, sched, False, k1, yk, w_max, yk
    )


@njit(cache=True)
def earliest_crossing(first, th, x, t, g0, g1, P, W, mode, rigid, sched, k1, ycut, wcut):
    """The step is cut at th for event ``first``; an event function that is < 0 at both ends of
    the sub-step but >= 0 at th crossed unseen before th (and turned back): it comes first.
    Located on (0, th] and repeated until no function has crossed before the cut.  ``ycut``,
    ``wcut``: the state at th and the work up to it, updated with the cut; returns the event,
    the cut and the work."""
    g = local_array(NE)
    yk = local_array(NX)
    at_y = local_array(NCACHE)
    for _ in range(NE):
        clear(at_y)
        all_events(ycut, t + th, P, W, mode, rigid, sched, g, at_y)
        earlier = False
        for k in range(NE):
            if k != first and g0[k] < 0.0 and g1[k] < 0.0 and g[k] >= 0.0:
                tk, wk = locate_crossing(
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
