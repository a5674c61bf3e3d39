"""The observation contract: one table per observation set, from which everything else comes.

Each row is ``(name, quantity, unit, scale, meaning)``: the observation is ``quantity / scale``
(``scale`` a number, or ``"gamma0"`` / ``"deadline"``, taken from the task).  From these rows
come the named indices ``OBS.<NAME>`` (through :func:`deploy_env.layout.packed_layout`; the
compiled kernel :func:`observe_one` writes ``o[OBS.HINGE_ANGLE_B]``, never a literal index),
the legacy ``OBS_SENSORS`` / ``OBS_PRIVILEGED`` triples, the markdown table of the env's
docstring and of the README (:func:`observation_markdown`; ``tests/test_env.py`` checks that
the docstring has it verbatim) and :func:`observation_set_of_size`.

"avionics" extends "sensors" with its own rows (``AVIONICS_ROWS``, indices ``AVI.<NAME>`` from
13 on, beside the privileged ones): the air data of a nose probe, the transmission's torque
sensor and an accelerometer, with additive white Gaussian noise of the levels in
``NOISE_ROWS`` (each with its source; docs/MODEL.md, "Avionics observation").

Adding an observation set: add its rows below (a new set extends an existing one at the end, so
the indices of the shorter sets stay valid), name it in ``OBSERVATION_SETS``, write its entries
in :func:`observe_one`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from deploy_env.layout import packed_layout
from deploy_env.physics.constraints import LOCK, MODE_ENGAGED, accelerations_and_torque
from deploy_env.physics.kinematics import dcm_from_quaternion, euler_321
from deploy_env.physics.local import local_array, local_matrix
from deploy_env.physics.params import PARAM
from deploy_env.physics.state import NU, SPEED, STATE
from deploy_env.wind.field import wind_at

__all__ = [
    "OBS",
    "OBS_BOUND",
    "SENSOR_ROWS",
    "PRIVILEGED_ROWS",
    "AVIONICS_ROWS",
    "AVI",
    "NOISE_ROWS",
    "noise_std",
    "avionics_readings",
    "OBSERVATION_SETS",
    "OBS_SENSORS",
    "OBS_PRIVILEGED",
    "observation_names",
    "observation_set_of_size",
    "MIRROR_SIGN_CHANGES",
    "mirror_image",
    "observation_markdown",
    "observe_one",
]

OBS_BOUND = 10.0  # every observation component lies in [-10, 10]; beyond it the episode ends

# (name, quantity, unit of the quantity, scale, meaning); observation = quantity / scale
SENSOR_ROWS = (
    ("hinge_angle_B", "q9", "rad", "gamma0", "hinge angle of wing B over the lock angle"),
    ("hinge_angle_C", "q10", "rad", "gamma0", "hinge angle of wing C over the lock angle"),
    ("hinge_rate_B", "u9", "rad/s", 20.0, "hinge rate of wing B"),
    ("hinge_rate_C", "u10", "rad/s", 20.0, "hinge rate of wing C"),
    ("roll_rate", "u4", "rad/s", 20.0, "body rate p about a1"),
    ("pitch_rate", "u5", "rad/s", 20.0, "body rate q about a2"),
    ("yaw_rate", "u6", "rad/s", 20.0, "body rate r about a3"),
    ("roll", "phi", "rad", math.pi, "3-2-1 roll of the fuselage"),
    ("pitch", "theta", "rad", math.pi / 2, "3-2-1 pitch of the fuselage"),
    ("transmission_engaged", "0 or 1", "-", 1.0, "the transmission couples the wings"),
    ("locked_B", "0 or 1", "-", 1.0, "wing B has locked"),
    ("locked_C", "0 or 1", "-", 1.0, "wing C has locked"),
    ("time", "t", "s", "deadline", "time since launch over the deadline"),
)
PRIVILEGED_ROWS = (
    ("wind_north", "w . n1", "m/s", 20.0, "air velocity at the aircraft in N, north"),
    ("wind_east", "w . n2", "m/s", 20.0, "air velocity at the aircraft in N, east"),
    ("wind_down", "w . n3", "m/s", 20.0, "air velocity at the aircraft in N, down"),
    ("airspeed_a1", "(v - w) . a1", "m/s", 40.0, "airspeed vector in A, along a1"),
    ("airspeed_a2", "(v - w) . a2", "m/s", 40.0, "airspeed vector in A, along a2"),
    ("airspeed_a3", "(v - w) . a3", "m/s", 40.0, "airspeed vector in A, along a3"),
    ("quat_w", "q_w", "-", 1.0, "attitude quaternion of A in N, scalar part"),
    ("quat_x", "q_x", "-", 1.0, "attitude quaternion, x"),
    ("quat_y", "q_y", "-", 1.0, "attitude quaternion, y"),
    ("quat_z", "q_z", "-", 1.0, "attitude quaternion, z"),
    ("elastic_B", "q7", "rad", 0.5, "flapwise elastic angle of wing B"),
    ("elastic_C", "q8", "rad", 0.5, "flapwise elastic angle of wing C"),
    ("elastic_rate_B", "u7", "rad/s", 50.0, "flapwise elastic rate of wing B"),
    ("elastic_rate_C", "u8", "rad/s", 50.0, "flapwise elastic rate of wing C"),
)
G0 = 9.80665  # m/s^2, standard gravity: the accelerometer's scale is 2 g
PROBE = "nose probe at a1 = fuselage_length / 2 from A*"
# A: a1 forward along the fuselage (the note's longitudinal axis), a2 to starboard (wing B's
# side), a3 down; V = airspeed vector at the probe in A, V = (v + omega x r_probe) - w
AVIONICS_ROWS = (
    ("airspeed", "abs(V)", "m/s", 40.0, f"true airspeed at the {PROBE}"),
    ("alpha", "atan2(V . a3, V . a1)", "rad", math.pi, "angle of attack of the fuselage"),
    ("beta", "asin(V . a2 / abs(V))", "rad", math.pi / 2, "sideslip angle of the fuselage"),
    ("transmission_torque", "T", "N m", 5.0, "torque of the transmission on hinge B (C: -T)"),
    ("accel_a1", "(a - g) . a1", "m/s^2", 2 * G0, "specific force at A*, along a1"),
    ("accel_a2", "(a - g) . a2", "m/s^2", 2 * G0, "specific force at A*, along a2"),
    ("accel_a3", "(a - g) . a3", "m/s^2", 2 * G0, "specific force at A*, along a3"),
)
OBSERVATION_SETS = {
    "sensors": SENSOR_ROWS,  # what on-board sensors give
    "privileged": SENSOR_ROWS + PRIVILEGED_ROWS,  # plus the wind, airspeed, attitude, elasticity
    "avionics": SENSOR_ROWS + AVIONICS_ROWS,  # plus air data, transmission torque, accelerometer
}
_ALL_ROWS = OBSERVATION_SETS["privileged"]
OBS, OBS_DIM_MAX = packed_layout(
    "OBS", [(name.upper(), 1, unit, meaning) for name, _, unit, _, meaning in _ALL_ROWS]
)
# the avionics rows: indices in the "avionics" observation (after the sensors rows)
_AVI, _ = packed_layout(
    "AVI", [(name.upper(), 1, unit, meaning) for name, _, unit, _, meaning in AVIONICS_ROWS]
)
AVI = type(_AVI)(*(len(SENSOR_ROWS) + i for i in _AVI))
# numeric scales (1.0 for the task-dependent ones, which observe_one divides by itself)
SCALE = type(OBS)(*(s if isinstance(s, float) else 1.0 for _, _, _, s, _ in _ALL_ROWS))
SCALE_AVI = type(AVI)(*(s for _, _, _, s, _ in AVIONICS_ROWS))

# Noise of the "avionics" set (docs/MODEL.md, "Avionics observation"): (row, sigma of the
# quantity at control_dt = 5 ms, how sigma follows control_dt, source).  A white noise density
# N is sampled behind an anti-aliasing filter at the Nyquist frequency 1 / (2 control_dt):
# sigma = N sqrt(1 / (2 control_dt)).  Roll, pitch (an attitude estimator's output, whose error
# is a slowly varying bias, not white: not modelled), the switches and the time are exact.
_ENC = math.radians(0.06)  # rad rms, ams AS5048A 14-bit magnetic encoder, sensor output noise
_GYRO = math.radians(0.014)  # rad/s/sqrt(Hz), Bosch BMG160 gyroscope noise density
_ACC = 120e-6 * G0  # m/s^2/sqrt(Hz), Bosch BMA280 accelerometer noise density (120 ug/sqrt(Hz))
_ENCODER = "ams AS5048A datasheet: sensor output noise 0.06 deg rms (14 bit)"
_RATE = "two AS5048A readings one control interval apart: sqrt(2) 0.06 deg / control_dt"
_GYRO_SRC = "Bosch BMG160 (BMI055 class): 0.014 deg/s/sqrt(Hz) x sqrt(1 / (2 control_dt))"
_ACC_SRC = "Bosch BMA280 (BMI055 class): 120 ug/sqrt(Hz) x sqrt(1 / (2 control_dt))"
_PROBE_SRC = (
    "9 g multihole probe, wind-tunnel MAE 0.44 m/s, 0.16 deg (Stuber et al. 2025, "
    "arXiv:2505.03331), about doubled for flight outside its 3-27 m/s, +-35 deg calibration"
)
_TORQUE_SRC = "1 % of a +-5 N m strain-gauge torque cell's range (an assumed total error)"
NOISE_ROWS = (
    ("hinge_angle_B", _ENC, "fixed", _ENCODER),
    ("hinge_angle_C", _ENC, "fixed", _ENCODER),
    ("hinge_rate_B", math.sqrt(2.0) * _ENC / 0.005, "1 / control_dt", _RATE),
    ("hinge_rate_C", math.sqrt(2.0) * _ENC / 0.005, "1 / control_dt", _RATE),
    ("roll_rate", _GYRO * 10.0, "sqrt(1 / control_dt)", _GYRO_SRC),
    ("pitch_rate", _GYRO * 10.0, "sqrt(1 / control_dt)", _GYRO_SRC),
    ("yaw_rate", _GYRO * 10.0, "sqrt(1 / control_dt)", _GYRO_SRC),
    ("airspeed", 1.0, "fixed", _PROBE_SRC),
    ("alpha", math.radians(0.5), "fixed", _PROBE_SRC),
    ("beta", math.radians(0.5), "fixed", _PROBE_SRC),
    ("transmission_torque", 0.05, "fixed", _TORQUE_SRC),
    ("accel_a1", _ACC * 10.0, "sqrt(1 / control_dt)", _ACC_SRC),
    ("accel_a2", _ACC * 10.0, "sqrt(1 / control_dt)", _ACC_SRC),
    ("accel_a3", _ACC * 10.0, "sqrt(1 / control_dt)", _ACC_SRC),
)
_AVIONICS_NAMES = tuple(r[0] for r in OBSERVATION_SETS["avionics"])
# the observation indices that carry noise, in the order of NOISE_ROWS
NOISY = np.array([_AVIONICS_NAMES.index(r[0]) for r in NOISE_ROWS], dtype=np.int64)


def noise_std(control_dt: float, gamma0: float, scale: float = 1.0) -> np.ndarray:
    """The noise sigma of each row of ``NOISE_ROWS`` in observation units (quantity / scale)
    at ``control_dt`` (s) and lock angle ``gamma0`` (rad), times ``scale`` (``sensor_noise``)."""
    rows = {r[0]: r for r in OBSERVATION_SETS["avionics"]}
    ratio = 0.005 / control_dt
    out = np.empty(len(NOISE_ROWS))
    for k, (name, sigma, law, _) in enumerate(NOISE_ROWS):
        sigma *= {"fixed": 1.0, "1 / control_dt": ratio}.get(law, math.sqrt(ratio))
        value_scale = rows[name][3]
        out[k] = scale * sigma / (gamma0 if value_scale == "gamma0" else value_scale)
    return out


def _scale_text(scale) -> str:
    if isinstance(scale, str):
        return scale
    for value, text in ((math.pi, "pi"), (math.pi / 2, "(pi/2)")):
        if scale == value:
            return text
    return f"{scale:g}"


def _value_text(row) -> str:
    _, quantity, _, scale, _ = row
    return quantity if scale == 1.0 else f"{quantity} / {_scale_text(scale)}"


# (name, value, unit) triples, as the env module has long exported them
OBS_SENSORS = tuple((r[0], _value_text(r), r[2]) for r in SENSOR_ROWS)
OBS_PRIVILEGED = tuple((r[0], _value_text(r), r[2]) for r in PRIVILEGED_ROWS)


def observation_names(observation: str) -> tuple[str, ...]:
    """The names of the entries of an observation set, in order."""
    if observation not in OBSERVATION_SETS:
        raise ValueError(
            f"observation must be one of {list(OBSERVATION_SETS)}, got {observation!r}"
        )
    return tuple(r[0] for r in OBSERVATION_SETS[observation])


# The mirror image of a deployment in the a1-a3 plane (y -> -y: a sidewind from the other
# side; the aircraft and the launch are symmetric, tests/test_physics.py checks the states):
# wings B and C exchange their entries, and these change sign: the roll and the a1, a3
# components of the body rate (p, r: an axial vector's), every a2 / east component (the wind,
# the airspeed, the specific force), the sideslip, the quaternion's x and z, and the
# transmission's torque on hinge B (which becomes its torque on hinge C, -T).
MIRROR_SIGN_CHANGES = frozenset(
    ("roll_rate", "yaw_rate", "roll", "wind_east", "airspeed_a2", "quat_x", "quat_z")
    + ("beta", "transmission_torque", "accel_a2")
)


def mirror_image(observation: str) -> tuple[np.ndarray, np.ndarray]:
    """``(index, sign)`` with ``obs[..., index] * sign`` the observation of the mirror-image
    deployment (B and C exchanged, :data:`MIRROR_SIGN_CHANGES` negated); an involution."""
    names = observation_names(observation)
    where = {n: i for i, n in enumerate(names)}
    other = {"_B": "_C", "_C": "_B"}
    index = [where[n[:-2] + other[n[-2:]]] if n[-2:] in other else i for i, n in enumerate(names)]
    sign = [-1.0 if n in MIRROR_SIGN_CHANGES else 1.0 for n in names]
    return np.array(index, dtype=np.int64), np.array(sign, dtype=np.float32)


def observation_sets_by_size() -> dict[int, str]:
    """Observation size -> the name of the observation set of that size."""
    return {len(rows): name for name, rows in OBSERVATION_SETS.items()}


def observation_set_of_size(n) -> str:
    """The name of the observation set with ``n`` entries (13: "sensors", 20: "avionics",
    27: "privileged")."""
    sizes = observation_sets_by_size()
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or int(n) not in sizes:
        raise ValueError(f"observation size must be one of {sorted(sizes)}, got {n!r}")
    return sizes[int(n)]


def observation_markdown(sets=None, noise_table: bool = True) -> str:
    """The observation table (the rows of ``sets``, default every set; idx is the index in the
    set the row belongs to, after the "sensors" rows) and, with ``noise_table``, the avionics
    noise table, as markdown.

    ``unit`` is the unit of the quantity (and of its scale): the observation is a pure number.
    """
    sets = tuple(OBSERVATION_SETS) if sets is None else tuple(sets)
    noise = {r[0]: r for r in NOISE_ROWS}
    lines = [
        "| idx | name | value | unit | set | noise sigma (avionics) | meaning |",
        "|---:|---|---|---|---|---|---|",
    ]
    listed = set()
    for set_name, rows in OBSERVATION_SETS.items():
        if set_name not in sets:
            continue
        for i, row in enumerate(rows):
            if row[0] in listed:
                continue
            listed.add(row[0])
            sigma = f"{noise[row[0]][1]:.3g} {row[2]}" if row[0] in noise else "-"
            lines.append(
                f"| {i} | `{row[0]}` | {_value_text(row)} | {row[2]} | {set_name} | {sigma} "
                f"| {row[4]} |"
            )
    if not noise_table:
        return "\n".join(lines)
    lines += ["", "| noisy row | sigma at control_dt = 5 ms | with control_dt | source |"]
    lines.append("|---|---|---|---|")
    units = {r[0]: r[2] for r in _AVIONICS_ALL}
    for name, sigma, law, source in NOISE_ROWS:
        lines.append(f"| `{name}` | {sigma:.3g} {units[name]} | {law} | {source} |")
    return "\n".join(lines)


_AVIONICS_ALL = OBSERVATION_SETS["avionics"]


@njit(cache=True)
def observe_one(x, mode, t, P, W, deadline, privileged, avionics, noise, o, cache=None):
    """Observation of one deployment into ``o`` (the rows above, in order); ``avionics``: the
    avionics rows, plus ``noise`` (NOISE_ROWS, observation units) on the noisy rows.
    ``cache``: the deployment's assembly cache (physics/cache.py), for the accelerations."""
    gamma0 = P[PARAM.GAMMA0]
    o[OBS.HINGE_ANGLE_B] = x[STATE.Q9] / gamma0
    o[OBS.HINGE_ANGLE_C] = x[STATE.Q9 + 1] / gamma0
    o[OBS.HINGE_RATE_B] = x[STATE.U + SPEED.U9] / SCALE.HINGE_RATE_B
    o[OBS.HINGE_RATE_C] = x[STATE.U + SPEED.U9 + 1] / SCALE.HINGE_RATE_C
    o[OBS.ROLL_RATE] = x[STATE.U + SPEED.W] / SCALE.ROLL_RATE
    o[OBS.PITCH_RATE] = x[STATE.U + SPEED.W + 1] / SCALE.PITCH_RATE
    o[OBS.YAW_RATE] = x[STATE.U + SPEED.W + 2] / SCALE.YAW_RATE
    roll, pitch, _ = euler_321(x)
    o[OBS.ROLL] = roll / SCALE.ROLL
    o[OBS.PITCH] = pitch / SCALE.PITCH
    o[OBS.TRANSMISSION_ENGAGED] = 1.0 if mode[MODE_ENGAGED] != 0 else 0.0
    o[OBS.LOCKED_B] = 1.0 if mode[0] == LOCK else 0.0
    o[OBS.LOCKED_C] = 1.0 if mode[1] == LOCK else 0.0
    o[OBS.TIME] = t / deadline
    if privileged:
        wN = local_array(3)
        wind_at(W, t, x[STATE.POS], wN)
        C = local_matrix(3, 3)
        dcm_from_quaternion(x, C)  # C_NA; the air velocity in A is C_NA^T wN
        for j in range(3):
            o[OBS.WIND_NORTH + j] = wN[j] / SCALE.WIND_NORTH
            wa = C[0, j] * wN[0] + C[1, j] * wN[1] + C[2, j] * wN[2]
            o[OBS.AIRSPEED_A1 + j] = (x[STATE.U + SPEED.V + j] - wa) / SCALE.AIRSPEED_A1
        for j in range(4):
            o[OBS.QUAT_W + j] = x[STATE.QUAT + j]
        o[OBS.ELASTIC_B] = x[STATE.Q7] / SCALE.ELASTIC_B
        o[OBS.ELASTIC_C] = x[STATE.Q7 + 1] / SCALE.ELASTIC_C
        o[OBS.ELASTIC_RATE_B] = x[STATE.U + SPEED.U7] / SCALE.ELASTIC_RATE_B
        o[OBS.ELASTIC_RATE_C] = x[STATE.U + SPEED.U7 + 1] / SCALE.ELASTIC_RATE_C
    if avionics:
        r = local_array(7)
        avionics_quantities(x, mode, t, P, W, r, cache)
        for j in range(7):
            o[AVI.AIRSPEED + j] = r[j] / SCALE_AVI[j]
        for j in range(NOISY.shape[0]):
            o[NOISY[j]] += noise[j]


@njit(cache=True)
def avionics_quantities(x, mode, t, P, W, r, cache=None):
    """The avionics rows' quantities (noise-free, SI) into r (7): airspeed, alpha, beta at the
    nose probe, the transmission's torque on hinge B, the specific force at A* in A.

    The accelerations are those of the integrator, u' = (C^T M C)^-1 C^T f in the current mode
    (constraints.accelerations_and_torque, one assembly of M and f for both); the acceleration
    of A* in A is v' + omega x v (v, omega: u1..u3, u4..u6), the specific force a - g."""
    C = local_matrix(3, 3)
    dcm_from_quaternion(x, C)
    v = x[STATE.U + SPEED.V : STATE.U + SPEED.V + 3]
    w = x[STATE.U + SPEED.W : STATE.U + SPEED.W + 3]
    # air data: V = v + omega x r_probe - w at the probe, r_probe = (l/2, 0, 0) in A
    lp = 0.5 * P[PARAM.FLEN]
    wN = local_array(3)
    wind_at(W, t, x[STATE.POS] + C[0, 0] * lp, wN)
    V = local_array(3)
    for j in range(3):
        V[j] = v[j] - (C[0, j] * wN[0] + C[1, j] * wN[1] + C[2, j] * wN[2])
    V[1] += w[2] * lp
    V[2] -= w[1] * lp
    speed = math.sqrt(V[0] * V[0] + V[1] * V[1] + V[2] * V[2])
    r[0] = speed
    r[1] = math.atan2(V[2], V[0])
    r[2] = math.asin(max(-1.0, min(1.0, V[1] / speed))) if speed > 0.0 else 0.0
    # the transmission's torque and the accelerations (the integrator's, in this mode)
    udot = local_array(NU)
    r[3] = accelerations_and_torque(x, t, P, W, mode, P[PARAM.RIGID] > 0.5, udot, cache)
    g = P[PARAM.G] * P[PARAM.GRAV_ON]
    r[4] = udot[SPEED.V] + w[1] * v[2] - w[2] * v[1] - C[2, 0] * g
    r[5] = udot[SPEED.V + 1] + w[2] * v[0] - w[0] * v[2] - C[2, 1] * g
    r[6] = udot[SPEED.V + 2] + w[0] * v[1] - w[1] * v[0] - C[2, 2] * g


def avionics_readings(x, mode, t, P, W) -> dict:
    """The avionics quantities of one state, noise-free and in SI units (for tests and
    analysis): airspeed (m/s), alpha, beta (rad), transmission_torque (N m), accel (3,)."""
    r = np.empty(7)
    avionics_quantities(
        np.ascontiguousarray(x, dtype=float),
        np.ascontiguousarray(mode, dtype=np.int64),
        float(t),
        np.ascontiguousarray(P, dtype=float),
        np.ascontiguousarray(W, dtype=float),
        r,
    )
    keys = ("airspeed", "alpha", "beta", "transmission_torque")
    return dict(zip(keys, r[:4].tolist(), strict=True)) | {"accel": r[4:].copy()}
