"""The "avionics" observation: air data, the transmission's torque sensor, the accelerometer
and the sensor noise, each against an independent computation.

* torque: the Lagrange multiplier of the transmission from the KKT system of the constrained
  equations M u' = f + G^T lam, G u' = 0 (numpy, not the compiled projection), and the two
  wings' hinge equations separately; slipping: the kinetic capacity with its sign;
* accelerometer: the finite difference of A*'s velocity in N along the integrator's own
  trajectory, minus g; unchanged by gravity (uniform field: the equivalence principle); 0 in
  free fall at rest;
* air data: from the privileged airspeed vector plus omega x r_probe, and the angle identities;
* noise: off gives the noise-free values bit for bit, its statistics match the datasheet levels
  restated here, it is reproducible, and it leaves the dynamics untouched.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from deploy_env.envs import observation as ob
from deploy_env.envs.wing_deploy import WingDeployEnv
from deploy_env.physics.constraints import (
    FREE,
    LOCK,
    STOP,
    TRANS_OFF,
    TRANS_SLIP_NEG,
    TRANS_SLIP_POS,
    TRANS_STICK,
    accelerations,
    transmission_torque,
)
from deploy_env.physics.dynamics import mass_matrix_and_forces
from deploy_env.physics.kinematics import dcm_from_quaternion
from deploy_env.physics.params import PARAM, AircraftParams
from deploy_env.physics.rk4 import rk4_step
from deploy_env.physics.state import NU, NX, SPEED, STATE
from deploy_env.wind.field import wind_at

G = 9.80665
SIDEWIND = {"wind": [0.0, 10.0, 0.0]}
I9 = SPEED.U9


def engaged_run(steps=12, options=SIDEWIND, **kwargs):
    """An avionics env without noise after ``steps`` engaged steps; returns (env, batch, obs)."""
    e = WingDeployEnv(observation="avionics", sensor_noise=False, **kwargs)
    obs, _ = e.reset(seed=3, options=options)
    for _ in range(steps):
        obs, *_ = e.step(1)
    return e, e._batch, obs


def state_of(b):
    return b.X[0].copy(), float(b.T[0]), b.P[0].copy(), b.W[0].copy(), b.MODE[0].copy()


def kkt(M, f, rows):
    """u' and the multipliers of M u' = f + G^T lam, G u' = 0 (G: the rows given)."""
    Gm = np.array(rows, dtype=float).reshape(-1, NU)
    m = Gm.shape[0]
    A = np.block([[M, -Gm.T], [Gm, np.zeros((m, m))]])
    sol = np.linalg.solve(A, np.concatenate([f, np.zeros(m)]))
    return sol[:NU], sol[NU:]


def e_(i):
    v = np.zeros(NU)
    v[i] = 1.0
    return v


def constraint_rows(mode, rigid):
    """The constraints of a mode; the transmission's row (u10 - u9 = 0) last when it sticks."""
    rows = [e_(SPEED.U7), e_(SPEED.U7 + 1)] if rigid else []
    for i in range(2):
        if mode[i] != FREE:
            rows.append(e_(I9 + i))
    if mode[2] == TRANS_STICK:
        rows.append(e_(I9 + 1) - e_(I9))
    return rows


# ---------------------------------------------------------------------------- torque sensor
def test_torque_while_sticking_is_the_multiplier_of_the_hinge_equations():
    e, b, obs = engaged_run()
    x, t, P, W, mode = state_of(b)
    assert mode[2] == TRANS_STICK and mode[0] == FREE and mode[1] == FREE
    M, f = mass_matrix_and_forces(x, t, P, W)
    udot, lam = kkt(M, f, constraint_rows(mode, True))
    torque_b = -lam[-1]  # G^T lam puts -lam on hinge 9 and +lam on hinge 10
    # each wing's hinge-axis equation separately: M_9 u' - f_9 = T, M_10 u' - f_10 = -T
    assert M[I9] @ udot - f[I9] == pytest.approx(torque_b, rel=1e-9, abs=1e-12)
    assert M[I9 + 1] @ udot - f[I9 + 1] == pytest.approx(-torque_b, rel=1e-9, abs=1e-12)
    r = ob.avionics_readings(x, mode, t, P, W)
    assert abs(torque_b) > 0.05  # a sidewind loads the wings unevenly: a real test
    assert r["transmission_torque"] == pytest.approx(torque_b, rel=1e-9, abs=1e-12)
    assert r["transmission_torque"] == transmission_torque(x, t, P, W, mode, True)
    # and the accelerometer uses the integrator's u' (constraints.accelerations), bit for bit
    udot_integrator = np.empty(NU)
    accelerations(x, t, P, W, mode, True, udot_integrator)
    assert np.array_equal(r["accel"], accel_terms(udot_integrator, x, P))
    np.testing.assert_allclose(udot_integrator, udot, rtol=1e-9, atol=1e-9)  # KKT's
    # the observation carries it over its scale (float32)
    assert obs[ob.AVI.TRANSMISSION_TORQUE] == pytest.approx(torque_b / 5.0, rel=1e-6)


@pytest.mark.parametrize(
    "held", [(LOCK, FREE), (FREE, LOCK), (STOP, FREE)], ids=["B locked", "C locked", "B stopped"]
)
def test_torque_after_one_wing_is_held_is_what_holds_the_other(held):
    """Engaged and sticking with one wing locked (or on its stop): the transmission alone holds
    the other wing at rest, and carries the torque the other's hinge equation needs."""
    _, b, _ = engaged_run()
    x, t, P, W, _ = state_of(b)
    x[STATE.U + I9 : STATE.U + I9 + 2] = 0.0  # consistent with the mode: both hinges at rest
    mode = np.array([held[0], held[1], TRANS_STICK], dtype=np.int64)
    M, f = mass_matrix_and_forces(x, t, P, W)
    udot, lam = kkt(M, f, constraint_rows(mode, True))
    free = 0 if held[0] == FREE else 1
    hinge_residual = M[I9 + free] @ udot - f[I9 + free]  # the free wing's hinge equation
    expected = hinge_residual if free == 0 else -hinge_residual
    assert expected == pytest.approx(-lam[-1], rel=1e-9, abs=1e-12)
    r = ob.avionics_readings(x, mode, t, P, W)
    assert abs(expected) > 0.05
    assert r["transmission_torque"] == pytest.approx(expected, rel=1e-9, abs=1e-12)
    np.testing.assert_allclose(r["accel"], accel_from(udot, x, P), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    "mode",
    [(LOCK, LOCK, TRANS_STICK), (FREE, FREE, TRANS_OFF), (LOCK, FREE, TRANS_OFF)],
    ids=["both locked", "released", "released, B locked"],
)
def test_torque_is_zero_when_the_transmission_carries_nothing(mode):
    _, b, _ = engaged_run()
    x, t, P, W, _ = state_of(b)
    r = ob.avionics_readings(x, np.array(mode, dtype=np.int64), t, P, W)
    assert r["transmission_torque"] == 0.0


@pytest.mark.parametrize("trans, sign", [(TRANS_SLIP_POS, 1.0), (TRANS_SLIP_NEG, -1.0)])
def test_torque_while_slipping_is_the_kinetic_capacity_against_the_relative_rate(trans, sign):
    params = AircraftParams()
    _, b, _ = engaged_run()
    x, t, P, W, _ = state_of(b)
    mode = np.array([FREE, FREE, trans], dtype=np.int64)
    r = ob.avionics_readings(x, mode, t, P, W)
    kinetic = params.transmission_torque_capacity * params.transmission_kinetic_ratio
    assert r["transmission_torque"] == -sign * kinetic  # on B, against sgn(u9 - u10) = sign
    # the accelerations are the ones with that friction on the two hinges
    M, f = mass_matrix_and_forces(x, t, P, W)
    f[I9] -= sign * kinetic
    f[I9 + 1] += sign * kinetic
    udot, _ = kkt(M, f, constraint_rows(mode, True))
    np.testing.assert_allclose(r["accel"], accel_from(udot, x, P), rtol=1e-9, atol=1e-9)


def test_the_env_reads_the_slipping_clutch_in_a_strong_sidewind():
    """In the env: wherever the clutch slips at the end of an interval, the sensor reads the
    kinetic capacity 1.6 N m against the relative rate (released first, then engaged while
    the rates differ: the clutch slips, tests/test_clutch.py)."""
    e = WingDeployEnv(observation="avionics", sensor_noise=False)
    seen = set()
    for sidewind in (17.0, -17.0):
        e.reset(seed=0, options={"wind": [0.0, sidewind, 0.0]})
        for k in range(300):
            obs, _, term, trunc, _ = e.step(int(k >= 10))
            mode = e._batch.MODE[0]
            if mode[2] in (TRANS_SLIP_POS, TRANS_SLIP_NEG):
                s = 1.0 if mode[2] == TRANS_SLIP_POS else -1.0
                reading = obs[ob.AVI.TRANSMISSION_TORQUE]
                assert reading == pytest.approx(-s * 1.6 / 5.0, rel=1e-6)
                seen.add(s)
            if term or trunc:
                break
    assert seen  # it slipped


# ---------------------------------------------------------------------------- accelerometer
def accel_terms(udot, x, P):
    """v' + omega x v - g in A, written term by term as the compiled sensor sums them."""
    C = np.empty((3, 3))
    dcm_from_quaternion(x, C)
    v, w = x[STATE.U : STATE.U + 3], x[STATE.U + 3 : STATE.U + 6]
    g = P[PARAM.G] * P[PARAM.GRAV_ON]
    return np.array(
        [
            udot[0] + w[1] * v[2] - w[2] * v[1] - C[2, 0] * g,
            udot[1] + w[2] * v[0] - w[0] * v[2] - C[2, 1] * g,
            udot[2] + w[0] * v[1] - w[1] * v[0] - C[2, 2] * g,
        ]
    )


def accel_from(udot, x, P):
    """Specific force at A* in A from u': v' + omega x v - g (g = g n3 in N)."""
    C = np.empty((3, 3))
    dcm_from_quaternion(x, C)
    v = x[STATE.U : STATE.U + 3]
    w = x[STATE.U + 3 : STATE.U + 6]
    g = P[PARAM.G] * P[PARAM.GRAV_ON]
    return udot[:3] + np.cross(w, v) - C.T @ np.array([0.0, 0.0, g])


def velocity_in_n(x):
    C = np.empty((3, 3))
    dcm_from_quaternion(x, C)
    return C @ x[STATE.U : STATE.U + 3]


@pytest.mark.parametrize("steps", [6, 30])
def test_accelerometer_is_the_finite_difference_of_the_trajectory_minus_gravity(steps):
    _, b, obs = engaged_run(steps=steps)
    x, t, P, W, mode = state_of(b)
    rigid = P[PARAM.RIGID] > 0.5
    h = 1e-5
    xp, xm = np.empty(NX), np.empty(NX)
    rk4_step(x, t, h, P, W, mode, rigid, xp)
    rk4_step(x, t, -h, P, W, mode, rigid, xm)
    a_n = (velocity_in_n(xp) - velocity_in_n(xm)) / (2 * h)
    C = np.empty((3, 3))
    dcm_from_quaternion(x, C)
    expected = C.T @ (a_n - np.array([0.0, 0.0, P[PARAM.G]]))
    r = ob.avionics_readings(x, mode, t, P, W)
    np.testing.assert_allclose(r["accel"], expected, rtol=1e-6, atol=1e-6)
    assert np.linalg.norm(expected) > 0.5  # aerodynamic and wing loads: a real test
    np.testing.assert_allclose(
        obs[ob.AVI.ACCEL_A1 : ob.AVI.ACCEL_A3 + 1], expected / (2 * G), rtol=1e-5, atol=1e-6
    )


def test_accelerometer_does_not_feel_gravity():
    """A uniform gravity field accelerates every body alike: the specific force is the same
    with gravity on and off (the readings differ by g if it were added instead of taken off)."""
    _, b, _ = engaged_run(steps=20)
    x, t, P, W, mode = state_of(b)
    Q = P.copy()
    Q[PARAM.GRAV_ON] = 0.0
    on = ob.avionics_readings(x, mode, t, P, W)["accel"]
    off = ob.avionics_readings(x, mode, t, Q, W)["accel"]
    np.testing.assert_allclose(on, off, rtol=1e-10, atol=1e-10)
    assert np.linalg.norm(on) > 0.5


def test_accelerometer_in_free_fall_at_rest_reads_zero():
    """No air, no spring torque, at rest: the aircraft falls freely and reads 0 (at rest on a
    ground it would read g upward, -g along a3; the model has no ground)."""
    params = AircraftParams(aerodynamics=False, spring_preload=0.0, spring_rate=0.0)
    e = WingDeployEnv(observation="avionics", sensor_noise=False, params=params, launch_speed=0)
    obs, _ = e.reset(seed=0, options={"wind": [0.0, 0.0, 0.0]})
    x, t, P, W, mode = state_of(e._batch)
    np.testing.assert_allclose(ob.avionics_readings(x, mode, t, P, W)["accel"], 0.0, atol=1e-12)
    for _ in range(10):
        obs, *_ = e.step(0)
        np.testing.assert_allclose(obs[ob.AVI.ACCEL_A1 : ob.AVI.ACCEL_A3 + 1], 0.0, atol=1e-9)
    # it has fallen as a free body: v3 = g t
    assert e.state[STATE.U + 2] == pytest.approx(G * 10 * 0.005, rel=1e-9)


# ---------------------------------------------------------------------------- air data
@pytest.mark.parametrize("wind", [{"wind": [3.0, 10.0, -2.0]}, {"wind": [0.0, 12.0, 0.0]}])
def test_air_data_of_the_nose_probe(wind):
    e, b, obs = engaged_run(steps=25, options=wind)
    x, t, P, W, mode = state_of(b)
    C = np.empty((3, 3))
    dcm_from_quaternion(x, C)
    wn = np.empty(3)
    nose = np.array([0.45, 0.0, 0.0])  # the 0.90 m fuselage's nose, from A* at mid-length
    wind_at(W, t, x[0] + (C @ nose)[0], wn)
    v = x[STATE.U : STATE.U + 3]
    w = x[STATE.U + 3 : STATE.U + 6]
    V = v + np.cross(w, nose) - C.T @ wn
    r = ob.avionics_readings(x, mode, t, P, W)
    speed, alpha, beta = r["airspeed"], r["alpha"], r["beta"]
    assert speed == pytest.approx(np.linalg.norm(V), rel=1e-12)
    # V = |V| (cos a cos b, sin b, sin a cos b): a1 forward, a2 starboard, a3 down
    rebuilt = speed * np.array(
        [math.cos(alpha) * math.cos(beta), math.sin(beta), math.sin(alpha) * math.cos(beta)]
    )
    np.testing.assert_allclose(rebuilt, V, rtol=1e-10, atol=1e-10)
    assert abs(beta) > 0.05  # the sidewind is seen
    # against the privileged observation's airspeed vector at A* (uniform wind)
    p = WingDeployEnv(observation="privileged")
    p.reset(seed=3, options=wind)
    for _ in range(25):
        po, *_ = p.step(1)
    at_cg = po[ob.OBS.AIRSPEED_A1 : ob.OBS.AIRSPEED_A3 + 1].astype(float) * 40.0
    np.testing.assert_allclose(at_cg + np.cross(w, nose), V, rtol=1e-5, atol=1e-4)
    assert obs[ob.AVI.AIRSPEED] == pytest.approx(speed / 40.0, rel=1e-6)
    assert obs[ob.AVI.BETA] == pytest.approx(beta / (math.pi / 2), rel=1e-6)


# ---------------------------------------------------------------------------- noise
# the datasheet figures, restated: sigma in the unit of the quantity at control_dt = 5 ms
# (white noise density x sqrt(Nyquist bandwidth 100 Hz) for the inertial sensors)
DATASHEET = {
    "hinge_angle_B": math.radians(0.06),  # AS5048A output noise
    "hinge_rate_C": math.sqrt(2) * math.radians(0.06) / 0.005,  # two readings 5 ms apart
    "roll_rate": math.radians(0.014) * 10.0,  # BMG160 0.014 deg/s/sqrt(Hz)
    "yaw_rate": math.radians(0.014) * 10.0,
    "airspeed": 1.0,
    "alpha": math.radians(0.5),
    "beta": math.radians(0.5),
    "transmission_torque": 0.05,  # 1 % of 5 N m
    "accel_a1": 120e-6 * G * 10.0,  # BMA280 120 ug/sqrt(Hz)
    "accel_a3": 120e-6 * G * 10.0,
}
SCALES = {r[0]: r[3] for r in ob.OBSERVATION_SETS["avionics"]}


def random_episodes(e, episodes, seed=100):
    """Observations and states of ``episodes`` episodes of env ``e`` (seeds seed + k) under
    random actions (generator k)."""
    rows, states = [], []
    for k in range(episodes):
        obs, _ = e.reset(seed=seed + k)
        rows.append(obs)
        rng = np.random.default_rng(k)
        done = False
        while not done:
            obs, _, term, trunc, _ = e.step(int(rng.integers(0, 2)))
            rows.append(obs)
            states.append(e.state)
            done = term or trunc
    return np.array(rows, dtype=float), np.array(states)


def paired_runs(episodes, noise, seed=100, **kwargs):
    """Observations of the same episodes (same seeds, same actions) with and without noise."""
    out = []
    for sensor_noise in (noise, False):
        e = WingDeployEnv(observation="avionics", sensor_noise=sensor_noise, **kwargs)
        out.append(random_episodes(e, episodes, seed))
    return out


@pytest.fixture(scope="module")
def noisy_and_clean():
    return paired_runs(24, True)


def test_noise_statistics_match_the_datasheet_levels(noisy_and_clean):
    (noisy, s1), (clean, s2) = noisy_and_clean
    np.testing.assert_array_equal(s1, s2)  # the noise does not touch the dynamics
    diff = noisy - clean
    names = ob.observation_names("avionics")
    assert diff.shape[0] > 1500
    gamma0 = AircraftParams().gamma0
    for name, sigma in DATASHEET.items():
        scale = gamma0 if SCALES[name] == "gamma0" else SCALES[name]
        d = diff[:, names.index(name)] * scale
        assert np.std(d) == pytest.approx(sigma, rel=0.10), name
        assert abs(np.mean(d)) < 4 * sigma / math.sqrt(len(d)), name
    noisy_rows = {r[0] for r in ob.NOISE_ROWS}
    for i, name in enumerate(names):
        if name not in noisy_rows:  # roll, pitch, the switches and the time are exact
            np.testing.assert_array_equal(diff[:, i], 0.0, err_msg=name)
    # the noise of different rows and steps is uncorrelated
    a, c = diff[:, names.index("roll_rate")], diff[:, names.index("accel_a1")]
    assert abs(np.corrcoef(a, c)[0, 1]) < 0.1
    assert abs(np.corrcoef(a[1:], a[:-1])[0, 1]) < 0.1


def test_noise_off_gives_the_noise_free_values(noisy_and_clean):
    """sensor_noise=False: the sensors rows are the "sensors" set's bit for bit, the avionics
    rows the noise-free readings of the state."""
    _, (clean, _) = noisy_and_clean
    rows, _ = random_episodes(WingDeployEnv(observation="sensors"), 3)
    np.testing.assert_array_equal(clean[: len(rows), :13], rows)
    a = WingDeployEnv(observation="avionics", sensor_noise=0.0)
    obs, _ = a.reset(seed=5, options=SIDEWIND)
    for _ in range(15):
        obs, *_ = a.step(1)
    x, t, P, W, mode = state_of(a._batch)
    r = ob.avionics_readings(x, mode, t, P, W)
    values = [r["airspeed"], r["alpha"], r["beta"], r["transmission_torque"], *r["accel"]]
    scales = [r[3] for r in ob.AVIONICS_ROWS]
    expected = np.array(values) / np.array(scales)
    np.testing.assert_array_equal(obs[13:], expected.astype(np.float32))


def test_sensor_noise_scales_the_noise():
    (noisy, _), (clean, _) = paired_runs(2, 2.5)
    (unit, _), _ = paired_runs(2, 1.0)
    np.testing.assert_allclose(noisy - clean, 2.5 * (unit - clean), rtol=1e-4, atol=1e-6)
    assert np.any(noisy != clean)


def test_noise_is_reproducible_and_differs_between_seeds():
    def first_obs(seed):
        e = WingDeployEnv(observation="avionics")
        obs, _ = e.reset(seed=seed)
        return obs, e.step(1)[0]

    a, b, c = first_obs(7), first_obs(7), first_obs(8)
    assert a[0].tobytes() == b[0].tobytes() and a[1].tobytes() == b[1].tobytes()
    assert a[0].tobytes() != c[0].tobytes()


def test_noise_leaves_the_scenarios_of_the_seeds_alone():
    """The noise has a stream of its own: the same seed draws the same scenario in every set."""
    _, a = WingDeployEnv(observation="avionics").reset(seed=11)
    _, b = WingDeployEnv(observation="sensors").reset(seed=11)
    np.testing.assert_array_equal(a["scenario"]["wind"], b["scenario"]["wind"])


def test_noise_levels_follow_the_control_interval():
    """The inertial sensors' sigma is a noise density over the Nyquist bandwidth
    1 / (2 control_dt); a rate from two encoder readings scales with 1 / control_dt."""
    gamma0 = AircraftParams().gamma0
    at5, at10 = ob.noise_std(0.005, gamma0), ob.noise_std(0.010, gamma0)
    names = [r[0] for r in ob.NOISE_ROWS]
    for k, name in enumerate(names):
        expected = {"airspeed": 1.0, "hinge_angle_B": 1.0, "hinge_rate_B": 0.5}.get(name)
        if name.startswith(("accel", "roll_rate")):
            expected = math.sqrt(0.5)
        if expected is not None:
            assert at10[k] / at5[k] == pytest.approx(expected, rel=1e-12), name


# ---------------------------------------------------------------------------- range
def test_an_avionics_value_beyond_the_bound_ends_the_episode_unclipped_in_silence():
    """440 m/s of airspeed (11 x 40 m/s, aerodynamics off so that nothing else moves) is out of
    range: the episode ends as state_out_of_range, as for the other rows."""
    params = AircraftParams(aerodynamics=False)
    e = WingDeployEnv(observation="avionics", sensor_noise=False, params=params)
    e.reset(seed=0)
    e._batch.X[0, STATE.U] = 440.0
    obs, _, term, _, info = e.step(0)
    assert term and info["failure"] == "state_out_of_range"
    assert obs[ob.AVI.AIRSPEED] == 10.0 and np.all(np.abs(obs[:13]) <= 1.5)
    s = WingDeployEnv(observation="sensors", params=params)
    s.reset(seed=0)
    s._batch.X[0, STATE.U] = 440.0
    _, _, term, _, info = s.step(0)
    # the sensors set does not see the airspeed, but the physical validity check does: 440 m/s
    # is beyond any speed this launch and wind can give (physics/validity.py)
    assert term and info["failure"] == "state_out_of_range"


def test_after_a_lock_while_engaged_the_sensor_reads_the_slip_then_the_holding_torque():
    """Released for 30 steps in a 13 m/s sidewind, then engaged: B locks while engaged, the
    clutch (which passes no impulse) slips at the kinetic torque, then sticks and holds C at
    rest; the reading is then the torque of C's hinge equation (KKT, numpy)."""
    e = WingDeployEnv(observation="avionics", sensor_noise=False)
    e.reset(seed=0, options={"wind": [0.0, 13.0, 0.0]})
    phases = []
    for k in range(150):
        obs, _, term, trunc, _ = e.step(int(k >= 30))
        x, t, P, W, mode = state_of(e._batch)
        reading = float(obs[ob.AVI.TRANSMISSION_TORQUE]) * 5.0
        if mode[0] == LOCK and mode[1] == FREE and mode[2] == TRANS_SLIP_NEG:
            assert reading == pytest.approx(1.6, rel=1e-6)  # u9 - u10 < 0: +T_k on B
            phases.append("slip")
        elif mode[0] == LOCK and mode[1] == FREE and mode[2] == TRANS_STICK:
            M, f = mass_matrix_and_forces(x, t, P, W)
            udot, lam = kkt(M, f, constraint_rows(mode, True))
            holding = -(M[I9 + 1] @ udot - f[I9 + 1])  # C's hinge equation, on B's sign
            assert holding == pytest.approx(-lam[-1], rel=1e-9, abs=1e-12)
            assert reading == pytest.approx(holding, rel=1e-5, abs=1e-6)
            phases.append("hold")
        if term or trunc:
            break
    assert "slip" in phases and "hold" in phases
    assert phases.index("slip") < phases.index("hold")
