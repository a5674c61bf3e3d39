"""The runtime dynamics (``deploy_env/physics/dynamics.py``) against the sympy/Kane oracle.

``tests/oracle_kane.py`` derives ``M u' = f`` a second time, from the kinematics alone, with
``sympy.physics.mechanics.KanesMethod``.  Here both are evaluated at random states of the four
models (LD/UD configuration x rigid/elastic wings), with everything on and with aerodynamics or
gravity switched off, so that a mismatch can be localised; energy and momentum are compared too.
A few tests check the oracle on its own (symmetry of M, conservation laws, mirror symmetry,
rigid model = elastic model at zero deflection), so that it is trusted independently.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from oracle_kane import oracle_clutch_forces, oracle_energy, oracle_mass_forces, oracle_momentum

from deploy_env.physics.params import AircraftParams
from deploy_env.wind.field import wind_vector

pytestmark = pytest.mark.slow  # the reference solver (sympy/Kane): make test-fast leaves it out

N_STATES = 100
TOL_MF = 1e-9  # relative to the largest |entry| of M, resp. of f
TOL_INVARIANT = 1e-10
CASES = [("LD", False), ("LD", True), ("UD", False), ("UD", True)]
CASE_IDS = [f"{cfg}-{'rigid' if rigid else 'elastic'}" for cfg, rigid in CASES]
RIGID_INDEX = [0, 1, 2, 3, 4, 5, 8, 9]  # u1..u6, u9, u10 in the runtime's 10-vector
VARIANTS = {
    "full": {},
    "no_aero": {"aerodynamics": False},
    "no_gravity": {"gravity_on": False},
    "cg_offset": {"wing_cg_chord_offset": 0.015},  # the default wing has its cg on the hinge line
    "incidence": {"wing_incidence_deg": 4.0},  # tilted hinge axis, sweep != 120 deg
    "no_body_flow": {"body_flow_field": False},
    "no_wake_no_munk": {"crossflow_wake_velocity_ratio": 1.0, "munk_k2_minus_k1": 0.0},
}


def make_params(configuration: str, rigid: bool, **changes) -> AircraftParams:
    stiffness = math.inf if rigid else 500.0
    return AircraftParams(configuration=configuration, wing_stiffness=stiffness, **changes)


def random_state(rng: np.random.Generator, params: AircraftParams) -> np.ndarray:
    """A random finite state of realistic size (q7 = q8 = u7 = u8 = 0 for rigid wings)."""
    x = np.zeros(21)
    x[0:3] = rng.uniform(-100.0, 100.0, 3)
    quat = rng.normal(size=4)
    x[3:7] = quat / np.linalg.norm(quat)
    x[9:11] = rng.uniform(0.0, params.gamma0, 2)
    x[11] = rng.uniform(0.0, 40.0)
    x[12:14] = rng.uniform(-5.0, 5.0, 2)
    x[14:17] = rng.uniform(-3.0, 3.0, 3)
    x[19:21] = rng.uniform(-6.0, 6.0, 2)
    if not params.rigid:
        x[7:9] = rng.uniform(-0.2, 0.2, 2)
        x[17:19] = rng.uniform(-5.0, 5.0, 2)
    return x


def states_and_winds(seed: int, params: AircraftParams, n: int = N_STATES):
    rng = np.random.default_rng(seed)
    return [(random_state(rng, params), rng.uniform(-20.0, 20.0, 3)) for _ in range(n)]


@pytest.fixture(scope="module")
def dynamics():
    """The runtime module; an import error here is a failure, not a skip."""
    from deploy_env.physics import dynamics as runtime

    return runtime


def _rel_err(runtime: np.ndarray, oracle: np.ndarray) -> tuple[float, tuple]:
    diff = np.abs(runtime - oracle)
    where = np.unravel_index(np.argmax(diff), diff.shape)
    return float(diff.max() / max(np.abs(oracle).max(), 1e-300)), tuple(int(i) for i in where)


def _rigid_view(m_rt: np.ndarray, f_rt: np.ndarray):
    return m_rt[np.ix_(RIGID_INDEX, RIGID_INDEX)], f_rt[RIGID_INDEX]


# ------------------------------------------------------------------------ runtime vs oracle
@pytest.mark.parametrize("variant", list(VARIANTS))
@pytest.mark.parametrize(("configuration", "rigid"), CASES, ids=CASE_IDS)
def test_mass_matrix_and_forces(dynamics, configuration, rigid, variant):
    params = make_params(configuration, rigid, **VARIANTS[variant])
    packed = params.pack()
    seed = 1000 + 10 * CASES.index((configuration, rigid)) + list(VARIANTS).index(variant)
    worst_m = worst_f = (0.0, None, None)
    for k, (x, wind) in enumerate(states_and_winds(seed, params)):
        t = 0.1 * k
        m_rt, f_rt = dynamics.mass_matrix_and_forces(x, t, packed, wind_vector(mean=wind))
        assert m_rt.shape == (10, 10) and f_rt.shape == (10,)
        if rigid:
            m_rt, f_rt = _rigid_view(m_rt, f_rt)
        m_or, f_or = oracle_mass_forces(params, x, t, wind)
        err_m, at_m = _rel_err(m_rt, m_or)
        err_f, at_f = _rel_err(f_rt, f_or)
        if err_m > worst_m[0]:
            worst_m = (err_m, at_m, k)
        if err_f > worst_f[0]:
            worst_f = (err_f, at_f, k)
    label = "rows/cols of u1..u6, u9, u10" if rigid else "u1..u10"
    assert worst_m[0] < TOL_MF, f"M ({label}): rel. err {worst_m[0]:.3e} at {worst_m[1:]}"
    assert worst_f[0] < TOL_MF, f"f ({label}): rel. err {worst_f[0]:.3e} at {worst_f[1:]}"


@pytest.mark.parametrize("gravity_on", [True, False], ids=["gravity", "no_gravity"])
@pytest.mark.parametrize(("configuration", "rigid"), CASES, ids=CASE_IDS)
def test_energy_and_momentum(dynamics, configuration, rigid, gravity_on):
    params = make_params(configuration, rigid, gravity_on=gravity_on)
    packed = params.pack()
    seed = 2000 + 10 * CASES.index((configuration, rigid)) + int(gravity_on)
    for x, _ in states_and_winds(seed, params):
        e_or = oracle_energy(params, x)
        e_rt = dynamics.energy(x, packed)
        assert abs(e_rt - e_or) <= TOL_INVARIANT * max(abs(e_or), 1.0), (e_rt, e_or)
        p_or, h_or = oracle_momentum(params, x)
        p_rt, h_rt = dynamics.momentum(x, packed)
        assert _rel_err(np.asarray(p_rt), p_or)[0] < TOL_INVARIANT, (p_rt, p_or)
        assert _rel_err(np.asarray(h_rt), h_or)[0] < TOL_INVARIANT, (h_rt, h_or)


# ------------------------------------------------------------------------ the oracle itself
def _xdot(params: AircraftParams, x: np.ndarray) -> np.ndarray:
    """State derivative from the oracle (quaternion kinematics q' = q (0, w) / 2)."""
    m_or, f_or = oracle_mass_forces(params, x, 0.0, np.zeros(3))
    udot = np.linalg.solve(m_or, f_or)
    w, a, b, c = x[3:7]
    p, q, r = x[14:17]
    xd = np.zeros(21)
    rot = np.array(
        [
            [1 - 2 * (b * b + c * c), 2 * (a * b - w * c), 2 * (a * c + w * b)],
            [2 * (a * b + w * c), 1 - 2 * (a * a + c * c), 2 * (b * c - w * a)],
            [2 * (a * c - w * b), 2 * (b * c + w * a), 1 - 2 * (a * a + b * b)],
        ]
    )
    xd[0:3] = rot @ x[11:14]
    xd[3:7] = 0.5 * np.array(
        [
            -a * p - b * q - c * r,
            w * p + b * r - c * q,
            w * q - a * r + c * p,
            w * r + a * q - b * p,
        ]
    )
    xd[7:11] = x[17:21]
    if params.rigid:
        xd[11:17], xd[19:21] = udot[:6], udot[6:]
    else:
        xd[11:21] = udot
    return xd


@pytest.mark.parametrize(("configuration", "rigid"), CASES, ids=CASE_IDS)
def test_oracle_mass_matrix_symmetric_positive(configuration, rigid):
    params = make_params(configuration, rigid)
    for x, wind in states_and_winds(3000, params, n=20):
        m_or, _ = oracle_mass_forces(params, x, 0.0, wind)
        assert np.abs(m_or - m_or.T).max() <= 1e-14 * np.abs(m_or).max()
        assert np.linalg.eigvalsh(m_or).min() > 0.0


def _rate(func, x, xd, h=1e-4):
    """d/ds func(x + s xd) at s = 0, fourth-order central difference."""
    return (
        8.0 * (np.asarray(func(x + h * xd)) - np.asarray(func(x - h * xd)))
        - (np.asarray(func(x + 2 * h * xd)) - np.asarray(func(x - 2 * h * xd)))
    ) / (12.0 * h)


@pytest.mark.parametrize(("configuration", "rigid"), CASES, ids=CASE_IDS)
def test_oracle_conservation(configuration, rigid):
    """Without air and damping, dE/dt = 0; without gravity as well, dp/dt = dh/dt = 0."""
    conservative = make_params(configuration, rigid, aerodynamics=False, wing_damping_ratio=0.0)
    free = make_params(configuration, rigid, aerodynamics=False, gravity_on=False)
    for x, _ in states_and_winds(3100, conservative, n=10):
        m_or, f_or = oracle_mass_forces(conservative, x, 0.0, np.zeros(3))
        u = x[11:21] if not rigid else x[[11, 12, 13, 14, 15, 16, 19, 20]]
        power_scale = np.abs(u) @ np.abs(f_or) + np.abs(u) @ np.abs(m_or) @ np.abs(u)
        e_rate = _rate(lambda y: oracle_energy(conservative, y), x, _xdot(conservative, x))
        assert abs(e_rate) < 1e-9 * power_scale, (e_rate, power_scale)
        xd = _xdot(free, x)
        p, h = oracle_momentum(free, x)
        p_rate = _rate(lambda y: oracle_momentum(free, y)[0], x, xd)
        h_rate = _rate(lambda y: oracle_momentum(free, y)[1], x, xd)
        assert np.abs(p_rate).max() < 1e-9 * np.abs(p).max() * np.abs(u).max()
        assert np.abs(h_rate).max() < 1e-9 * np.abs(h).max() * np.abs(u).max()


@pytest.mark.parametrize(("configuration", "rigid"), CASES, ids=CASE_IDS)
def test_oracle_mirror_symmetry(configuration, rigid):
    """A state symmetric about the a1-a3 plane gives symmetric forces (checks the C side)."""
    params = make_params(configuration, rigid)
    rng = np.random.default_rng(3200)
    for _ in range(10):
        x = random_state(rng, params)
        theta = rng.uniform(-1.0, 1.0)
        x[3:7] = (math.cos(theta / 2), 0.0, math.sin(theta / 2), 0.0)  # pitch only
        x[10], x[8], x[20], x[18] = x[9], x[7], x[19], x[17]  # q10 = q9, q8 = q7, ...
        x[12] = x[14] = x[16] = 0.0  # u2 = u4 = u6 = 0
        wind = np.array([rng.uniform(-20, 20), 0.0, rng.uniform(-20, 20)])
        m_or, f_or = oracle_mass_forces(params, x, 0.0, wind)
        i9, i10 = (6, 7) if rigid else (8, 9)
        scale = np.abs(f_or).max()
        assert np.abs(f_or[[1, 3, 5]]).max() < 1e-12 * scale
        assert abs(f_or[i9] - f_or[i10]) < 1e-12 * scale
        assert abs(m_or[i9, i9] - m_or[i10, i10]) < 1e-12 * np.abs(m_or).max()
        if not rigid:
            assert abs(f_or[6] - f_or[7]) < 1e-12 * scale


@pytest.mark.parametrize("configuration", ["LD", "UD"])
def test_oracle_rigid_is_elastic_at_zero_deflection(configuration):
    """The two separate derivations agree where they should: q7 = q8 = u7 = u8 = 0."""
    rigid = make_params(configuration, True)
    elastic = make_params(configuration, False)
    index = [0, 1, 2, 3, 4, 5, 8, 9]
    for x, wind in states_and_winds(3300, rigid, n=10):
        m_r, f_r = oracle_mass_forces(rigid, x, 0.0, wind)
        m_e, f_e = oracle_mass_forces(elastic, x, 0.0, wind)
        assert _rel_err(m_e[np.ix_(index, index)], m_r)[0] < 1e-12
        assert _rel_err(f_e[index], f_r)[0] < 1e-12


@pytest.mark.parametrize(("configuration", "rigid"), CASES, ids=CASE_IDS)
def test_slipping_clutch_forces(configuration, rigid):
    """The slipping clutch's friction (constraints.add_clutch_friction, added to f) against the
    oracle's generalized forces of its torque pair on the two fittings and the fuselage."""
    from deploy_env.physics.constraints import TRANS_SLIP_NEG, TRANS_SLIP_POS, add_clutch_friction

    params = make_params(configuration, rigid, transmission_torque_capacity=1.7)
    packed = params.pack()
    idx = RIGID_INDEX if rigid else list(range(10))
    for k, (x, _) in enumerate(
        states_and_winds(3000 + CASES.index((configuration, rigid)), params)
    ):
        if k >= 20:
            break
        for state, slip in ((TRANS_SLIP_POS, 1.0), (TRANS_SLIP_NEG, -1.0)):
            f = np.zeros(10)
            add_clutch_friction(np.array([0, 0, state], np.int64), packed, f)
            f_or = oracle_clutch_forces(params, x, slip)
            assert np.max(np.abs(f[idx] - f_or)) < 1e-12 * np.max(np.abs(f_or))
            assert np.max(np.abs(f_or)) > 1.0  # T_k = 1.36 N m acts on the hinges


# ------------------------------------------------------------------------ impulses (Eq. 14)
@pytest.mark.parametrize("configuration", ["LD", "UD"])
@pytest.mark.parametrize("seating", [True, False], ids=["seated", "hinge_only"])
def test_lock_impulse_against_oracle_mass_matrix(configuration, seating):
    """The engine's lock of an elastic wing B, u+ and I_B = sum_s m_9s (u_s+ - u_s-) (Eq. 14),
    against the projection u+ = C (C^T M C)^-1 C^T M u- formed with the oracle's M: C keeps
    u1..u6, u8, u10 and, unless the wing is seated (MODEL.md, stiff-wing locks), u7."""
    from deploy_env.physics.constraints import FREE
    from deploy_env.physics.integrator import METRIC, apply_event, new_metrics

    params = make_params(configuration, False, wing_seating=seating)
    packed = params.pack()
    keep = [0, 1, 2, 3, 4, 5, 7, 9] if seating else [0, 1, 2, 3, 4, 5, 6, 7, 9]
    for x, wind in states_and_winds(3400 + int(seating), params, n=10):
        x[9] = params.gamma0
        x[19] = abs(x[19]) + 1.0  # B arrives at its lock
        u_minus = x[11:21].copy()
        m_or, _ = oracle_mass_forces(params, x, 0.0, wind)
        c = np.eye(10)[:, keep]
        u_plus = c @ np.linalg.solve(c.T @ m_or @ c, c.T @ m_or @ u_minus)
        impulse = m_or @ (u_plus - u_minus)
        met = new_metrics()
        mode = np.array([FREE, FREE, 0], np.int64)
        apply_event(0, x, 0.0, packed, wind_vector(mean=wind), mode, False, met)
        assert x[19] == 0.0 and (x[17] == 0.0) == seating
        assert _rel_err(x[11:21], u_plus)[0] < 1e-9
        assert abs(met[METRIC.I_B] - impulse[8]) <= 1e-9 * abs(impulse[8])
        assert np.abs(impulse[:6]).max() <= 1e-9 * np.abs(impulse).max()  # internal: A on B
