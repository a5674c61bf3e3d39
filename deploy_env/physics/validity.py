"""The physical validity check of an integrated state: is it a state the aircraft can be in?

One check for every path (``simulate``, the env batch): :func:`validity_bounds` derives, once
per deployment, bounds of the physically possible from the parameters, the launch state and
the fastest air the deployment meets; the compiled :func:`state_is_physical` tests a state and
its metrics against them after every integration segment.  A state that fails (a diverged
integrator, an impulse no wing could carry) ends the deployment as a failure, never a success.
docs/MODEL.md, "Physical validity of the state", gives the derivation; in short:

* airspeed: ``V(t) = V_ref + g t``, ``V_ref`` the launch speed plus twice the fastest wind (the
  air's forces pull the aircraft toward the wind's velocity, never beyond) plus 1 m/s; gravity
  adds at most g t.  Speed ``|v| <= V(t)``.
* energy of the motion relative to the mass centre: ``E(t) = E_0 + (1/2) M V(t)^2``.  ``E_0``:
  the launch state's internal energy (elastic, hinge and body rates) plus the work of both
  deployment springs over the whole sweep 0..gamma0; the air can turn at most the aircraft's
  kinetic energy relative to it, (1/2) M V^2 (M the total mass; 0 without aerodynamics), into
  rotation and relative motion (its quasi-steady forces oppose the local relative velocity).
* body rates ``|omega| <= sqrt(2 E / I_A,min)`` (the fuselage's smallest principal inertia).
* hinge rates ``|u9|, |u10| <= sqrt(2 E_0 / I_lambda) + AIR_RATE V(t) / R + |omega|max``: the
  springs' energy on the wing's central inertia about the hinge axis; the air drives a hinge no
  faster than ``AIR_RATE V / R``, R the reach of the wing from the hinge axis (1.56: the rate at
  which the outer strips' braking cancels the inner strips' drive in a uniform normal flow, a
  root of int_0^1 t (1 - x t)|1 - x t| dt = 0; twice that for the fuselage's potential flow,
  which doubles the speed at its flank); and the body turning under a wing that keeps its own.
* elastic rates ``|u7|, |u8| <= sqrt(2 E / I_root)``; elastic angles ``|q7|, |q8| <= pi / 2``
  (a flapwise bend of 90 degrees is no longer a wing).
* hinge angles in ``[-ANGLE_TOL, gamma0 + ANGLE_TOL]``: the fold-back stop and the lock are
  plastic stops located to 1e-12 s.
* lock impulses ``|I_B|, |I_C| <= 2 I_hinge (u_hinge,max + omega_max)``: the angular momentum
  about the hinge axis both wings can have (a rigid transmission stops both at one lock),
  I_hinge the wing's inertia about the hinge axis through the hinge point.

Every rate and speed bound is multiplied by ``SAFETY``: the check is for states no motion of the
aircraft can reach, not an accuracy test.  Energy growing without work is not checked: the
body's Munk moment, its potential flow at the wings, gusts and turbulence can feed the motion,
and the metrics do not account the air's work, so no clean criterion separates a diverging
integrator from the air's work; the energy bounds above cap the growth instead.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from deploy_env.layout import packed_layout
from deploy_env.physics.params import PARAM
from deploy_env.physics.state import SPEED, STATE
from deploy_env.wind.field import WIND

__all__ = [
    "VB",
    "VB_ROWS",
    "NVB",
    "REASONS",
    "SAFETY",
    "ANGLE_TOL",
    "AIR_RATE",
    "validity_bounds",
    "launch_bounds",
    "with_wind",
    "bounds_in_wind",
    "state_is_physical",
    "invalid_reason",
    "wind_speed_bound",
    "impulse_bound",
    "rate_bounds",
]

SAFETY = 2.0  # every rate and speed bound times this
ANGLE_TOL = 0.01  # rad, hinge angles beyond the stops (located events stay within 1e-9 rad)
AIR_RATE = 2.0 * 1.56  # the air drives a hinge to at most AIR_RATE V / R (see above)

VB_ROWS = (
    ("E0", 1, "J", "launch state's internal energy plus both springs' work over 0..gamma0"),
    ("M_AIR", 1, "kg", "total mass (0 without aerodynamics): E = E0 + M_AIR V^2 / 2"),
    ("V_REF", 1, "m/s", "launch speed plus twice the fastest wind, plus 1 m/s"),
    ("G", 1, "m/s^2", "gravity (0 if off): the speed it can add per second"),
    ("REACH", 1, "m", "farthest point of the wing from the hinge axis"),
    ("I_LAMBDA", 1, "kg m^2", "wing's central inertia about the hinge axis"),
    ("I_HINGE", 1, "kg m^2", "wing's inertia about the hinge axis through the hinge point"),
    ("I_BODY", 1, "kg m^2", "fuselage's smallest principal inertia"),
    ("I_ROOT", 1, "kg m^2", "wing's inertia about its root chord (0: rigid wings)"),
    ("GAMMA0", 1, "rad", "lock angle"),
)
VB, NVB = packed_layout("VB", VB_ROWS)

# the reason of a failed check: state_is_physical returns its index + 1 (0: physical)
REASONS = (
    "non-finite state or metric",
    "hinge angle beyond its stops",
    "hinge rate beyond the energy bound",
    "body rate beyond the energy bound",
    "elastic angle beyond pi/2",
    "elastic rate beyond the energy bound",
    "speed beyond the airspeed bound",
    "lock impulse beyond the angular momentum bound",
)


def wind_speed_bound(W: np.ndarray) -> float:
    """An upper bound of the wind speed (m/s) of a packed wind vector (wind/field.py): the
    mean's, plus the gust's peak, plus the fastest turbulence sample."""
    W = np.asarray(W, dtype=float)
    mean = W[WIND.MEAN : WIND.MEAN + 3]
    speed = math.sqrt(mean.dot(mean))  # np.linalg.norm of a vector, for less Python
    if W[WIND.GUST_DM] > 0.0:
        peak = W[WIND.GUST : WIND.GUST + 3]
        speed += math.sqrt(peak.dot(peak))
    n = int(W[WIND.TURB_N])
    if n > 0 and W[WIND.TURB_DT] > 0.0:
        samples = W[WIND.TURB : WIND.TURB + 3 * n].reshape(n, 3)
        speed += float(np.max(np.linalg.norm(samples, axis=1)))
    return speed


def _spring_work(t0: float, kt: float, gamma0: float) -> float:
    """J, the work of one deployment spring's positive torque T0 - kT q over q in 0..gamma0."""
    q_end = gamma0 if kt * gamma0 <= t0 else t0 / kt
    return t0 * q_end - 0.5 * kt * q_end * q_end


@functools.lru_cache(maxsize=64)
def _inertia_bounds(params) -> tuple[float, float, float, float, float]:
    """(I about the hinge axis through the wing's cg, I about the hinge, the plate's reach from
    the hinge axis, the fuselage's smallest inertia, the elastic root inertia) of ``params``:
    they depend on the parameters only, so a batch's resets compute them once."""
    P = params.pack()
    lam_a = P[PARAM.LAM : PARAM.LAM + 3]
    stowed = P[PARAM.STOWED : PARAM.STOWED + 9].reshape(3, 3)  # columns b1 b2 b3 in A
    lam_b = stowed.T @ lam_a  # the hinge axis in B (fixed in A and in B)
    iw = np.asarray(params.wing_inertia)
    i_lambda = float(lam_b @ (iw * lam_b))
    s, c, e = params.wing_semispan, params.wing_chord, params.wing_cg_chord_offset
    r_cg = np.array([s / 2, e, 0.0])
    d2 = float(r_cg @ r_cg - (r_cg @ lam_b) ** 2)
    i_hinge = i_lambda + params.wing_mass * d2
    reach = 0.0  # the plate's corners: span 0..s along b1, chord e -+ c/2 along b2
    for y in (0.0, s):
        for z in (e - c / 2, e + c / 2):
            r = np.array([y, z, 0.0])
            reach = max(reach, math.sqrt(max(0.0, float(r @ r - (r @ lam_b) ** 2))))
    i_body = float(min(params.fuselage_inertia))
    i_root = 0.0 if params.rigid else params.wing_root_inertia
    return i_lambda, i_hinge, reach, i_body, i_root


def validity_bounds(params, x0: np.ndarray, wind_speed: float) -> np.ndarray:
    """The bounds vector (``VB_ROWS``) of a deployment of ``params`` (AircraftParams) from the
    launch state ``x0`` in winds no faster than ``wind_speed`` m/s:
    ``with_wind(launch_bounds(params, x0), wind_speed)``."""
    return with_wind(launch_bounds(params, x0), wind_speed)


def with_wind(launch: np.ndarray, wind_speed: float) -> np.ndarray:
    """The bounds vector of a deployment in winds no faster than ``wind_speed`` m/s, from its
    ``launch_bounds`` (not changed): only the reference airspeed depends on the wind."""
    B = np.empty(NVB)
    bounds_in_wind(np.asarray(launch, dtype=float), float(wind_speed), B)
    return B


@njit(cache=True, inline="always")
def bounds_in_wind(launch, wind_speed, out):
    """:func:`with_wind` into ``out`` (compiled: a batch's reset writes its row with it)."""
    out[:] = launch
    out[VB.V_REF] = launch[VB.V_REF] + 2.0 * wind_speed + 1.0


def launch_bounds(params, x0: np.ndarray) -> np.ndarray:
    """The bounds vector of a deployment of ``params`` from the launch state ``x0`` before the
    wind enters: ``V_REF`` holds the launch speed alone (``with_wind`` adds the wind's part).
    It depends on the parameters and the launch state only, so a batch's resets reuse it."""
    i_lambda, i_hinge, reach, i_body, i_root = _inertia_bounds(params)
    gamma0 = params.gamma0
    # the launch state's internal energy: elastic, hinge, elastic-rate and body-rate parts
    x0 = np.asarray(x0, dtype=float)
    u = x0[STATE.U : STATE.U + 10]
    e0 = (
        0.5
        * max(params.fuselage_inertia)
        * float(u[SPEED.W : SPEED.W + 3] @ u[SPEED.W : SPEED.W + 3])
    )
    e0 += 0.5 * i_hinge * float(u[SPEED.U9] ** 2 + u[SPEED.U9 + 1] ** 2)
    if not params.rigid:
        q7 = x0[STATE.Q7 : STATE.Q7 + 2]
        e0 += 0.5 * params.wing_stiffness * float(q7 @ q7)
        e0 += 0.5 * i_root * float(u[SPEED.U7] ** 2 + u[SPEED.U7 + 1] ** 2)
    e0 += 2.0 * _spring_work(params.spring_preload, params.spring_rate, gamma0)
    air = params.aerodynamics and params.air_density > 0.0
    v0 = float(np.linalg.norm(x0[STATE.U + SPEED.V : STATE.U + SPEED.V + 3]))
    B = np.empty(NVB)
    B[VB.E0] = e0
    B[VB.M_AIR] = params.total_mass if air else 0.0
    B[VB.V_REF] = v0
    B[VB.G] = params.gravity if params.gravity_on else 0.0
    B[VB.REACH] = reach
    B[VB.I_LAMBDA] = i_lambda
    B[VB.I_HINGE] = i_hinge
    B[VB.I_BODY] = i_body
    B[VB.I_ROOT] = i_root
    B[VB.GAMMA0] = gamma0
    return B


@njit(cache=True)
def rate_bounds(t, B):
    """(hinge rate, body rate, elastic rate, speed) bounds at time t, SAFETY included."""
    v = B[VB.V_REF] + B[VB.G] * max(t, 0.0)
    energy = B[VB.E0] + 0.5 * B[VB.M_AIR] * v * v
    body = SAFETY * math.sqrt(2.0 * energy / B[VB.I_BODY])
    hinge = math.sqrt(2.0 * B[VB.E0] / B[VB.I_LAMBDA])
    if B[VB.M_AIR] > 0.0:
        hinge += AIR_RATE * v / B[VB.REACH]
    hinge = SAFETY * hinge + body
    elastic = SAFETY * math.sqrt(2.0 * energy / B[VB.I_ROOT]) if B[VB.I_ROOT] > 0.0 else 0.0
    return hinge, body, elastic, SAFETY * v


@njit(cache=True)
def state_is_physical(x, met, t, B, i_b, i_c):
    """0 if the state ``x`` at time ``t`` with the lock impulses ``met[i_b]``, ``met[i_c]`` is
    physically possible under the bounds ``B`` (``validity_bounds``), else 1 + the index in
    ``REASONS`` of the first check that fails."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return 1
    for i in range(met.shape[0]):
        if not math.isfinite(met[i]):
            return 1
    if not math.isfinite(t):
        return 1
    gamma0 = B[VB.GAMMA0]
    for w in range(2):
        q = x[STATE.Q9 + w]
        if q < -ANGLE_TOL or q > gamma0 + ANGLE_TOL:
            return 2
    hinge, body, elastic, speed = rate_bounds(t, B)
    for w in range(2):
        if abs(x[STATE.U + SPEED.U9 + w]) > hinge:
            return 3
    u = STATE.U + SPEED.W
    if math.sqrt(x[u] * x[u] + x[u + 1] * x[u + 1] + x[u + 2] * x[u + 2]) > body:
        return 4
    for w in range(2):
        if abs(x[STATE.Q7 + w]) > 0.5 * math.pi:
            return 5
        if B[VB.I_ROOT] > 0.0 and abs(x[STATE.U + SPEED.U7 + w]) > elastic:
            return 6
    v = STATE.U + SPEED.V
    if math.sqrt(x[v] * x[v] + x[v + 1] * x[v + 1] + x[v + 2] * x[v + 2]) > speed:
        return 7
    impulse = 2.0 * B[VB.I_HINGE] * (hinge + body)
    if abs(met[i_b]) > impulse or abs(met[i_c]) > impulse:
        return 8
    return 0


def impulse_bound(B: np.ndarray, t: float) -> float:
    """N m s, the lock impulse bound of ``state_is_physical`` at time t (for tests, reports)."""
    hinge, body, _, _ = rate_bounds(float(t), np.asarray(B, dtype=float))
    return 2.0 * float(B[VB.I_HINGE]) * (hinge + body)


def invalid_reason(code: int, x, t: float, B) -> str | None:
    """A one-line reason for a ``state_is_physical`` code (None for 0)."""
    if code == 0:
        return None
    hinge, body, elastic, speed = rate_bounds(float(t), np.asarray(B, dtype=float))
    limits = {3: f" ({hinge:.3g} rad/s)", 4: f" ({body:.3g} rad/s)", 6: f" ({elastic:.3g} rad/s)"}
    limits |= {7: f" ({speed:.3g} m/s)", 8: f" ({impulse_bound(B, t):.3g} N m s)"}
    return f"{REASONS[code - 1]}{limits.get(code, '')} at t = {t:.6g} s"
