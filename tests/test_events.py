"""The event engine: locks, the coupled lock, fold-back stops, release and engagement.

Event times are located inside the step (Illinois regula falsi on RK4's own partial step,
bracket 1e-12 s), so they agree with the DOP853 reference (rtol = atol = 1e-10, its own event
times good to ~1e-10 s) to within RK4's truncation error.  At the default sub-step that error
is 1e-8..1e-6 s; the 1e-9 s check therefore uses dt = 0.5 ms for rigid wings (measured
worst 3e-10 s) and 0.1 ms for k = 500 (measured worst 1.2e-9 s at 0.25 ms, 16x less at 0.1 ms).
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from deploy_env.physics.constraints import (
    FREE,
    LOCK,
    STOP,
    TRANS_SLIP_NEG,
    accelerations,
    stop_release_acceleration,
)
from deploy_env.physics.dynamics import mass_matrix_and_forces
from deploy_env.physics.events import NO_ANGLE
from deploy_env.physics.integrator import METRIC, advance, new_metrics, set_transmission
from deploy_env.physics.params import AircraftParams
from deploy_env.physics.simulate import Schedule, _reference_segment, initial_state, simulate
from deploy_env.physics.state import NU, NX, SPEED, STATE
from deploy_env.wind.field import wind_vector

RIGID = math.inf
RIGID_TRANSMISSION = math.inf  # the note's Eq. 3; the slip clutch: tests/test_clutch.py
K_ELASTIC = 500.0


# ----------------------------------------------------------------------------- lock times
@pytest.mark.parametrize(
    "configuration, k, gamma, wind, dt",
    [
        ("LD", RIGID, 0.0, (0.0, 8.0, 0.0), 2.5e-4),
        ("LD", RIGID, 70.0, (0.0, 10.0, 0.0), 2.5e-4),
        ("UD", RIGID, 45.0, (-5.0, 5.0, 0.0), 2.5e-4),
        ("UD", RIGID, 120.0, (0.0, 10.0, 0.0), 2.5e-4),
        ("LD", K_ELASTIC, 70.0, (0.0, 10.0, 0.0), 1e-4),
        ("UD", K_ELASTIC, 0.0, (0.0, 10.0, 0.0), 1e-4),
    ],
)
def test_event_times_located_to_1e_9(configuration, k, gamma, wind, dt):
    p = AircraftParams(configuration=configuration, wing_stiffness=k)
    sched = Schedule.fixed_gamma(gamma)
    a = simulate(p, sched, wind=wind, dt=dt, record_interval=5e-3)
    b = simulate(p, sched, wind=wind, record_interval=5e-3, method="reference")
    assert a.success and b.success
    assert abs(a.t_B - b.t_B) < 1e-9
    assert abs(a.t_C - b.t_C) < 1e-9
    if 0.0 < gamma < p.gamma0_deg:  # at gamma0 the lock comes first: no release
        assert abs(a.t_release - b.t_release) < 1e-9
    # located inside a step, not at a step end
    assert min(abs(a.t_B / dt - round(a.t_B / dt)), abs(a.t_C / dt - round(a.t_C / dt))) > 1e-6


# ----------------------------------------------------------------------------- coupled lock
@pytest.mark.parametrize("configuration", ["LD", "UD"])
@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
@pytest.mark.parametrize(
    "schedule",
    [Schedule.fixed_gamma(120.0), Schedule(engaged_at_launch=True)],
    ids=["gamma=gamma0", "never-released"],
)
def test_simultaneous_lock_while_coupled(configuration, k, schedule):
    p = AircraftParams(
        transmission_torque_capacity=RIGID_TRANSMISSION,
        configuration=configuration,
        wing_stiffness=k,
    )
    wind = (0.0, 12.0, 0.0)  # a sidewind: uncoupled, the wings would lock apart
    for method in ("rk4", "reference"):
        r = simulate(p, schedule, wind=wind, method=method)
        assert r.success
        assert r.t_B == r.t_C  # one event, bit for bit
        assert r.transmission_impulse == 0.0  # no wing was clamped by the other one
        assert r.I_B < 0.0 and r.I_C < 0.0
        if p.rigid:
            # M(q) is mirror-symmetric at q9 = q10 = gamma0 and the jump du depends on u-
            # only through u9 = u10 (the fuselage motion is allowed): equal impulses in any wind
            assert r.I_B == pytest.approx(r.I_C, rel=1e-12)
        else:  # q7 != q8 breaks the symmetry of M
            assert abs(r.I_B - r.I_C) > 1e-6 * abs(r.I_B)
        if method == "reference":  # the reference records every event: exactly one at t_B
            assert np.count_nonzero(r.time == r.t_B) == 1
    free = simulate(p, Schedule(), wind=wind)
    assert abs(free.t_B - free.t_C) > 1e-3


# ----------------------------------------------------------------------------- fold-back stop
def _stop_force(r, p, wind, i):
    """Hinge i's acceleration at each recorded state if its stop let go (< 0: pushed in)."""
    P = p.pack()
    W = wind_vector(mean=wind)
    out = []
    for t, x, eng in zip(r.time, r.states, r.engaged, strict=True):
        mode = np.array([FREE, FREE, int(eng)], np.int64)
        for j, t_lock in enumerate((r.t_B, r.t_C)):
            if t_lock is not None and t >= t_lock:
                mode[j] = LOCK
        mode[i] = STOP
        out.append(stop_release_acceleration(x, t, P, W, mode, p.rigid, i))
    return np.array(out)


def test_wing_held_on_stop_while_pushed_and_released_when_force_turns():
    """LD, rigid, 13 m/s sidewind from port: C is pressed on the fuselage for ~0.13 s."""
    p = AircraftParams()
    wind = (0.0, 13.0, 0.0)
    r = simulate(p, Schedule(), wind=wind, record_interval=1e-3)
    on = r.q10 == 0.0
    assert on[:100].all()  # pressed from launch
    assert r.success  # and it deploys afterwards
    last_on = np.flatnonzero(on).max()
    assert 0.1 < r.time[last_on] < 0.2
    assert not on[last_on + 1 :].any()
    # while on the stop: at rest, and the stop is pushing (the free acceleration is inward)
    assert np.all(r.states[on, STATE.U + SPEED.U9 + 1] == 0.0)
    g = _stop_force(r, p, wind, 1)
    assert np.all(g[on] < 0.0)
    # off the stop: moving outward
    assert np.all(r.q10[last_on + 1 :] > 0.0)
    assert r.states[last_on + 1, STATE.U + SPEED.U9 + 1] > 0.0
    # it leaves when the force turns: the reference locates the zero of that force, and the
    # RK4 trajectory off the stop follows the reference's
    ref = simulate(p, Schedule(), wind=wind, record_interval=1e-3, method="reference")
    rg = _stop_force(ref, p, wind, 1)
    k = np.flatnonzero(ref.q10 == 0.0).max()  # the reference's state at the release event
    assert ref.time[k] != round(ref.time[k], 3)  # an event time, not a record time
    assert abs(rg[k]) < 1e-6 * np.abs(rg[: k - 1]).max()
    assert 0.0 < ref.time[k] - r.time[last_on] < 1e-3
    common = np.intersect1d(np.round(r.time, 9), np.round(ref.time, 9))
    common = common[(common > ref.time[k]) & (common < 0.3)]
    ia = np.searchsorted(np.round(r.time, 9), common)
    ib = np.searchsorted(np.round(ref.time, 9), common)
    assert np.max(np.abs(r.q10[ia] - ref.q10[ib])) < 1e-6


def test_fold_back_impact_is_plastic():
    """19 m/s sidewind: C leaves the stop, is blown back onto it (plastic impact), rests on
    the stop with u = 0 while pushed, and leaves again later.  (Fins of 0.03 m^2 turn the
    fuselage into the wind fast enough to free it again; with the default fins and the body's
    Munk moment it stays pinned, docs/MODEL.md 2.4.)"""
    p = AircraftParams(tail_area=0.03)
    wind = (0.0, 19.0, 0.0)
    r = simulate(p, Schedule(), wind=wind, record_interval=1e-3, t_final=1.0)
    on = r.q10 == 0.0
    changes = np.flatnonzero(np.diff(on.astype(int)))
    assert len(changes) >= 3  # leave, come back, leave again
    assert r.metrics[METRIC.STOP_IMPULSE] > 1e-3  # the return was an impact
    assert np.all(r.states[on, STATE.U + SPEED.U9 + 1] == 0.0)
    g = _stop_force(r, p, wind, 1)
    assert np.all(g[on] < 0.0)
    assert r.q10[-1] > 0.1  # free again at the end


# ----------------------------------------------------------------------------- release
@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
@pytest.mark.parametrize("gamma", [30.0, 45.0, 70.0, 100.0])
def test_release_at_gamma_exactly(k, gamma):
    p = AircraftParams(wing_stiffness=k)
    g = math.radians(gamma)
    wind = (0.0, 10.0, 0.0)
    r = simulate(p, Schedule.fixed_gamma(gamma), wind=wind)
    assert r.t_release is not None and r.success
    assert abs(r.metrics[METRIC.Q_RELEASE] - g) < 1e-9
    rel = np.flatnonzero(~r.engaged)[0]
    assert r.time[rel] >= r.t_release
    assert np.all(r.engaged[:rel]) and not np.any(r.engaged[rel:])
    assert np.all(0.5 * (r.q9[:rel] + r.q10[:rel]) < g)
    ref = simulate(p, Schedule.fixed_gamma(gamma), wind=wind, method="reference")
    i = np.flatnonzero(ref.time == ref.t_release)
    assert len(i) == 1  # the reference records the state at the release event
    x = ref.states[i[0]]
    assert abs(x[9] - x[10]) < 1e-12  # coupled from launch without offset: q9 = q10 = gamma
    assert abs(x[9] - g) < 1e-9
    assert abs(r.t_release - ref.t_release) < 1e-7


def test_gamma_zero_is_unsynchronized_from_launch():
    p = AircraftParams()
    wind = (0.0, 10.0, 0.0)
    a = simulate(p, Schedule.fixed_gamma(0.0), wind=wind)
    b = simulate(p, Schedule(), wind=wind)
    c = simulate(p, Schedule(engaged_at_launch=True, release_deg=0.0), wind=wind)
    assert not a.engaged.any() and a.t_release is None
    assert c.t_release == 0.0 and not c.engaged.any()
    for r in (a, c):
        assert np.array_equal(r.states, b.states)
        assert (r.t_B, r.t_C, r.I_B, r.I_C) == (b.t_B, b.t_C, b.I_B, b.I_C)
        assert r.transmission_impulse == 0.0
    assert np.abs(a.q9 - a.q10).max() > 0.05


# ----------------------------------------------------------------------------- engagement
@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
def test_mid_flight_engagement_impulse(k):
    p = AircraftParams(transmission_torque_capacity=RIGID_TRANSMISSION, wing_stiffness=k)
    P = p.pack()
    wind = (0.0, 10.0, 0.0)
    t_e = 0.1
    pre = simulate(p, Schedule(), wind=wind, t_final=t_e)
    x = pre.states[-1].copy()
    assert abs(x[STATE.U + SPEED.U9] - x[STATE.U + SPEED.U9 + 1]) > 0.1 and pre.time[
        -1
    ] == pytest.approx(t_e, abs=1e-12)
    xm = x.copy()
    mode = np.array([FREE, FREE, 0], np.int64)
    met = new_metrics()
    W = wind_vector(mean=wind)
    set_transmission(x, t_e, P, W, mode, met, True)
    assert mode[2] == 1
    assert x[STATE.U + SPEED.U9] == x[STATE.U + SPEED.U9 + 1]
    assert np.array_equal(x[: STATE.U], xm[: STATE.U])
    M, _ = mass_matrix_and_forces(x, t_e, P, W)
    J = M @ (x[STATE.U :] - xm[STATE.U :])
    assert abs(J[8]) > 1e-3
    assert abs(J[8] + J[9]) <= 1e-12 * abs(J[8])  # J9 = -J10
    # no impulse along the allowed motions (round-off of M u-, whose translation part is ~180)
    others = J[:6] if p.rigid else J[:8]
    assert np.max(np.abs(others)) <= 1e-14 * np.max(np.abs(M @ xm[STATE.U :]))
    assert met[METRIC.TRANS_IMPULSE] == pytest.approx(abs(J[8]), rel=1e-12)
    assert met[METRIC.N_ENGAGE] == 1.0
    # simulate() reports the same transmission impulse (stopped before the first lock, at
    # which the transmission would clamp the other wing and add that impulse too)
    r = simulate(p, Schedule(engage_time=t_e), wind=wind, t_final=t_e + 0.02)
    assert r.t_B is None and r.t_C is None
    assert r.transmission_impulse == pytest.approx(abs(J[8]), rel=1e-9)
    before = r.time < t_e - 1e-12
    assert not r.engaged[before].any() and r.engaged[~before].all()
    # engaging with equal rates is no event at all
    x2 = xm.copy()
    x2[STATE.U + SPEED.U9 + 1] = x2[STATE.U + SPEED.U9]
    met2 = new_metrics()
    y = x2.copy()
    set_transmission(y, t_e, P, W, np.array([FREE, FREE, 0], np.int64), met2, True)
    assert np.allclose(y, x2, rtol=0, atol=1e-13) and met2[METRIC.N_ENGAGE] == 0.0
    assert met2[METRIC.TRANS_IMPULSE] < 1e-12


# ----------------------------------------------------------------------------- locked stays
@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
@pytest.mark.parametrize(
    "schedule, wind",
    [
        (Schedule(), (0.0, 13.0, 0.0)),
        (Schedule.fixed_gamma(45.0), (-10.0, 8.0, 0.0)),
        (Schedule(engage_time=0.6), (10.0, -5.0, 0.0)),
    ],
)
def test_locked_wing_stays_locked(k, schedule, wind):
    p = AircraftParams(wing_stiffness=k)
    r = simulate(p, schedule, wind=wind, stop_when_locked=False, t_final=1.5)
    assert r.success and r.time[-1] == pytest.approx(1.5)
    for i, t_lock in enumerate((r.t_B, r.t_C)):
        after = r.time >= t_lock
        assert after.sum() > 100
        assert np.all(r.states[after, 9 + i] == p.gamma0)
        assert np.all(r.states[after, STATE.U + SPEED.U9 + i] == 0.0)
    if not p.rigid:  # the wings still vibrate on their elastic axes
        late = r.time > max(r.t_B, r.t_C)
        assert np.ptp(r.states[late, 7]) > 1e-4


# ----------------------------------------------------------------------------- regression
# the reference path once found a stop-release root on the g < 0 side, undid it and found it
# again forever (LD, k=500, 20 m/s)
def test_reference_stop_release_does_not_chatter(monkeypatch):
    sim_mod = sys.modules["deploy_env.physics.simulate"]
    original = sim_mod.apply_event
    count = []

    def guarded(k, x, t, *args):
        count.append(t)
        if len(count) > 300:
            raise RuntimeError(f"event storm at t = {t}")
        return original(k, x, t, *args)

    monkeypatch.setattr(sim_mod, "apply_event", guarded)
    p = AircraftParams(wing_stiffness=K_ELASTIC)
    r = simulate(p, Schedule(), wind=(0.0, 20.0, 0.0), method="reference", t_final=0.3)
    assert len(count) < 50 and r.time[-1] == pytest.approx(0.3)
    assert NU == 10


# a stop crossed and recrossed inside one sub-step (a hypothesis draw of test_properties: UD,
# rigid, wind (45, 0, 0), light turbulence): wing C on its stop, the clutch slipping; its
# kinetic torque (1.6 N m) turns the inward-moving wing B at ~70 rad/s^2, and B would dip
# below q = 0 and come back within the 5 ms sub-step, unseen at either end.  The rates meet
# (EV_STICK) at the bottom of that dip: the clutch stuck there and held B below its stop.
def _dip_through_the_stop():
    p = AircraftParams(configuration="UD")
    P = p.pack()
    W = wind_vector(mean=(45.0, 0.0, 0.0))
    x = initial_state(p, 0.0)
    x[STATE.Q9] = 1.5e-6
    x[STATE.U + SPEED.U9] = -0.031
    mode = np.array([FREE, STOP, TRANS_SLIP_NEG], np.int64)
    return p, P, W, x, mode


def test_stop_crossed_and_recrossed_within_a_substep_is_caught():
    """B reaches its stop at t* = (-u - sqrt(u^2 - 2 a q)) / a (a: its acceleration by the
    slipping clutch, nearly constant over 5e-5 s), is stopped there (plastic), and the clutch
    sticks: the slip time is t*.  The DOP853 reference, with the turning points of the event
    functions among its events, agrees."""
    p, P, W, x, mode = _dip_through_the_stop()
    udot = np.empty(NU)
    accelerations(x, 0.0, P, W, mode, p.rigid, udot)
    q, u, a = x[STATE.Q9], x[STATE.U + SPEED.U9], udot[SPEED.U9]
    assert a > 0.0 and u * u / (2.0 * a) > 2.0 * q  # the free path dips below 0
    assert -u / a < 1e-3  # and turns back inside the first sub-step
    t_stop = (-u - math.sqrt(u * u - 2.0 * a * q)) / a
    sched = np.full(2, NO_ANGLE)
    met = new_metrics()
    advance(x, mode, met, 0.0, 5e-3, P, W, 5e-3, sched)
    assert met[METRIC.STOP_IMPULSE] > 0.0  # B was stopped: a plastic impact
    assert met[METRIC.SLIP_TIME] == pytest.approx(t_stop, rel=1e-6)  # measured 2.4e-8
    assert x[STATE.Q9] == x[STATE.Q9 + 1]  # both left the stop together, stuck
    # the DOP853 reference with its own event location, from the same state
    _, _, _, xr, mode_r = _dip_through_the_stop()
    met_r = new_metrics()
    _reference_segment(xr, mode_r, met_r, 0.0, 5e-3, P, W, 5e-3, sched, p.rigid, [], [], [])
    assert met[METRIC.STOP_IMPULSE] == pytest.approx(met_r[METRIC.STOP_IMPULSE], rel=1e-6)
    assert met[METRIC.SLIP_TIME] == pytest.approx(met_r[METRIC.SLIP_TIME], rel=1e-6)
    assert np.array_equal(mode, mode_r)
    assert np.max(np.abs(x[9:11] - xr[9:11])) < 1e-9
    assert np.max(np.abs(x[19:21] - xr[19:21])) < 1e-7


# ----------------------------------------------------------------------------- event table
def _table_value(k, x, t, P, W, mode, rigid, sched, params):
    """Event function k from the table of deploy_env/physics/events.py, written out here."""
    from deploy_env.physics.constraints import TRANS_SLIP_POS, TRANS_STICK, transmission_torque

    q = x[STATE.Q9 : STATE.Q9 + 2]
    u = x[STATE.U + SPEED.U9 : STATE.U + SPEED.U9 + 2]
    gamma0 = math.radians(params.gamma0_deg)
    engaged = mode[2]
    if k < 2:  # LOCK
        return q[k] - gamma0 if mode[k] == FREE else -1.0
    if k < 4:  # STOP
        return -q[k - 2] - 1e-14 if mode[k - 2] == FREE else -1.0
    if k < 6:  # LEAVE_STOP
        i = k - 4
        return stop_release_acceleration(x, t, P, W, mode, rigid, i) if mode[i] == STOP else -1.0
    mean = 0.5 * (q[0] + q[1])
    if k == 6:  # RELEASE
        return mean - sched[0] if engaged != 0 and sched[0] < gamma0 else -1.0
    if k == 7:  # ENGAGE
        return mean - sched[1] if engaged == 0 and sched[1] < NO_ANGLE else -1.0
    if k == 8:  # SLIP
        cap = params.transmission_torque_capacity
        if engaged == TRANS_STICK and FREE in (mode[0], mode[1]) and cap < math.inf:
            return abs(transmission_torque(x, t, P, W, mode, rigid)) - cap
        return -1.0
    s = {TRANS_SLIP_POS: 1.0, TRANS_SLIP_NEG: -1.0}.get(engaged, 0.0)  # STICK
    return -s * (u[0] - u[1]) if s != 0.0 else -1.0


@pytest.mark.parametrize("capacity", [2.0, math.inf])
def test_all_events_is_the_event_table_bit_for_bit(capacity):
    """``all_events`` (the scalar path the integrator takes) and ``event_function`` give, for
    every event, hinge mode and transmission state, the value of the event table, to the bit."""
    from deploy_env.physics.cache import new_cache
    from deploy_env.physics.events import NE, all_events, event_function

    params = AircraftParams(transmission_torque_capacity=capacity)
    P = params.pack()
    W = wind_vector((0.0, 9.0, 0.0))
    rng = np.random.default_rng(4)
    x = initial_state(params, 30.0)
    g = np.empty(NE)
    for _ in range(40):
        x[STATE.Q9 : STATE.Q9 + 2] = rng.uniform(-0.05, 2.2, 2)
        x[STATE.U + SPEED.U9 : STATE.U + SPEED.U9 + 2] = rng.normal(0.0, 5.0, 2)
        sched = np.array([rng.choice([0.5, 1.5, 3.0]), rng.choice([0.8, NO_ANGLE])])
        for mode_b in (FREE, STOP, LOCK):
            for mode_c in (FREE, STOP, LOCK):
                for engaged in range(4):
                    mode = np.array([mode_b, mode_c, engaged], dtype=np.int64)
                    all_events(x, 0.1, P, W, mode, params.rigid, sched, g, new_cache())
                    for k in range(NE):
                        want = _table_value(k, x, 0.1, P, W, mode, params.rigid, sched, params)
                        one = event_function(k, x, 0.1, P, W, mode, params.rigid, sched)
                        # the same float64 (NaN too: a slipping rigid clutch has no torque)
                        same = np.array([g[k], one, want]).view(np.int64)
                        assert (same == same[2]).all(), (k, mode, g[k], one, want)


def test_turns_back_is_the_precondition_of_the_hidden_crossing():
    """The integrator locates a hidden hinge-angle crossing only where ``turns_back`` says the
    event's rate turns from > 0 to < 0 on a free hinge: everywhere else the location itself
    finds none (so skipping the call changes nothing)."""
    from deploy_env.physics.events import angle_event_wing, hidden_angle_crossing, turns_back
    from deploy_env.physics.rk4 import derivative, rk4_from_k1

    params = AircraftParams()
    P = params.pack()
    W = wind_vector((0.0, 9.0, 0.0))
    rng = np.random.default_rng(5)
    x0 = initial_state(params, 30.0)
    checked = 0
    for _ in range(60):
        x = x0.copy()
        x[STATE.Q9 : STATE.Q9 + 2] = rng.uniform(0.0, 2.2, 2)
        x[STATE.U + SPEED.U9 : STATE.U + SPEED.U9 + 2] = rng.normal(0.0, 3.0, 2)
        mode = np.array([rng.choice([FREE, LOCK]), FREE, 0], dtype=np.int64)
        sched = np.array([NO_ANGLE, NO_ANGLE])
        k1, xn, yk = np.empty(NX), np.empty(NX), np.empty(NX)
        derivative(x, 0.0, P, W, mode, params.rigid, k1)
        h = 5e-3
        work = rk4_from_k1(x, 0.0, h, P, W, mode, params.rigid, k1, xn)
        for k in range(4):
            i = angle_event_wing(k)
            u0, u1 = x[STATE.U + SPEED.U9 + i], xn[STATE.U + SPEED.U9 + i]
            rate0, rate1 = (u0, u1) if k < 2 else (-u0, -u1)  # of q_i - gamma0, -q_i - tol
            expected = mode[i] == FREE and rate0 > 0.0 and rate1 < 0.0
            assert turns_back(k, mode[i], u0, u1) == expected
            if expected:
                continue
            gamma0 = math.radians(params.gamma0_deg)
            g0 = x[STATE.Q9 + i] - gamma0 if k < 2 else -x[STATE.Q9 + i] - 1e-14
            if g0 >= 0.0:
                continue
            tk, _ = hidden_angle_crossing(
                k, x, xn, work, 0.0, h, g0, P, W, mode, params.rigid, sched, k1, yk
            )
            assert tk == -1.0
            checked += 1
    assert checked > 100
