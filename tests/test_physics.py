"""Physics of the deployment: invariants, impulses, constraints, symmetry, accuracy, geometry.

Tolerances and why (numbers measured on the model as committed, see the report of
``scripts/bench_physics.py`` for the full sweep):

* energy (aerodynamics and dampers off, gravity on): drift over 1 s relative to the largest
  kinetic energy of the run.  Rigid wings need only ``default_substep / 2`` (2.5 ms, measured
  drift 3e-12..7e-12; 5 ms gives 5e-11..1e-10).  Elastic wings (k = 500) are much stiffer than
  ``default_substep`` assumes (the coupled elastic mode reaches ~430 rad/s, not 155 rad/s): the
  2.26 ms default drifts 3e-4, 0.25 ms 2e-8, so the test uses 0.1 ms (measured ~2e-10).
* momentum (gravity and aerodynamics off): the rate dp/dt at random states by an 8th-order
  central difference along x' (worst measured 2.4e-11 relative to the fuselage's own momentum
  rate, bound 1e-10); a DOP853 reference integration through smooth motion (worst 1.2e-12) and a
  small-step RK4 one; and across impulsive events, to 1e-12 relative (measured ~1e-15).
* impulses and energy loss at a lock: to 1e-12 relative.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from deploy_env.physics import params as params_mod
from deploy_env.physics.constraints import FREE, LOCK, STOP, basis_matrix, impose
from deploy_env.physics.dynamics import (
    energy,
    mass_matrix_and_forces,
    momentum,
)
from deploy_env.physics.geometry import CONFIGURATIONS, hinge_axis, stowed_frame
from deploy_env.physics.integrator import (
    METRIC,
    advance,
    apply_event,
    default_substep,
    derivative_batch,
    elastic_omega_max,
    new_metrics,
    resolve_contacts,
    set_transmission,
    sweep_mass_matrices,
)
from deploy_env.physics.kinematics import dcm_from_quaternion, euler_321, wing_frames
from deploy_env.physics.params import PARAM, AircraftParams
from deploy_env.physics.rk4 import derivative, rk4_step
from deploy_env.physics.simulate import Schedule, initial_state, simulate
from deploy_env.physics.state import NU, NX, SPEED, STATE
from deploy_env.wind.field import wind_vector

RIGID = math.inf
# the note's rigid transmission (Eq. 3) where a test is about its impulses; the slip clutch of
# finite capacity has its own tests in tests/test_clutch.py
RIGID_TRANSMISSION = math.inf
K_ELASTIC = 500.0
ZERO_WIND = wind_vector()


# ----------------------------------------------------------------------------- helpers
def _kinetic(x, P):
    M, _ = mass_matrix_and_forces(x, 0.0, P, ZERO_WIND)
    u = x[STATE.U :]
    return 0.5 * float(u @ M @ u)


def _mass(x, P):
    return mass_matrix_and_forces(x, 0.0, P, ZERO_WIND)[0]


def _wandering_state(p: AircraftParams, engaged: bool, speed: float = 5.0) -> np.ndarray:
    """A state with fuselage rates and hinge rates, hinges mid-way, tumbling fuselage."""
    x = initial_state(p, speed)
    q = np.array([0.99, 0.05, -0.08, 0.1])
    x[3:7] = q / np.linalg.norm(q)
    x[9] = math.radians(50.0)
    x[10] = math.radians(50.0 if engaged else 65.0)
    x[STATE.U + SPEED.V + 1] = 1.0
    x[STATE.U + SPEED.V + 2] = -2.0
    x[STATE.U + SPEED.W : STATE.U + SPEED.U7] = [1.5, -0.7, 0.9]
    x[STATE.U + SPEED.U9] = 2.0
    x[STATE.U + SPEED.U9 + 1] = 2.0 if engaged else -1.5
    if not p.rigid:
        x[7], x[8] = 0.02, -0.01
        x[STATE.U + SPEED.U7], x[STATE.U + SPEED.U7 + 1] = 0.5, -0.3
    return x


def _centred_spring(p: AircraftParams) -> AircraftParams:
    """Deployment springs centred at 60 deg, so that the hinges swing without an event."""
    return p.replace(spring_preload=p.spring_rate * math.radians(60.0))


def _random_state(rng, p: AircraftParams, mode) -> np.ndarray:
    """A random state whose speeds are allowed in ``mode`` (projected with impose)."""
    x = np.zeros(NX)
    x[:3] = rng.normal(size=3) * 5.0
    q = rng.normal(size=4)
    x[3:7] = q / np.linalg.norm(q)
    x[9:11] = rng.uniform(0.1, 2.0, 2)
    for i in range(2):
        if mode[i] == LOCK:
            x[9 + i] = p.gamma0
        elif mode[i] == STOP:
            x[9 + i] = 0.0
    if mode[2] and mode[0] == FREE and mode[1] == FREE:
        x[10] = x[9] + rng.uniform(-0.3, 0.3)
    x[STATE.U : STATE.U + SPEED.W] = rng.normal(size=3) * 10.0
    x[STATE.U + SPEED.W : STATE.U + SPEED.U7] = rng.normal(size=3) * 3.0
    x[STATE.U + SPEED.U9 : STATE.U + NU] = rng.normal(size=2) * 10.0
    if not p.rigid:
        x[7:9] = rng.normal(size=2) * 0.05
        x[STATE.U + SPEED.U7 : STATE.U + SPEED.U9] = rng.normal(size=2) * 2.0
    impose(x, 0.0, p.pack(), ZERO_WIND, np.asarray(mode, np.int64), p.rigid, np.empty(NU))
    return x


def _rel(a, b):
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


# ----------------------------------------------------------------------------- (b) energy
ENERGY_DT = {RIGID: None, K_ELASTIC: 1e-4}  # None: default_substep / 2


@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
@pytest.mark.parametrize(
    "schedule",
    [Schedule(), Schedule(engaged_at_launch=True, release_time=0.5)],
    ids=["released", "engaged-then-released"],
)
@pytest.mark.parametrize("configuration", ["LD", "UD"])
def test_energy_conserved_without_aero_and_dampers(k, schedule, configuration):
    p = _centred_spring(
        AircraftParams(
            transmission_torque_capacity=RIGID_TRANSMISSION,
            configuration=configuration,
            wing_stiffness=k,
            wing_damping_ratio=0.0,
            aerodynamics=False,
        )
    )
    P = p.pack()
    dt = ENERGY_DT[k] or default_substep(p) / 2
    x0 = _wandering_state(p, schedule.engaged_at_launch)
    r = simulate(
        p, schedule, x0=x0, t_final=1.0, dt=dt, record_interval=1e-2, stop_when_locked=False
    )
    # smooth motion only: no lock or stop event within the second
    assert r.t_B is None and r.t_C is None
    assert 0.0 < r.q9.min() and r.q9.max() < p.gamma0
    assert 0.0 < r.q10.min() and r.q10.max() < p.gamma0
    assert r.engaged[0] == schedule.engaged_at_launch and not r.engaged[-1]
    E = np.array([energy(s, P) for s in r.states])
    scale = max(_kinetic(s, P) for s in r.states)
    drift = np.max(np.abs(E - E[0])) / scale
    assert drift < 1e-8, f"energy drift {drift:.2e} of the largest kinetic energy"
    # the motion is not trivial: energy moves between kinetic and potential forms
    kin = np.array([_kinetic(s, P) for s in r.states])
    assert np.ptp(kin) > 1e-2 * scale


def test_energy_decreases_with_dampers():
    """With the elastic dampers on, the total energy never increases (c u7^2 + c u8^2 >= 0)."""
    p = _centred_spring(AircraftParams(wing_stiffness=K_ELASTIC, aerodynamics=False))
    P = p.pack()
    r = simulate(
        p,
        Schedule(),
        x0=_wandering_state(p, False),
        t_final=0.5,
        dt=1e-4,
        record_interval=1e-2,
        stop_when_locked=False,
    )
    E = np.array([energy(s, P) for s in r.states])
    assert np.all(np.diff(E) < 1e-9 * np.abs(E).max())
    assert E[-1] < E[0] - 1e-6


# ----------------------------------------------------------------------------- (c) momentum
def _fuselage_momentum(x, P):
    C = np.empty((3, 3))
    dcm_from_quaternion(x, C)
    lin = C @ (P[PARAM.M_A] * x[STATE.U : STATE.U + SPEED.W])
    hA = np.asarray(P[PARAM.IA : PARAM.IA + 3]) * x[STATE.U + SPEED.W : STATE.U + SPEED.U7]
    return lin, C @ hA + np.cross(x[:3], lin)


_FD8 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])


def _rate_along(fun, x, xd, h):
    """d/ds fun(x + s xd) at s = 0 by the 8th-order central difference (two outputs)."""
    a = np.zeros(3)
    b = np.zeros(3)
    for j, c in enumerate(_FD8):
        if c:
            la, lb = fun(x + (j - 4) * h * xd)
            a += c * la / h
            b += c * lb / h
    return a, b


MODES = [(FREE, FREE, 0), (FREE, FREE, 1), (LOCK, FREE, 0), (FREE, STOP, 0), (LOCK, LOCK, 0)]


@pytest.mark.parametrize("configuration", ["LD", "UD"])
@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
def test_momentum_rate_is_zero_at_random_states(configuration, k):
    """d/dt (p, H) = (d(p, H)/dx) x' = 0 with gravity and aerodynamics off, in every mode."""
    p = AircraftParams(
        configuration=configuration, wing_stiffness=k, aerodynamics=False, gravity_on=False
    )
    P = p.pack()
    rng = np.random.default_rng(7)
    worst = 0.0
    for mode in MODES:
        for _ in range(3):
            x = _random_state(rng, p, mode)
            xd = np.empty(NX)
            derivative(x, 0.0, P, ZERO_WIND, np.array(mode, np.int64), p.rigid, xd)
            dl, da = _rate_along(lambda y: momentum(y, P), x, xd, 1e-3)
            fl, fa = _rate_along(lambda y: _fuselage_momentum(y, P), x, xd, 1e-3)
            # relative to the momentum the wings exchange with the fuselage, or, when that is
            # small (rigid and locked: one rigid body), to the rate at which the A components
            # of p and H turn with the fuselage (|p| |w_A|)
            lin, ang = momentum(x, P)
            w = np.linalg.norm(x[STATE.U + SPEED.W : STATE.U + SPEED.U7])
            s_lin = max(np.linalg.norm(fl), np.linalg.norm(lin) * w)
            s_ang = max(np.linalg.norm(fa), np.linalg.norm(ang) * w)
            err = max(np.linalg.norm(dl) / s_lin, np.linalg.norm(da) / s_ang)
            worst = max(worst, err)
    assert worst < 1e-10, worst


def _momentum_drift(r, P):
    lin = np.array([momentum(s, P)[0] for s in r.states])
    ang = np.array([momentum(s, P)[1] for s in r.states])
    dl = np.max(np.linalg.norm(lin - lin[0], axis=1)) / np.linalg.norm(lin[0])
    da = np.max(np.linalg.norm(ang - ang[0], axis=1)) / np.linalg.norm(ang[0])
    return dl, da


@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
@pytest.mark.parametrize("engaged", [False, True], ids=["released", "engaged"])
def test_momentum_conserved_smooth_motion(k, engaged):
    """Reference (DOP853) over 0.3 s and small-step RK4 over 1 s of smooth motion."""
    p = _centred_spring(AircraftParams(wing_stiffness=k, aerodynamics=False, gravity_on=False))
    P = p.pack()
    # 5 m/s: at 30 m/s, H about the N origin is ~1e3 times smaller than |r| |p| after 1 s and
    # the round-off of r (1e-16 |r| per step, 1e4 steps) alone gives ~1e-10 of |H|
    x0 = _wandering_state(p, engaged, speed=5.0)
    sched = Schedule(engaged_at_launch=engaged)
    ref = simulate(
        p,
        sched,
        x0=x0,
        t_final=0.3,
        record_interval=1e-2,
        method="reference",
        stop_when_locked=False,
    )
    assert max(_momentum_drift(ref, P)) < 1e-10
    dt = 2.5e-4 if p.rigid else 5e-5
    r = simulate(p, sched, x0=x0, t_final=1.0, dt=dt, record_interval=1e-2, stop_when_locked=False)
    assert r.t_B is None and r.t_C is None
    assert max(_momentum_drift(r, P)) < 1e-10


@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
@pytest.mark.parametrize("gamma", [0.0, 60.0])
def test_momentum_conserved_through_deployment_with_locks(k, gamma):
    """A whole deployment (both locks, plus the release) with gravity and aerodynamics off."""
    p = AircraftParams(wing_stiffness=k, aerodynamics=False, gravity_on=False)
    P = p.pack()
    x0 = initial_state(p, 30.0)
    x0[STATE.U + SPEED.W : STATE.U + SPEED.U7] = [
        2.0,
        -1.0,
        0.5,
    ]  # tumbling, so the two wings lock at different times
    r = simulate(
        p,
        Schedule.fixed_gamma(gamma),
        x0=x0,
        t_final=0.5,
        record_interval=1e-2,
        method="reference",
        stop_when_locked=False,
    )
    assert r.success and r.t_B != r.t_C
    assert max(_momentum_drift(r, P)) < 1e-10


# wings seated by each impact of _event_cases (bit 1: B, bit 2: C): those that hit a stop
SEATED_WINGS = {
    "lock": 1,
    "lock-C": 2,
    "coupled-lock": 3,
    "coupled-offset-lock": 1,  # C is clamped through the transmission, not seated
    "engagement": 0,
    "fold-back-stop": 1,
}


def _event_cases(p: AircraftParams, rng):
    """(name, state, mode, action, impact mode) for every impulsive event of the engine."""
    g0 = p.gamma0
    cases = []
    x = _random_state(rng, p, (FREE, FREE, 0))
    x[9] = g0
    x[10] = 1.0
    x[STATE.U + SPEED.U9] = abs(x[STATE.U + SPEED.U9]) + 1.0
    cases.append(("lock", x, (FREE, FREE, 0), ("event", 0), (LOCK, FREE, 0)))
    x = _random_state(rng, p, (FREE, FREE, 0))
    x[9] = 1.2
    x[10] = g0
    x[STATE.U + SPEED.U9 + 1] = abs(x[STATE.U + SPEED.U9 + 1]) + 1.0
    cases.append(("lock-C", x, (FREE, FREE, 0), ("event", 1), (FREE, LOCK, 0)))
    x = _random_state(rng, p, (FREE, FREE, 1))
    x[9] = x[10] = g0
    x[STATE.U + SPEED.U9] = x[STATE.U + SPEED.U9 + 1] = abs(x[STATE.U + SPEED.U9]) + 1.0
    cases.append(("coupled-lock", x, (FREE, FREE, 1), ("event", 0), (LOCK, LOCK, 1)))
    x = _random_state(rng, p, (FREE, FREE, 1))
    x[9] = g0
    x[10] = g0 - 0.3
    x[STATE.U + SPEED.U9] = x[STATE.U + SPEED.U9 + 1] = abs(x[STATE.U + SPEED.U9]) + 1.0
    cases.append(("coupled-offset-lock", x, (FREE, FREE, 1), ("event", 0), (LOCK, FREE, 1)))
    x = _random_state(rng, p, (FREE, FREE, 0))
    x[STATE.U + SPEED.U9] += 3.0  # u9 != u10
    cases.append(("engagement", x, (FREE, FREE, 0), ("engage", None), (FREE, FREE, 1)))
    x = _random_state(rng, p, (FREE, FREE, 0))
    x[9] = 0.0
    x[STATE.U + SPEED.U9] = -abs(x[STATE.U + SPEED.U9]) - 1.0
    # the spring pulls outward: after the plastic impact the wing leaves the stop at once
    cases.append(("fold-back-stop", x, (FREE, FREE, 0), ("event", 2), (STOP, FREE, 0)))
    return cases


def _apply(p, x, mode, action):
    P = p.pack()
    mode = np.array(mode, np.int64)
    met = new_metrics()
    kind, k = action
    if kind == "event":
        apply_event(k, x, 0.1, P, ZERO_WIND, mode, p.rigid, met)
    else:
        set_transmission(x, 0.1, P, ZERO_WIND, mode, met, True)
    return mode, met


@pytest.mark.parametrize("configuration", ["LD", "UD"])
@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
def test_momentum_exact_across_impulsive_events(configuration, k):
    p = AircraftParams(
        transmission_torque_capacity=RIGID_TRANSMISSION,
        configuration=configuration,
        wing_stiffness=k,
    )
    P = p.pack()
    rng = np.random.default_rng(11)
    for name, x, mode, action, impact_mode in _event_cases(p, rng):
        lin0, ang0 = momentum(x, P)
        xm = x.copy()
        _apply(p, x, mode, action)
        assert not np.array_equal(x[STATE.U :], xm[STATE.U :]), (
            name
        )  # the event did change the speeds
        assert np.array_equal(x[: STATE.U], xm[: STATE.U]), name  # positions do not jump
        if name == "fold-back-stop":
            assert x[STATE.U + SPEED.U9] == 0.0
        lin1, ang1 = momentum(x, P)
        assert _rel(lin1, lin0) < 1e-12, (name, _rel(lin1, lin0))
        assert _rel(ang1, ang0) < 1e-12, (name, _rel(ang1, ang0))
        # and the generalized impulse has no component along the motions allowed during the
        # impact (a stop seats the elastic wing: its elastic speed is held too, MODEL.md)
        arrest = SEATED_WINGS[name] if p.wing_seating else 0
        C = basis_matrix(impact_mode, p.rigid, arrest)
        M = _mass(x, P)
        J = M @ (x[STATE.U :] - xm[STATE.U :])
        assert np.max(np.abs(C.T @ J)) < 1e-12 * np.max(np.abs(M @ xm[STATE.U :])), name


# ----------------------------------------------------------------------------- (d) impulses
def _p9(x, P, i=0):
    """Generalized momentum of hinge i (note Eq. 14: p9 = sum_s m_9s u_s)."""
    return float(_mass(x, P)[SPEED.U9 + i] @ x[STATE.U :])


@pytest.mark.parametrize("configuration", ["LD", "UD"])
@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
def test_lock_impulse_is_jump_of_hinge_momentum(configuration, k):
    p = AircraftParams(
        transmission_torque_capacity=RIGID_TRANSMISSION,
        configuration=configuration,
        wing_stiffness=k,
    )
    P = p.pack()
    rng = np.random.default_rng(5)
    for name, x, mode, action, _ in _event_cases(p, rng):
        if "lock" not in name:
            continue
        xm = x.copy()
        new_mode, met = _apply(p, x, mode, action)
        dp9 = _p9(x, P, 0) - _p9(xm, P, 0)
        dp10 = _p9(x, P, 1) - _p9(xm, P, 1)
        if name == "lock":
            assert list(new_mode[:2]) == [LOCK, FREE]
            assert abs(met[METRIC.I_B] - dp9) <= 1e-12 * abs(dp9)
        elif name == "lock-C":
            assert list(new_mode[:2]) == [FREE, LOCK]
            assert abs(met[METRIC.I_C] - dp10) <= 1e-12 * abs(dp10)
        elif name == "coupled-lock":
            assert list(new_mode[:2]) == [LOCK, LOCK]
            assert abs(met[METRIC.I_B] - dp9) <= 1e-12 * abs(dp9)
            assert abs(met[METRIC.I_C] - dp10) <= 1e-12 * abs(dp10)
            assert met[METRIC.TRANS_IMPULSE] == 0.0
        else:  # coupled-offset-lock: B locks, the transmission clamps C (u10 = u9 = 0)
            assert list(new_mode[:2]) == [LOCK, FREE]
            assert x[STATE.U + SPEED.U9] == 0.0 and x[STATE.U + SPEED.U9 + 1] == 0.0
            # the engine splits J9 into the lock impulse and the transmission's share J10
            assert abs(met[METRIC.I_B] - (dp9 + dp10)) <= 1e-12 * abs(dp9)
            assert abs(met[METRIC.TRANS_IMPULSE] - abs(dp10)) <= 1e-12 * abs(dp10)
        # the kinetic energy lost is 1/2 du^T M du (M-orthogonal projection)
        M = _mass(x, P)
        du = x[STATE.U :] - xm[STATE.U :]
        loss = 0.5 * float(du @ M @ du)
        ke0, ke1 = _kinetic(xm, P), _kinetic(x, P)
        assert loss > 0.0
        assert abs((ke0 - ke1) - loss) <= 1e-12 * ke0, name
        assert abs(float(du @ M @ x[STATE.U :])) <= 1e-12 * math.sqrt(2 * loss * 2 * ke1), name


def _engine_pre_lock(p, schedule, wind, dt):
    """The engine's own state just before its first lock: RK4 grid from launch, then the
    partial step to the root of q_i = gamma0 (what advance() locates), and the wing index."""
    P = p.pack()
    W = wind_vector(mean=wind)
    first = simulate(p, schedule, wind=wind, dt=dt, record_interval=dt)
    t_lock = min(t for t in (first.t_B, first.t_C) if t is not None)
    wing = 0 if first.t_B == t_lock else 1
    n = int(math.floor(t_lock / dt - 1e-9))
    x = initial_state(p, 30.0)
    mode = np.array([FREE, FREE, int(schedule.engaged_at_launch)], np.int64)
    met = new_metrics()
    resolve_contacts(x, 0.0, P, W, mode, p.rigid, met)  # as simulate() does at launch
    t = 0.0
    for _ in range(n):
        t = advance(x, mode, met, t, t + dt, P, W, dt, schedule.sched_vector())
    y = np.empty(NX)

    def g(h):
        rk4_step(x, t, h, P, W, mode, p.rigid, y)
        return y[9 + wing] - p.gamma0

    h = brentq(g, 1e-12, t_lock - t + dt, xtol=1e-15, rtol=1e-15)
    rk4_step(x, t, h, P, W, mode, p.rigid, y)
    return y, t + h, mode, met, wing, first


@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
@pytest.mark.parametrize("gamma", [0.0, 120.0])
def test_lock_impulse_of_a_deployment(k, gamma):
    """I_B of an actual deployment is the jump of p9 across the engine's lock (Eq. 14)."""
    p = AircraftParams(wing_stiffness=k)
    P = p.pack()
    sched = Schedule.fixed_gamma(gamma)
    dt = default_substep(p)
    x, t, mode, met, wing, first = _engine_pre_lock(p, sched, (0.0, 10.0, 0.0), dt)
    assert abs(x[9 + wing] - p.gamma0) < 1e-14
    xm = x.copy()
    W = wind_vector(mean=(0.0, 10.0, 0.0))
    apply_event(wing, x, t, P, W, mode, p.rigid, met)
    jumps = [_p9(x, P, i) - _p9(xm, P, i) for i in range(2)]
    reported = [met[METRIC.I_B], met[METRIC.I_C]]
    if gamma == 120.0:  # coupled at the lock: both wings lock in one event
        assert list(mode[:2]) == [LOCK, LOCK]
        for i in range(2):
            assert abs(reported[i] - jumps[i]) <= 1e-12 * abs(jumps[i])
    else:
        assert mode[wing] == LOCK and mode[1 - wing] == FREE
        assert abs(reported[wing] - jumps[wing]) <= 1e-12 * abs(jumps[wing])
    # and it is the impulse simulate() reports (same grid, event located to 1e-12 s)
    sim = [first.I_B, first.I_C]
    assert abs(sim[wing] - reported[wing]) <= 1e-8 * abs(reported[wing])
    M = _mass(x, P)
    du = x[STATE.U :] - xm[STATE.U :]
    loss = 0.5 * float(du @ M @ du)
    assert abs((_kinetic(xm, P) - _kinetic(x, P)) - loss) <= 1e-12 * _kinetic(xm, P)


# ----------------------------------------------------------------------------- (e) constraint
@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
@pytest.mark.parametrize(
    "schedule",
    [
        Schedule.fixed_gamma(70.0),
        Schedule.fixed_gamma(120.0),
        Schedule(engage_time=0.08),
        Schedule(engage_time=0.05, release_time=0.15),
    ],
    ids=["gamma70", "gamma120", "engage-mid-flight", "engage-then-release"],
)
def test_transmission_constraint_held(k, schedule):
    p = AircraftParams(transmission_torque_capacity=RIGID_TRANSMISSION, wing_stiffness=k)
    r = simulate(p, schedule, wind=(0.0, 10.0, 0.0), record_interval=1e-3)
    eng = r.engaged
    assert eng.any()
    u9, u10 = r.states[eng, STATE.U + SPEED.U9], r.states[eng, STATE.U + SPEED.U9 + 1]
    assert np.max(np.abs(u9 - u10)) < 1e-12
    # q10 - q9 constant over each engaged stretch (it may be an offset after mid-flight engagement)
    idx = np.flatnonzero(eng)
    breaks = np.flatnonzero(np.diff(idx) > 1)
    for seg in np.split(idx, breaks + 1):
        off = r.q10[seg] - r.q9[seg]
        assert np.ptp(off) < 1e-12
    if schedule.engage_time is not None:
        first = idx[0]
        assert abs(r.q10[first] - r.q9[first]) > 1e-3  # a real offset at engagement
        assert r.transmission_impulse > 0.0


# ----------------------------------------------------------------------------- (f) symmetry
@pytest.mark.parametrize("configuration", ["LD", "UD"])
@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
@pytest.mark.parametrize("gamma", [0.0, 45.0, 120.0])
@pytest.mark.parametrize("headwind", [0.0, -8.0, 8.0])
def test_no_sidewind_symmetric(configuration, k, gamma, headwind):
    p = AircraftParams(configuration=configuration, wing_stiffness=k)
    r = simulate(p, Schedule.fixed_gamma(gamma), wind=(headwind, 0.0, 0.0), t_final=0.5)
    assert r.success
    assert np.max(np.abs(r.q9 - r.q10)) < 1e-9
    assert np.max(np.abs(r.states[:, 7] - r.states[:, 8])) < 1e-9
    assert r.t_B == pytest.approx(r.t_C, abs=1e-9)
    assert abs(r.I_B - r.I_C) <= 1e-9 * abs(r.I_B)
    assert r.peak_roll_deg < 1e-9


def _mirror(x):
    """The mirror image of a state in the n1-n3 (a1-a3) plane; B and C exchanged."""
    y = x.copy()
    y[1] = -x[1]
    y[4] = -x[4]  # quaternion (w, x, y, z) -> (w, -x, y, -z)
    y[6] = -x[6]
    y[7], y[8] = x[8], x[7]
    y[9], y[10] = x[10], x[9]
    y[STATE.U + SPEED.V + 1] = -x[STATE.U + SPEED.V + 1]
    y[STATE.U + SPEED.W] = -x[STATE.U + SPEED.W]
    y[STATE.U + SPEED.W + 2] = -x[STATE.U + SPEED.W + 2]
    y[STATE.U + SPEED.U7], y[STATE.U + SPEED.U7 + 1] = (
        x[STATE.U + SPEED.U7 + 1],
        x[STATE.U + SPEED.U7],
    )
    y[STATE.U + SPEED.U9], y[STATE.U + SPEED.U9 + 1] = (
        x[STATE.U + SPEED.U9 + 1],
        x[STATE.U + SPEED.U9],
    )
    return y


@pytest.mark.parametrize("configuration", ["LD", "UD"])
@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
@pytest.mark.parametrize("gamma", [0.0, 45.0])
def test_mirrored_sidewind_gives_mirrored_trajectory(configuration, k, gamma):
    p = AircraftParams(configuration=configuration, wing_stiffness=k)
    a = simulate(p, Schedule.fixed_gamma(gamma), wind=(-3.0, 10.0, 1.0))
    b = simulate(p, Schedule.fixed_gamma(gamma), wind=(-3.0, -10.0, 1.0))
    assert a.success and b.success
    assert np.array_equal(a.time, b.time)
    assert abs(a.q9 - a.q10).max() > 1e-2  # the sidewind does break the symmetry
    mirrored = np.array([_mirror(s) for s in b.states])
    scale = np.maximum(1.0, np.abs(a.states).max(axis=0))
    assert np.max(np.abs(a.states - mirrored) / scale) < 1e-9
    ea = np.array([euler_321(s) for s in a.states])
    eb = np.array([euler_321(s) for s in b.states])
    assert np.max(np.abs(ea[:, 0] + eb[:, 0])) < 1e-9  # roll
    assert np.max(np.abs(ea[:, 1] - eb[:, 1])) < 1e-9  # pitch
    assert np.max(np.abs(ea[:, 2] + eb[:, 2])) < 1e-9  # yaw
    assert a.t_B == pytest.approx(b.t_C, abs=1e-9) and a.t_C == pytest.approx(b.t_B, abs=1e-9)
    assert a.I_B == pytest.approx(b.I_C, rel=1e-9) and a.I_C == pytest.approx(b.I_B, rel=1e-9)
    assert a.peak_roll_deg == pytest.approx(b.peak_roll_deg, abs=1e-9)


# ----------------------------------------------------------------------------- (g) accuracy
# a representative subset; scripts/bench_physics.py runs the full sweep
ACCURACY_CASES = [
    ("LD", RIGID, 0.0, (0.0, 10.0, 0.0)),
    ("LD", RIGID, 70.0, (0.0, 15.0, 0.0)),
    ("UD", RIGID, 45.0, (-10.0, 5.0, 0.0)),
    ("UD", RIGID, 120.0, (8.0, 0.0, 0.0)),
    ("LD", K_ELASTIC, 45.0, (0.0, 10.0, 0.0)),
    ("UD", K_ELASTIC, 120.0, (-5.0, 15.0, 0.0)),
]


@pytest.mark.parametrize(
    "configuration, k, gamma, wind",
    ACCURACY_CASES + [("UD", K_ELASTIC, 45.0, (0.0, 15.0, 0.0))],  # once 0.73 % off
)
def test_rk4_default_substep_matches_reference(configuration, k, gamma, wind):
    """RK4 at default_substep, stepped per 5 ms control interval as the environment does."""
    p = AircraftParams(configuration=configuration, wing_stiffness=k)
    sched = Schedule.fixed_gamma(gamma)
    a = simulate(p, sched, wind=wind, record_interval=5e-3)
    b = simulate(p, sched, wind=wind, record_interval=5e-3, method="reference")
    assert a.success and b.success
    assert abs(a.t_B - b.t_B) < 1e-4 and abs(a.t_C - b.t_C) < 1e-4
    assert abs(a.I_B - b.I_B) <= 5e-3 * abs(b.I_B)
    assert abs(a.I_C - b.I_C) <= 5e-3 * abs(b.I_C)
    assert abs(a.peak_roll_deg - b.peak_roll_deg) < 0.1


@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
def test_rk4_converges_at_order_four(k):
    """q9 at t = 0.1 s (sidewind, aerodynamics on, no event) against RK4 at T/4096."""
    p = AircraftParams(wing_stiffness=k)
    T = 0.1

    def q9(dt):
        r = simulate(p, Schedule(), wind=(0.0, 10.0, 0.0), t_final=T, dt=dt, record_interval=T)
        assert r.t_B is None and r.t_C is None and r.q10.min() >= 0.0
        return r.states[-1, 9]

    fine = q9(T / 4096)
    # elastic: the tube-exit release excites the flapwise mode (omega 430 rad/s), whose
    # asymptotic range starts near omega dt = 0.5
    ns = (20, 40, 80, 160) if p.rigid else (80, 160, 320, 640)
    dts = np.array([T / n for n in ns])
    errs = np.array([abs(q9(dt) - fine) for dt in dts])
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert 3.7 < slope < 4.4, (slope, errs)


@pytest.mark.parametrize("configuration", ["LD", "UD"])
@pytest.mark.parametrize("k", [100.0, K_ELASTIC, 1e5])
def test_elastic_frequency_is_the_generalized_eigenvalue(configuration, k):
    """default_substep's omega_max (the engine's Cholesky solve for the 2 x 2 elastic block of
    M^-1, no LAPACK) against LAPACK's eigenvalues of M^-1 K over the
    same 13 hinge angles (hinges free and locked), and against 0.6 / default_substep."""
    p = AircraftParams(configuration=configuration, wing_stiffness=k)
    lapack, n = 0.0, 0
    for M in sweep_mass_matrices(p):
        K = np.zeros_like(M)
        K[SPEED.U7, SPEED.U7] = K[SPEED.U7 + 1, SPEED.U7 + 1] = k
        lam = np.linalg.eigvals(np.linalg.solve(M, K)).real
        lapack = max(lapack, math.sqrt(lam.max()))
        n += 1
    assert n == 26
    omega = elastic_omega_max(p)
    assert omega == pytest.approx(lapack, rel=1e-12)
    assert default_substep(p) == min(5e-3, 0.6 / omega)


# ----------------------------------------------------------------------------- geometry
@pytest.mark.parametrize("configuration", ["LD", "UD"])
def test_stowed_and_deployed_geometry(configuration):
    p = AircraftParams(configuration=configuration, wing_stiffness=K_ELASTIC)
    P = p.pack()
    lam, hp, CBp, CB, eta = (
        np.empty(3),
        np.empty(3),
        np.empty((3, 3)),
        np.empty((3, 3)),
        np.empty(3),
    )

    def frames(q, qe=0.0):
        out = []
        x = initial_state(p, 0.0)
        x[9] = x[10] = q
        x[7] = x[8] = qe
        for wing in range(2):
            wing_frames(P, x, wing, lam, hp, CBp, CB, eta)
            out.append((lam.copy(), hp.copy(), CB.copy(), eta.copy()))
        return out

    a1, a2, a3 = np.eye(3)
    (lb, pb, Bs, _), (lc, pc, Cs, _) = frames(0.0)
    # stowed: tip forward, plane tangent to the fuselage side
    for S in (Bs, Cs):
        assert np.allclose(S[:, 0], a1, atol=1e-15)
        assert np.allclose(np.abs(S[:, 2]), a2, atol=1e-15)
        assert abs(np.linalg.det(S) - 1.0) < 1e-15
    np.testing.assert_allclose(lb, hinge_axis(configuration), atol=1e-15)
    np.testing.assert_allclose(lc, -np.diag([1.0, -1.0, 1.0]) @ lb, atol=1e-15)
    assert pb[1] > 0 and pc[1] == -pb[1] and pc[0] == pb[0] and pc[2] == pb[2]
    np.testing.assert_allclose(Bs, stowed_frame(configuration), atol=1e-15)
    # deployed (q = gamma0): B along +a2 with b2 = +a1, C along -a2 with c2 = +a1
    (_, _, Bd, eb), (_, _, Cd, ec) = frames(p.gamma0)
    np.testing.assert_allclose(Bd[:, 0], a2, atol=1e-12)
    np.testing.assert_allclose(Bd[:, 1], a1, atol=1e-12)
    np.testing.assert_allclose(Cd[:, 0], -a2, atol=1e-12)
    np.testing.assert_allclose(Cd[:, 1], a1, atol=1e-12)
    for R in (Bd, Cd):
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
        assert abs(np.linalg.det(R) - 1.0) < 1e-14
    # the elastic axis is the root chord (+-b2) and is never parallel to the hinge axis
    assert abs(abs(eb @ Bd[:, 1]) - 1.0) < 1e-14 and abs(abs(ec @ Cd[:, 1]) - 1.0) < 1e-14
    assert abs(eb @ lb) < 0.9
    # LD: the tip path dips below the root plane (+a3 is down), UD: it rises, 19.47 deg at 60
    (_, _, B60, _), (_, _, C60, _) = frames(math.radians(60.0))
    elev = math.degrees(math.asin(B60[2, 0]))
    assert elev == pytest.approx(19.4712 if configuration == "LD" else -19.4712, abs=1e-3)
    assert C60[2, 0] == pytest.approx(B60[2, 0], abs=1e-15)
    assert C60[1, 0] == pytest.approx(-B60[1, 0], abs=1e-15)
    # positive q7 and q8 both bend the deployed tips upward (-a3): a symmetric motion
    (_, _, Bq, _), (_, _, Cq, _) = frames(p.gamma0, 0.1)
    assert Bq[2, 0] == pytest.approx(-math.sin(0.1), abs=1e-12)
    assert Cq[2, 0] == pytest.approx(-math.sin(0.1), abs=1e-12)
    assert set(CONFIGURATIONS) == {"LD", "UD"}


# ----------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "changes, pattern",
    [
        ({"fuselage_mass": -1.0}, r"fuselage_mass must be .*\(0\.001, 1000\]"),
        ({"wing_mass": -0.25}, r"wing_mass must be .*\(0\.0001, 100\]"),
        ({"wing_mass": 0.0}, r"wing_mass must be .*\(0\.0001, 100\]"),
        ({"fuselage_inertia": (0.01, 0.37, -0.37)}, r"fuselage_inertia must be positive definite"),
        ({"fuselage_inertia": (0.01, 0.01, 0.37)}, r"fuselage_inertia .*triangle"),
        ({"gamma0_deg": 0.0}, r"gamma0_deg must be .*\(0, 180\)"),
        ({"gamma0_deg": 180.0}, r"gamma0_deg must be .*\(0, 180\)"),
        ({"gamma0_deg": -30.0}, r"gamma0_deg must be .*\(0, 180\)"),
        (
            {"gamma0_deg": math.nan},
            r"gamma0_deg must be a finite number in \(0, 180\) deg, got nan",
        ),
        (
            {"air_density": math.nan},
            r"air_density must be a finite number in \[0, 2\] kg/m\^3, got nan",
        ),
        ({"fuselage_mass": math.inf}, r"fuselage_mass must be a finite number .* kg, got inf"),
        (
            {"fuselage_inertia": (0.01, math.nan, 0.37)},
            r"fuselage_inertia must be a sequence of 3 finite numbers",
        ),
        (
            {"hinge_point": (-0.2, math.inf, 0.0)},
            r"hinge_point must be a sequence of 3 finite numbers in \[-10, 10\] m",
        ),
        ({"wing_stiffness": math.nan}, r"wing_stiffness .*must be .*\[1, 1e7\] N m/rad"),
        ({"wing_stiffness": -5.0}, r"wing_stiffness .*must be .*\[1, 1e7\] N m/rad"),
        ({"configuration": "XD"}, r"configuration must be one of \['LD', 'UD'\], got 'XD'"),
        ({"n_strips": 0}, r"n_strips must be an integer in \[1, 64\]"),
        ({"n_strips": 8.0}, r"n_strips must be an integer in \[1, 64\], got 8.0"),
        ({"wing_mass": True}, r"wing_mass must be a finite number .* kg, got True"),
        (
            {"spring_preload": "1"},
            r"spring_preload must be a finite number in \[0, 100\] N m, got '1'",
        ),
        ({"aerodynamics": 1}, r"aerodynamics must be True or False, got 1"),
        ({"body_flow_field": "yes"}, r"body_flow_field must be True or False, got 'yes'"),
        ({"launch_elevation_deg": 95.0}, r"launch_elevation_deg must be .*\[-90, 90\] deg"),
        ({"crossflow_wake_length": "1.5"}, r"crossflow_wake_length must be a finite number"),
        ({"hinge_point": (-0.2, -0.05, 0.0)}, r"hinge_point\[1\] .*must be .*\(0, 10\] m"),
        ({"fuselage_damping": (1.0, "1", 1.0)}, r"fuselage_damping must be a sequence of 3"),
    ],
)
def test_parameter_validation(changes, pattern):
    with pytest.raises(ValueError, match=pattern):
        AircraftParams(**changes)
    with pytest.raises(ValueError, match=pattern):
        AircraftParams().replace(**changes)


def test_parameter_unknown_field_and_defaults():
    with pytest.raises(TypeError, match="unknown AircraftParams field"):
        AircraftParams().replace(wingspan=1.0)
    p = AircraftParams()
    assert p.rigid and p.total_mass == pytest.approx(5.9)
    P = p.pack()
    assert P.shape == (params_mod.NP,) and np.all(np.isfinite(P))


# ----------------------------------------------------------------------------- batch = single
def test_batched_derivative_equals_single_bit_for_bit():
    rng = np.random.default_rng(3)
    ps = [
        AircraftParams(),
        AircraftParams(configuration="UD", wing_stiffness=K_ELASTIC),
        AircraftParams(wing_stiffness=2000.0, aerodynamics=False),
    ]
    X, T, Ps, Ws, modes = [], [], [], [], []
    for i in range(48):
        p = ps[i % 3]
        mode = MODES[i % len(MODES)]
        x = _random_state(rng, p, mode)
        X.append(x)
        T.append(rng.uniform(0, 1.5))
        Ps.append(p.pack())
        Ws.append(wind_vector(mean=rng.normal(size=3) * 8.0))
        modes.append(mode)
    XD = derivative_batch(np.array(X), np.array(T), np.array(Ps), np.array(Ws), np.array(modes))
    for i in range(len(X)):
        xd = np.empty(NX)
        derivative(X[i], T[i], Ps[i], Ws[i], np.array(modes[i], np.int64), Ps[i][31] > 0.5, xd)
        assert np.array_equal(xd, XD[i]), i
        assert np.all(np.isfinite(xd))


@pytest.mark.parametrize("configuration", ["LD", "UD"])
@pytest.mark.parametrize("k", [100.0, K_ELASTIC, 1e5])
def test_tube_exit_state_is_the_stowed_statics(configuration, k):
    """At launch the elastic joint carries the deployment-spring preload that the tube wall
    reacted (simulate.tube_exit_deflection): the wall's generalized force -f (f = spring forces
    at rest, aerodynamics and gravity off) is a moment about the wing's span line, so
    f_7 / f_9 = (eta . b2) / (lambda . b2); the span line has not moved normal to the wall; the
    fitting is off its fold-back stop; and C is B's mirror image."""
    p = AircraftParams(configuration=configuration, wing_stiffness=k)
    x = initial_state(p, 0.0)
    assert x[9] > 0.0 and x[9] == x[10] and x[7] == x[8] and x[7] != 0.0
    P = p.replace(aerodynamics=False, gravity_on=False).pack()
    _, f = mass_matrix_and_forces(x, 0.0, P, ZERO_WIND)
    lam = hinge_axis(configuration)
    b2 = stowed_frame(configuration)[:, 1]
    eta = -b2  # MODEL.md: e_B = (0, -1, 0) in B'
    assert f[6] / f[8] == pytest.approx((eta @ b2) / (lam @ b2), rel=1e-12)
    assert abs((x[9] * lam + x[7] * eta) @ b2) < 1e-15
    assert f[8] == pytest.approx(p.spring_preload - p.spring_rate * x[9], rel=1e-12)
    mode = np.array([FREE, FREE, 0], np.int64)
    resolve_contacts(x, 0.0, P, ZERO_WIND, mode, False, new_metrics())
    assert list(mode) == [FREE, FREE, 0]
    rigid = initial_state(p.replace(wing_stiffness=RIGID), 0.0)
    off = initial_state(p.replace(tube_preload=False), 0.0)
    assert not rigid[7:11].any() and not off[7:11].any()
