"""The transmission of finite torque: a slip clutch in the transmission of note Eq. 3.

docs/MODEL.md, "Transmission of finite torque".  Sticking, the clutch imposes u10 = u9 and
carries the constraint torque T (the Lagrange multiplier); once abs(T) reaches the capacity T_s
it slips with the kinetic torque T_k = ratio T_s, equal and opposite on the two hinges against
u9 - u10, and sticks again when the rates meet (if abs(T) < T_s then).  Every switch is an event
located inside the step.  It passes no impulse: impacts and engagement leave the other wing's
rate alone.  Infinite capacity is the rigid transmission, bit for bit.

Tolerances (measured values in brackets): friction work (0.01-0.05 J) against the energy lost,
aerodynamics, gravity and dampers off, to 1e-8 J (rigid 1e-13 J, k = 500 at dt = 5e-5 s
7e-10 J); momentum to 1e-10 as tests/test_physics.py; switch times RK4 (dt = 0.25 ms)
against DOP853 to 1e-9 s (~1e-11 s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scripts_module import load_script

from deploy_env.physics.constraints import (
    FREE,
    LOCK,
    STOP,
    TRANS_SLIP_NEG,
    TRANS_SLIP_POS,
    TRANS_STICK,
    accelerations,
    stop_release_acceleration,
    transmission_torque,
)
from deploy_env.physics.dynamics import energy, mass_matrix_and_forces, momentum
from deploy_env.physics.events import EV_LEAVE_STOP, EV_LOCK, EV_STOP
from deploy_env.physics.integrator import (
    METRIC,
    apply_event,
    new_metrics,
    resolve_contacts,
    set_transmission,
)
from deploy_env.physics.params import AircraftParams
from deploy_env.physics.simulate import Schedule, initial_state, simulate
from deploy_env.physics.state import NU, NX, SPEED, STATE
from deploy_env.wind.field import wind_vector

fixture = load_script("make_transmission_fixture")

RIGID = math.inf
K_ELASTIC = 500.0
ZERO_WIND = wind_vector()
U0 = STATE.U
I9, I10 = STATE.U + SPEED.U9, STATE.U + SPEED.U9 + 1


def _no_loads(cap: float, k: float = RIGID) -> AircraftParams:
    """Aerodynamics, gravity and dampers off; springs centred at 60 deg (test_physics)."""
    p = AircraftParams(
        wing_stiffness=k,
        transmission_torque_capacity=cap,
        wing_damping_ratio=0.0,
        aerodynamics=False,
        gravity_on=False,
    )
    return p.replace(spring_preload=p.spring_rate * math.radians(60.0))


def _uncoupled_wandering(p: AircraftParams) -> np.ndarray:
    """Hinges at 50 and 65 deg turning at +2 and -1.5 rad/s, fuselage tumbling, 5 m/s."""
    x = np.zeros(NX)
    q = np.array([0.99, 0.05, -0.08, 0.1])
    x[3:7] = q / np.linalg.norm(q)
    x[STATE.Q9], x[STATE.Q9 + 1] = math.radians(50.0), math.radians(65.0)
    x[U0 : U0 + 6] = [5.0, 1.0, -2.0, 1.5, -0.7, 0.9]
    x[I9], x[I10] = 2.0, -1.5
    if not p.rigid:
        x[STATE.Q7], x[STATE.Q7 + 1] = 0.02, -0.01
        x[U0 + SPEED.U7], x[U0 + SPEED.U7 + 1] = 0.5, -0.3
    return x


# ----------------------------------------------------------------------------- infinite capacity
def test_infinite_capacity_is_the_rigid_transmission():
    """math.inf reproduces the trajectories recorded before the clutch existed (the fixture,
    scripts/make_transmission_fixture.py, commit b0f80f7): impulsive engagement, clamping
    locks and stops (elastic wings with wing_seating and tube_preload off: those switches give
    back the locks and the launch of b0f80f7).  The recorded times are equal to the last bit;
    states and metrics to 1e-9 (SI units): the event location's end game changed since, and its
    located times are another point of the same final bracket (TIME_TOL = 1e-12 s), which moves
    the states by at most 4.2e-10 and the metrics by 5.7e-12 (measured)."""
    ref = np.load(fixture.OUT)
    for name, (time, states, metrics) in fixture.run_cases().items():
        assert np.array_equal(time, ref[f"{name}/time"]), name
        np.testing.assert_allclose(states, ref[f"{name}/states"], rtol=0, atol=1e-9, err_msg=name)
        np.testing.assert_allclose(metrics, ref[f"{name}/metrics"], rtol=0, atol=1e-9, err_msg=name)


def test_capacity_beyond_every_torque_sticks_like_the_rigid_transmission():
    """A capacity no torque reaches: the same trajectory as math.inf, bit for bit (zero
    sidewind, full synchronization: no impact where the two differ)."""
    a = simulate(AircraftParams(transmission_torque_capacity=1e3), Schedule.fixed_gamma(120.0))
    b = simulate(AircraftParams(transmission_torque_capacity=RIGID), Schedule.fixed_gamma(120.0))
    assert np.array_equal(a.states, b.states) and a.slip_time == 0.0


# ----------------------------------------------------------------------------- stick and slip
@pytest.mark.parametrize("gamma", [70.0, 120.0])
def test_sticking_keeps_the_rates_equal_and_slip_separates_them(gamma):
    p = AircraftParams(transmission_torque_capacity=1.4)
    r = simulate(p, Schedule.fixed_gamma(gamma), wind=(0.0, 13.0, 0.0), record_interval=1e-3)
    assert r.success
    stick = r.transmission == TRANS_STICK
    slip = (r.transmission == TRANS_SLIP_POS) | (r.transmission == TRANS_SLIP_NEG)
    rel = r.states[:, I9] - r.states[:, I10]
    assert stick.sum() > 50 and slip.sum() > 10
    assert np.max(np.abs(rel[stick])) < 1e-12
    assert np.all(np.abs(rel[slip][1:]) > 0.0)
    # slipping in the direction its state says (the friction opposes it)
    sign = np.where(r.transmission[slip] == TRANS_SLIP_POS, 1.0, -1.0)
    assert np.all(sign * rel[slip] >= 0.0)
    # 13 m/s: the rigid transmission's torque peaks at 1.6 N m, so 1.4 N m slips mid-sweep
    assert 0.05 < r.metrics[METRIC.T_SLIP] < 0.2
    assert r.metrics[METRIC.SLIP_ENERGY] > 0.0


@pytest.mark.parametrize("gamma", [70.0, 120.0])
def test_switch_times_located_to_1e_9(gamma):
    p = AircraftParams(transmission_torque_capacity=1.4)
    sched = Schedule.fixed_gamma(gamma)
    dt = 2.5e-4
    a = simulate(p, sched, wind=(0.0, 13.0, 0.0), dt=dt)
    b = simulate(p, sched, wind=(0.0, 13.0, 0.0), method="reference")
    assert a.success and b.success
    for m in (METRIC.T_SLIP, METRIC.T_STICK):
        assert abs(a.metrics[m] - b.metrics[m]) < 1e-9, m
    assert a.metrics[METRIC.N_SLIP] == b.metrics[METRIC.N_SLIP] >= 1
    t_slip = a.metrics[METRIC.T_SLIP]
    assert abs(t_slip / dt - round(t_slip / dt)) > 1e-6  # inside a step, not at its end
    # the constraint torque is at the capacity there
    assert abs(a.t_B - b.t_B) < 1e-9 and abs(a.t_C - b.t_C) < 1e-9
    assert a.slip_energy == pytest.approx(b.slip_energy, rel=1e-7)


def test_slip_begins_where_the_constraint_torque_reaches_the_capacity():
    p = AircraftParams(transmission_torque_capacity=1.4)
    P = p.pack()
    W = wind_vector(mean=(0.0, 13.0, 0.0))
    r = simulate(p, Schedule.fixed_gamma(120.0), wind=(0.0, 13.0, 0.0), method="reference")
    t_slip = r.metrics[METRIC.T_SLIP]
    k = int(np.nonzero(r.time == t_slip)[0][0])  # the reference records every event
    x = r.states[k]
    mode = np.array([FREE, FREE, TRANS_STICK], np.int64)
    assert abs(abs(transmission_torque(x, t_slip, P, W, mode, True)) - 1.4) < 1e-7


# ----------------------------------------------------------------------------- energy, momentum
@pytest.mark.parametrize(
    "k, cap, dt",
    [(RIGID, 0.05, 2.5e-4), (RIGID, 0.2, 2.5e-4), (K_ELASTIC, 0.05, 5e-5)],
    ids=["rigid-slip", "rigid-slip-stick", "k500"],
)
def test_slip_dissipates_the_friction_work(k, cap, dt):
    """Aerodynamics, gravity and dampers off: the energy lost equals the friction work
    T_k integral of abs(u9 - u10) dt, on RK4 (its own quadrature of the step) and DOP853 (Gauss
    on the dense output)."""
    p = _no_loads(cap, k)
    P = p.pack()
    x0 = _uncoupled_wandering(p)
    for method in ("rk4", "reference"):
        r = simulate(
            p,
            Schedule(engage_time=0.05),
            x0=x0,
            t_final=0.5,
            dt=dt,
            record_interval=1e-2,
            stop_when_locked=False,
            method=method,
        )
        assert r.t_B is None and r.t_C is None  # no impact: friction is the only loss
        E = np.array([energy(s, P) for s in r.states])
        lost = E[0] - E[-1]
        assert r.slip_energy > 1e-2  # J: the clutch did slip
        assert abs(lost - r.slip_energy) < 1e-8, (method, lost, r.slip_energy)  # J
        # energy never rises (it is constant while sticking or released)
        assert np.all(np.diff(E) < 1e-8)
        assert r.metrics[METRIC.N_ENGAGE] == 0.0  # no impulsive engagement
        if cap == 0.2:
            assert r.metrics[METRIC.T_STICK] > 0.05  # the rates met and the clutch stuck


def _momentum_drift(r, P):
    lin = np.array([momentum(s, P)[0] for s in r.states])
    ang = np.array([momentum(s, P)[1] for s in r.states])
    dl = np.max(np.linalg.norm(lin - lin[0], axis=1)) / np.linalg.norm(lin[0])
    da = np.max(np.linalg.norm(ang - ang[0], axis=1)) / np.linalg.norm(ang[0])
    return max(dl, da)


@pytest.mark.parametrize("cap", [0.05, 0.2])
def test_momentum_conserved_across_stick_slip_switches(cap):
    """The friction torque pair is internal (hinges and fuselage): p and H are conserved
    through engagement, slip, stick and the tiny projection at the rates' meeting."""
    p = _no_loads(cap)
    P = p.pack()
    x0 = _uncoupled_wandering(p)
    for method, dt in (("reference", None), ("rk4", 2.5e-4)):
        r = simulate(
            p,
            Schedule(engage_time=0.05),
            x0=x0,
            t_final=0.4,
            dt=dt,
            record_interval=1e-2,
            stop_when_locked=False,
            method=method,
        )
        assert r.metrics[METRIC.N_SLIP] >= 1
        assert _momentum_drift(r, P) < 1e-10, method


# ----------------------------------------------------------------------------- no impulse
def test_engagement_with_unequal_rates_slips_instead_of_an_impulse():
    p = AircraftParams(transmission_torque_capacity=2.0)
    P = p.pack()
    wind = (0.0, 10.0, 0.0)
    t_e = 0.1
    pre = simulate(p, Schedule(), wind=wind, t_final=t_e)
    x = pre.states[-1].copy()
    xm = x.copy()
    assert x[I9] - x[I10] > 0.1
    mode = np.array([FREE, FREE, 0], np.int64)
    met = new_metrics()
    set_transmission(x, t_e, P, wind_vector(mean=wind), mode, met, True)
    assert np.array_equal(x, xm)  # no jump
    assert mode[2] == TRANS_SLIP_POS and met[METRIC.N_ENGAGE] == 0.0
    assert met[METRIC.TRANS_IMPULSE] == 0.0
    # and in a simulation the rates meet, then the clutch sticks
    r = simulate(p, Schedule(engage_time=t_e), wind=wind, record_interval=1e-3)
    after = r.time > t_e + 1e-12
    assert r.metrics[METRIC.T_SLIP] == pytest.approx(t_e, abs=1e-12)
    t_stick = r.metrics[METRIC.T_STICK]
    assert t_stick > t_e
    stuck = after & (r.time > t_stick) & (r.transmission == TRANS_STICK)
    assert stuck.any()
    assert np.max(np.abs(r.states[stuck, I9] - r.states[stuck, I10])) < 1e-12
    # against the rigid transmission's impulsive engagement
    rigid = simulate(
        p.replace(transmission_torque_capacity=RIGID), Schedule(engage_time=t_e), wind=wind
    )
    assert rigid.metrics[METRIC.N_ENGAGE] == 1.0


@pytest.mark.parametrize("k", [RIGID, K_ELASTIC], ids=["rigid", "k500"])
def test_impacts_pass_no_impulse_through_a_finite_clutch(k):
    """A lock of one wing, or a fold-back stop, while sticking: only that hinge is stopped
    (Eq. 14: I_B is the jump of its own hinge momentum), the other keeps going and the clutch
    slips; the momentum of the whole aircraft is unchanged (aerodynamics, gravity off)."""
    p = AircraftParams(wing_stiffness=k, transmission_torque_capacity=2.0)
    P = p.pack()
    rng = np.random.default_rng(3)
    for case in ("lock", "stop"):
        x = np.zeros(NX)
        q = rng.normal(size=4)
        x[3:7] = q / np.linalg.norm(q)
        x[U0 : U0 + 6] = rng.normal(size=6) * 3.0
        rate = 4.0 if case == "lock" else -4.0
        x[STATE.Q9] = p.gamma0 if case == "lock" else 0.0
        x[STATE.Q9 + 1] = x[STATE.Q9] - 0.3 if case == "lock" else 0.3
        x[I9] = x[I10] = rate
        mode = np.array([FREE, FREE, TRANS_STICK], np.int64)
        met = new_metrics()
        xm = x.copy()
        lin0, ang0 = momentum(x, P)
        p9_0 = mass_matrix_and_forces(x, 0.0, P, ZERO_WIND)[0][SPEED.U9] @ x[U0:]
        apply_event(
            EV_LOCK if case == "lock" else EV_STOP, x, 0.1, P, ZERO_WIND, mode, p.rigid, met
        )
        assert mode[0] == (LOCK if case == "lock" else STOP) and mode[1] == FREE
        assert x[I9] == 0.0 and abs(x[I10] - xm[I10]) < 0.5 * abs(rate)
        assert mode[2] == (TRANS_SLIP_NEG if rate > 0 else TRANS_SLIP_POS)
        assert met[METRIC.TRANS_IMPULSE] == 0.0
        lin1, ang1 = momentum(x, P)
        assert np.linalg.norm(lin1 - lin0) < 1e-12 * np.linalg.norm(lin0)
        assert np.linalg.norm(ang1 - ang0) < 1e-12 * np.linalg.norm(ang0)
        if case == "lock":
            p9_1 = mass_matrix_and_forces(x, 0.0, P, ZERO_WIND)[0][SPEED.U9] @ x[U0:]
            assert met[METRIC.I_B] == pytest.approx(p9_1 - p9_0, rel=1e-12)  # Eq. 14


def test_clutch_holds_a_wing_against_a_locked_partner_up_to_its_capacity():
    """B locked, C on its stop, sticking: C is released only when holding it at rest would
    take abs(T) >= T_s; below, the release function is abs(T) - T_s < 0."""
    p = AircraftParams(transmission_torque_capacity=2.0, aerodynamics=False)
    P = p.pack()
    x = np.zeros(NX)
    x[3] = 1.0
    x[STATE.Q9] = p.gamma0
    mode = np.array([LOCK, STOP, TRANS_STICK], np.int64)
    # the spring alone opens C with T0 = 1 N m < 2 N m: held
    g = stop_release_acceleration(x, 0.0, P, ZERO_WIND, mode, True, 1)
    assert g == pytest.approx(1.0 - 2.0, abs=0.05)
    # a weaker clutch lets it go: C opens, slipping
    p2 = p.replace(transmission_torque_capacity=0.5)
    assert stop_release_acceleration(x, 0.0, p2.pack(), ZERO_WIND, mode, True, 1) > 0.0


def _both_on_stops_in_sidewind(sidewind=22.0):
    """Launch state, both wings on their stops with the clutch sticking, in a sidewind that
    pulls B out and presses C in (the default clutch: T_s = 2 N m, T_k = 1.6 N m)."""
    p = AircraftParams()
    return p, p.pack(), initial_state(p), wind_vector((0.0, sidewind, 0.0))


def test_clutch_holds_a_wing_against_its_partner_on_its_stop_up_to_its_capacity():
    """Both wings on their stops, sticking, a 22 m/s sidewind: freed together, the pair would
    take abs(T) > T_s and slip, C pressed into its stop; so C stays on it and B is a wing held
    against a partner on its stop (docs/MODEL.md, "Locks and stops"): B's release function is
    abs(T) - T_s of the torque that holds B alone, < 0, and the contacts stay as they are.  The
    function used to be B's u' in the slipping trial (> 0), which resolve_contacts undid: the
    release was never seen again once the holding torque reached T_s."""
    p, P, x, W = _both_on_stops_in_sidewind()
    cap = p.transmission_torque_capacity
    mode = np.array([STOP, STOP, TRANS_STICK], np.int64)
    together = np.array([FREE, FREE, TRANS_STICK], np.int64)
    t_together = transmission_torque(x, 0.0, P, W, together, True)
    assert abs(t_together) > cap
    slipping = together.copy()
    slipping[2] = TRANS_SLIP_NEG if t_together > 0.0 else TRANS_SLIP_POS
    udot = np.empty(NU)
    accelerations(x, 0.0, P, W, slipping, True, udot)
    assert udot[SPEED.U9] > 0.0 > udot[SPEED.U9 + 1]  # B would open, C is pressed in
    hold = transmission_torque(x, 0.0, P, W, np.array([FREE, STOP, TRANS_STICK]), True)
    assert hold < 0.0 and abs(hold) < cap  # the sense that opens B, below the capacity
    g = stop_release_acceleration(x, 0.0, P, W, mode, True, 0)
    assert g == pytest.approx(abs(hold) - cap, rel=1e-12)
    resolved = mode.copy()
    resolve_contacts(x.copy(), 0.0, P, W, resolved, True, new_metrics())
    assert list(resolved) == list(mode)
    # a clutch weaker than the holding torque lets B go: C stays, the clutch slips
    weak = p.replace(transmission_torque_capacity=0.9 * abs(hold))
    g_weak = stop_release_acceleration(x, 0.0, weak.pack(), W, mode, True, 0)
    assert g_weak > 0.0
    xe, released = x.copy(), mode.copy()
    apply_event(EV_LEAVE_STOP, xe, 0.0, weak.pack(), W, released, True, new_metrics())
    assert released[0] == FREE and released[1] == STOP
    assert released[2] in (TRANS_SLIP_NEG, TRANS_SLIP_POS)
    accelerations(xe, 0.0, weak.pack(), W, released, True, udot)
    assert udot[SPEED.U9] == pytest.approx(g_weak, rel=1e-12) and udot[SPEED.U9] > 0.0


def test_no_wing_stays_on_its_stop_that_the_contact_law_lets_go():
    """After every control step of gusty deployments with the transmission engaged throughout,
    no wing on its stop has a release function >= 0: the mode is the one the events and
    resolve_contacts agree on.  Among them a gust that holds both wings at first (a 17 m/s
    sidewind): the release function of B used to stay > 0 for 0.35 s while B stayed on its stop."""
    import gymnasium as gym

    import deploy_env  # noqa: F401  (registers the environments)

    env = gym.make("deploy_env/WingDeployGusty-v2")
    batch = env.unwrapped._batch
    held = {
        "wind": [-4.734823633273992, 17.16874158578966, 0.0],
        "gust": {
            "peak": [-3.7186909916729616, 0.2240629631099142, 0.0],
            "start": 17.655,
            "half_length": 19.828,
        },
    }
    worst, stopped = -math.inf, 0
    for seed, options in [(2160000813, held)] + [(s, None) for s in range(12)]:
        env.reset(seed=seed, options=options)
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(1)
            done = terminated or truncated
            x, t, P, W, mode = batch.X[0], batch.T[0], batch.P[0], batch.W[0], batch.MODE[0]
            for wing in range(2):
                if mode[wing] == STOP:
                    stopped += 1
                    worst = max(worst, stop_release_acceleration(x, t, P, W, mode, True, wing))
    assert stopped > 100  # the check saw wings on their stops
    assert worst < 0.0


# ----------------------------------------------------------------------------- accuracy
CLUTCH_CASES = [
    ("LD", RIGID, 60.0, (0.0, 17.0, 0.0)),
    ("LD", RIGID, 120.0, (0.0, 16.25, 0.0)),
    ("UD", RIGID, 45.0, (-5.0, 16.0, 0.0)),
    ("LD", K_ELASTIC, 70.0, (0.0, 15.0, 0.0)),
]


@pytest.mark.parametrize("configuration, k, gamma, wind", CLUTCH_CASES)
def test_rk4_default_substep_matches_reference_with_slip(configuration, k, gamma, wind):
    """The tolerances of tests/test_physics.py's accuracy test, on deployments that slip."""
    p = AircraftParams(configuration=configuration, wing_stiffness=k)
    sched = Schedule.fixed_gamma(gamma)
    a = simulate(p, sched, wind=wind, record_interval=5e-3)
    b = simulate(p, sched, wind=wind, record_interval=5e-3, method="reference")
    assert a.success and b.success
    assert a.slip_time > 0.0 and b.slip_time > 0.0
    assert abs(a.t_B - b.t_B) < 1e-4 and abs(a.t_C - b.t_C) < 1e-4
    assert abs(a.I_B - b.I_B) <= 5e-3 * abs(b.I_B)
    assert abs(a.I_C - b.I_C) <= 5e-3 * abs(b.I_C)
    assert abs(a.peak_roll_deg - b.peak_roll_deg) < 0.1
    assert abs(a.slip_energy - b.slip_energy) <= 5e-3 * b.slip_energy


# ----------------------------------------------------------------------------- parameters
@pytest.mark.parametrize(
    "changes, pattern",
    [
        ({"transmission_torque_capacity": 0.0}, "transmission_torque_capacity"),
        ({"transmission_torque_capacity": -1.0}, "transmission_torque_capacity"),
        ({"transmission_torque_capacity": math.nan}, "transmission_torque_capacity"),
        ({"transmission_torque_capacity": "x"}, "transmission_torque_capacity"),
        ({"transmission_kinetic_ratio": 0.0}, "transmission_kinetic_ratio"),
        ({"transmission_kinetic_ratio": 1.2}, "transmission_kinetic_ratio"),
    ],
)
def test_clutch_parameter_validation(changes, pattern):
    with pytest.raises(ValueError, match=pattern):
        AircraftParams(**changes)


def test_no_nan_in_a_slipping_deployment():
    p = AircraftParams()
    r = simulate(p, Schedule.fixed_gamma(120.0), wind=(0.0, 17.0, 0.0), stop_when_locked=False)
    assert np.all(np.isfinite(r.states)) and r.slip_time > 0.0
    assert np.all(np.isfinite(r.metrics)) and NU == 10


@pytest.mark.parametrize(
    "action, switch, sidewinds",
    [(0, 80, (17.0, -17.0)), (1, 10, (17.0, 25.0, -22.0))],
    ids=["released", "engaged"],
)
def test_environment_observations_stay_finite_while_the_clutch_slips(action, switch, sidewinds):
    """The environment (default clutch) in sidewinds that make it slip: finite observations,
    and an engagement mid-flight (released first, then engaged) is no impulse.  (Engaged first,
    the clutch slips only after 0.25 s in the fuselage's flow field, docs/MODEL.md 2.4: the
    leeward wing, stowed in the body's wake, opens slowly at first, hence the later switch.)"""
    import gymnasium as gym

    import deploy_env  # noqa: F401  (registers the environment)

    env = gym.make("deploy_env/WingDeploy-v2", stiffness="rigid")
    for sidewind in sidewinds:
        obs, _ = env.reset(seed=0, options={"wind": (0.0, sidewind, 0.0)})
        done = False
        n = 0
        info = {}
        while not done:
            a = action if n > switch else 1 - action
            obs, reward, terminated, truncated, info = env.step(a)
            assert np.all(np.isfinite(obs)) and math.isfinite(reward)
            done = terminated or truncated
            n += 1
        assert info["transmission_impulse"] < 1e-9  # the clutch passes no impulse
        assert info["slip_time"] > 0.0 and info["slip_energy"] > 0.0
    env.close()
