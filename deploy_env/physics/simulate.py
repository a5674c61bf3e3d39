"""Run one deployment (or a batch) under a transmission schedule and a wind.

Two paths share the model and the event rules:

* ``method="rk4"`` (default): the compiled fixed-step RK4 with located events (integrator.py);
* ``method="reference"``: ``scipy.integrate.solve_ivp`` (DOP853, rtol = atol = 1e-10) with
  terminal events in each mode, the same event functions and the same event effects.  Slow;
  used by tests and benchmarks as the accuracy yardstick.

The launch (t = 0): A* at the N origin, level, heading north at ``launch_speed`` m/s relative
to the ground (the launcher), wings stowed (q9 = q10 = 0) and at rest relative to A.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from deploy_env import checks
from deploy_env.physics.cache import new_cache
from deploy_env.physics.constraints import FREE, LOCK, MODE_ENGAGED, slip_sign
from deploy_env.physics.events import (
    EV_LEAVE_STOP,
    EV_LOCK,
    EV_STICK,
    EV_STOP,
    NE,
    NO_ANGLE,
    angle_event_rate,
    event_function,
)
from deploy_env.physics.geometry import hinge_axis, stowed_frame
from deploy_env.physics.integrator import (
    METRIC,
    apply_event,
    default_substep,
    new_metrics,
    resolve_contacts,
    set_transmission,
)
from deploy_env.physics.kinematics import euler_321
from deploy_env.physics.params import PARAM, AircraftParams
from deploy_env.physics.records import Records
from deploy_env.physics.rk4 import derivative
from deploy_env.physics.state import NX, SPEED, STATE
from deploy_env.physics.validity import (
    invalid_reason,
    state_is_physical,
    validity_bounds,
    wind_speed_bound,
)
from deploy_env.wind.field import WIND, wind_vector


@dataclass(frozen=True)
class Schedule:
    """When the transmission is engaged.

    ``engaged_at_launch``: coupled from t = 0 (no jump: both wings start at rest).
    ``release_deg`` / ``engage_deg``: release / engage when the mean hinge angle
    (q9 + q10)/2 reaches it (located as an event, so that the note's release at
    q9 = q10 = gamma, Eq. 4, is exact).  ``release_time`` / ``engage_time``: at that instant, s.
    """

    engaged_at_launch: bool = False
    release_deg: float | None = None
    engage_deg: float | None = None
    release_time: float | None = None
    engage_time: float | None = None

    def __post_init__(self):
        checks.flag("Schedule.engaged_at_launch", self.engaged_at_launch)
        for name, hi, unit in (
            ("release_deg", 180.0, "deg"),
            ("engage_deg", 180.0, "deg"),
            ("release_time", 1e3, "s"),
            ("engage_time", 1e3, "s"),
        ):
            value = getattr(self, name)
            if value is not None:
                checks.number(f"Schedule.{name} (or None)", value, 0.0, hi, unit=unit)

    @classmethod
    def fixed_gamma(cls, gamma_deg: float) -> Schedule:
        """The note's partially synchronized deployment: coupled from launch, released at gamma
        (gamma = 0: unsynchronized; gamma >= gamma0: fully synchronized)."""
        g = checks.number("gamma_deg", gamma_deg, 0.0, 180.0, unit="deg")
        return cls(engaged_at_launch=g > 0.0, release_deg=g if g > 0.0 else None)

    def sched_vector(self) -> np.ndarray:
        rel = math.radians(self.release_deg) if self.release_deg is not None else NO_ANGLE
        eng = math.radians(self.engage_deg) if self.engage_deg is not None else NO_ANGLE
        return np.array([rel, eng])


@dataclass
class Result:
    """Trajectory and metrics of one deployment (SI units; angles in the arrays in rad)."""

    time: np.ndarray
    states: np.ndarray  # (n, 21)
    engaged: np.ndarray  # (n,) bool
    t_B: float | None
    t_C: float | None
    I_B: float
    I_C: float
    transmission_impulse: float
    peak_roll_deg: float
    t_release: float | None
    success: bool
    failure: str | None
    metrics: np.ndarray = field(repr=False)
    transmission: np.ndarray | None = field(default=None, repr=False)
    """(n,) int: the transmission state at each record (constraints.TRANS_*: released,
    sticking, slipping with u9 > u10, slipping with u9 < u10)."""
    invalid: str | None = None
    """None, or why the deployment left the physically possible (physics/validity.py: a
    diverged integrator, a rate or impulse beyond its energy bound): the simulation stopped
    at the last valid record, ``success`` is False and ``failure`` "state_out_of_range"."""

    @property
    def q9(self) -> np.ndarray:
        return self.states[:, STATE.Q9]

    @property
    def q10(self) -> np.ndarray:
        return self.states[:, STATE.Q9 + 1]

    @property
    def roll_deg(self) -> np.ndarray:
        return np.degrees([euler_321(s)[0] for s in self.states])

    @property
    def slip_time(self) -> float:
        """s the transmission's clutch slipped (0 for a rigid transmission)."""
        return float(self.metrics[METRIC.SLIP_TIME])

    @property
    def slip_energy(self) -> float:
        """J dissipated by the slipping clutch (the work of its kinetic friction torque)."""
        return float(self.metrics[METRIC.SLIP_ENERGY])

    @property
    def completion_time(self) -> float | None:
        if self.t_B is None or self.t_C is None:
            return None
        return max(self.t_B, self.t_C)


def initial_state(params: AircraftParams, launch_speed: float = 30.0) -> np.ndarray:
    """Launch state: heading north at ``launch_speed`` (m/s) along the fuselage axis, pitched up
    by ``params.launch_elevation_deg`` (the tube's elevation), wings stowed and at rest (elastic
    wings with ``tube_preload``: as the tube wall held them, ``tube_exit_deflection``)."""
    v = checks.number("launch_speed", launch_speed, 0.0, 100.0, unit="m/s")
    x = np.zeros(NX)
    half = 0.5 * math.radians(params.launch_elevation_deg)
    x[3] = math.cos(half)  # rotation about a2 (nose up): quaternion (cos, 0, sin, 0)
    x[5] = math.sin(half)
    x[STATE.U] = v
    if not params.rigid and params.tube_preload:
        q_hinge, q_elastic = tube_exit_deflection(params)
        x[STATE.Q9] = x[STATE.Q9 + 1] = q_hinge  # mirror images: q10 = q9, q8 = q7
        x[STATE.Q7] = x[STATE.Q7 + 1] = q_elastic
    return x


def tube_exit_deflection(params: AircraftParams) -> tuple[float, float]:
    """(q9, q7) of the stowed elastic wing B in the tube (rad), linear statics.

    The tube wall presses on the wing's face (normal b3) along its span line and reacts the
    deployment spring's preload; the hinge fitting B' is massless, so the spring torque
    T0 - kT q9 about lambda reaches the wall only through the elastic joint (axis eta):
    generalized forces F_9 = T0 - kT q9 + mu (lambda . b2) = 0 and F_7 = -k q7 + mu (eta . b2)
    = 0, mu the wall's moment; the wall holds the span line, (q9 lambda + q7 eta) . b2 = 0.
    With g = (eta . b2)/(lambda . b2): q7 = -T0 g/(k + kT g^2), q9 = -g q7 (> 0: off the
    fold-back stop).  C is the mirror image (q8 = q7, q10 = q9).  Rigid wings: (0, 0).
    """
    if params.rigid:
        return 0.0, 0.0
    lam = hinge_axis(params.configuration)
    b2 = stowed_frame(params.configuration)[:, 1]
    eta = -b2  # docs/MODEL.md: e_B = (0, -1, 0) in B', so at q9 = 0 eta = -b2
    g = float(eta @ b2) / float(lam @ b2)
    k, kt, t0 = params.wing_stiffness, params.spring_rate, params.spring_preload
    q7 = -t0 * g / (k + kt * g * g)
    if abs(q7) > TUBE_DEFLECTION_MAX:  # the statics above are linear in the deflection
        k_min = t0 * abs(g) / TUBE_DEFLECTION_MAX - kt * g * g
        raise ValueError(
            f"wing_stiffness must be >= {k_min:.3g} N m/rad with tube_preload=True and "
            f"spring_preload={t0:g} N m (stowed deflection within {TUBE_DEFLECTION_MAX} rad), "
            f"got {k!r}; or set tube_preload=False"
        )
    return -g * q7, q7


TUBE_DEFLECTION_MAX = (
    0.1  # rad: linear statics of the stowed wing (sin q = q to 0.17 %); covers the
)
# whole randomization range of the environment (k >= 100 N m/rad, T0 <= 5 N m: q7 <= 0.086 rad)


def _finish(params, times, states, engaged, met, t_final, invalid=None) -> Result:
    both = met[METRIC.T_B] >= 0.0 and met[METRIC.T_C] >= 0.0 and invalid is None
    failure = "state_out_of_range" if invalid is not None else None if both else "deadline"
    trans = np.asarray(engaged, dtype=np.int64)
    return Result(
        time=np.asarray(times),
        states=np.asarray(states),
        engaged=trans != 0,
        t_B=float(met[METRIC.T_B]) if met[METRIC.T_B] >= 0.0 else None,
        t_C=float(met[METRIC.T_C]) if met[METRIC.T_C] >= 0.0 else None,
        I_B=float(met[METRIC.I_B]),
        I_C=float(met[METRIC.I_C]),
        transmission_impulse=float(met[METRIC.TRANS_IMPULSE]),
        peak_roll_deg=math.degrees(met[METRIC.PEAK_ROLL]),
        t_release=float(met[METRIC.T_RELEASE]) if met[METRIC.T_RELEASE] >= 0.0 else None,
        success=bool(both),
        failure=failure,
        metrics=met.copy(),
        transmission=trans,
        invalid=invalid,
    )


def _wind_argument(wind) -> np.ndarray:
    """A (north, east, down) mean wind (m/s) or a packed wind vector, checked."""
    if isinstance(wind, np.ndarray) and wind.ndim == 1 and wind.shape[0] > 3:
        W = checks.vector("wind (a packed wind vector)", wind, wind.shape[0])
        n = int(W[WIND.TURB_N])
        if W[WIND.GUST_DM] < 0 or W[WIND.TURB_DT] < 0 or n < 0 or W.shape[0] < WIND.TURB + 3 * n:
            raise ValueError(
                f"wind: a packed wind vector needs at least {WIND.TURB} + 3 n entries for its n = "
                f"{n} turbulence samples and intervals >= 0, got length {W.shape[0]}"
            )
        return W
    mean = checks.vector("wind (north, east, down)", wind, 3, -60.0, 60.0, unit="m/s")
    return wind_vector(mean=mean)


def _time_marks(schedule: Schedule, t_final: float):
    marks = []
    if schedule.engage_time is not None:
        marks.append((float(schedule.engage_time), True))
    if schedule.release_time is not None:
        marks.append((float(schedule.release_time), False))
    for t, _ in marks:
        if not (0.0 <= t <= t_final):
            raise ValueError(f"schedule times must be in [0, t_final={t_final}] s, got {t}")
    return sorted(marks)


def simulate(
    params: AircraftParams | None = None,
    schedule: Schedule | None = None,
    wind=(0.0, 0.0, 0.0),
    *,
    launch_speed: float = 30.0,
    t_final: float = 1.5,
    dt: float | None = None,
    record_interval: float = 5e-3,
    method: str = "rk4",
    stop_when_locked: bool = True,
    x0: np.ndarray | None = None,
) -> Result:
    """Simulate one deployment.

    ``wind``: a (north, east, down) mean wind in m/s, or a packed wind vector (wind_field).
    ``dt``: RK4 sub-step, default ``default_substep(params)``.  The trajectory is recorded
    every ``record_interval`` s and at every event.  After every record the state passes the
    physical validity check (physics/validity.py); a state that fails it ends the simulation at
    the last valid record with ``Result.invalid`` saying why (``success`` False).
    """
    params = AircraftParams() if params is None else params
    schedule = Schedule() if schedule is None else schedule
    if not isinstance(params, AircraftParams):
        raise ValueError(f"params must be an AircraftParams or None, got {params!r}")
    if not isinstance(schedule, Schedule):
        raise ValueError(f"schedule must be a Schedule or None, got {schedule!r}")
    P = params.pack()
    W = _wind_argument(wind)
    checks.choice("method", method, ("rk4", "reference"))
    t_final = checks.number("t_final", t_final, 0.0, 1e3, lo_open=True, unit="s")
    record_interval = checks.number(
        "record_interval", record_interval, 0.0, 1e3, lo_open=True, unit="s"
    )
    checks.flag("stop_when_locked", stop_when_locked)
    if dt is not None:
        dt = checks.number("dt", dt, 1e-7, 1e-2, unit="s")
    if x0 is None:
        x = initial_state(params, launch_speed)
    else:
        x = checks.vector(f"x0 (the state, {NX} numbers)", x0, NX)
        if np.linalg.norm(x[STATE.QUAT : STATE.QUAT + 4]) == 0.0:
            raise ValueError("x0: the attitude quaternion x0[3:7] must be non-zero")
    mode = np.array([FREE, FREE, 1 if schedule.engaged_at_launch else 0], dtype=np.int64)
    met = new_metrics()
    sched = schedule.sched_vector()
    rigid = params.rigid
    # an angle already reached at launch acts at once (gamma = 0 releases at t = 0)
    mean_q = 0.5 * (x[STATE.Q9] + x[STATE.Q9 + 1])
    cache = new_cache()  # the deployment's assembly cache (cache.py), kept between segments
    if mode[MODE_ENGAGED] and sched[0] <= mean_q:
        set_transmission(x, 0.0, P, W, mode, met, False, cache)
    resolve_contacts(x, 0.0, P, W, mode, rigid, met, cache)
    bounds = validity_bounds(params, x, wind_speed_bound(W))
    invalid = _check(x, met, 0.0, bounds)
    marks = _time_marks(schedule, t_final)
    dt = default_substep(params) if dt is None else float(dt)
    if method == "rk4":
        records = Records(x, mode, t_final, record_interval, len(marks))
        if invalid is None:
            invalid = records.run(
                x, mode, met, P, W, dt, sched, cache, bounds, marks, stop_when_locked
            )
        times, states, engaged = records.trajectory()
        return _finish(params, times, states, engaged, met, t_final, invalid)
    times, states, engaged = [0.0], [x.copy()], [int(mode[MODE_ENGAGED])]
    t = 0.0
    while t < t_final - 1e-15 and invalid is None:
        t_next = min(t_final, t + record_interval)
        for tm, _target in marks:
            if t < tm < t_next:
                t_next = tm
        last = (x.copy(), mode.copy(), met.copy(), len(times))
        try:
            t = _reference_segment(
                x, mode, met, t, t_next, P, W, dt, sched, rigid, times, states, engaged, cache
            )
        except (ZeroDivisionError, FloatingPointError) as error:  # the compiled core diverged
            t = t_next
            invalid = f"the integration failed ({type(error).__name__}) before t = {t:.6g} s"
        invalid = invalid or _check(x, met, t, bounds)
        if invalid is not None:  # back to the last valid record
            x[:], mode[:], met[:], n = last
            del times[n:], states[n:], engaged[n:]
            break
        for tm, target in marks:
            if abs(t - tm) < 1e-12:
                set_transmission(x, t, P, W, mode, met, target, cache)
        times.append(t)
        states.append(x.copy())
        engaged.append(int(mode[MODE_ENGAGED]))
        if stop_when_locked and mode[0] == LOCK and mode[1] == LOCK:
            break
    return _finish(params, times, states, engaged, met, t_final, invalid)


def _check(x, met, t, bounds) -> str | None:
    """None if the state is physically possible (physics/validity.py), else the reason."""
    code = state_is_physical(x, met, float(t), bounds, METRIC.I_B, METRIC.I_C)
    return invalid_reason(code, x, t, bounds)


_GL_X, _GL_W = np.polynomial.legendre.leggauss(6)


def _rel_rate_integral(sol, t_hi: float) -> float:
    """Integral of u9 - u10 over [sol.t[0], t_hi] from the dense output (6-point Gauss)."""
    edges = [tt for tt in sol.t if tt < t_hi] + [t_hi]
    i9 = STATE.U + SPEED.U9
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b <= a:
            continue
        ts = 0.5 * (b - a) * _GL_X + 0.5 * (a + b)
        y = sol.sol(ts)
        total += 0.5 * (b - a) * float(_GL_W @ (y[i9] - y[i9 + 1]))
    return total


def _hidden_crossing(sol, k, turn_times, P, W, mode, rigid, sched):
    """The first crossing of hinge-angle event k that turned back inside a solver step.

    At a turning point (a maximum of the event function: ``turn_times``, the non-terminal
    events of its rate) the function is >= 0 while it was < 0 at the solver step's start; the
    crossing is found on the dense output between the two (brentq).  A turn that coincides with
    the terminal event (a sticking clutch's rates meet where the wing's own rate is 0) may be
    cut from ``turn_times``: the last step is searched for it too.  None if there is none."""
    from scipy.optimize import brentq

    def g(tt):
        return event_function(k, sol.sol(tt), tt, P, W, mode, rigid, sched)

    def turning(tt):
        return -angle_event_rate(k, sol.sol(tt))

    times = list(turn_times)
    if sol.status == 1 and len(sol.t) > 1:
        a, b = sol.t[-2], sol.t[-1]
        if turning(a) < 0.0 <= turning(b):
            times.append(b if turning(b) == 0.0 else brentq(turning, a, b, xtol=1e-15))
    for tm in times:
        if g(tm) >= 0.0:
            t_left = sol.t[max(np.searchsorted(sol.t, tm) - 1, 0)]
            if g(t_left) >= 0.0:
                raise RuntimeError(f"event {k}: no bracket for the crossing before t = {tm}")
            return brentq(g, t_left, tm, xtol=1e-15)
    return None


def _reference_segment(
    x, mode, met, t, t_next, P, W, dt, sched, rigid, times, states, engaged, cache=None
):
    """solve_ivp (DOP853) from t to t_next with terminal events in the current mode."""
    from scipy.integrate import solve_ivp

    n_events = 0
    while t < t_next - 1e-15:
        mode_now = mode.copy()
        g0 = np.array([event_function(k, x, t, P, W, mode_now, rigid, sched) for k in range(NE)])

        def rhs(tt, y, mode_now=mode_now):
            yd = np.empty(NX)
            derivative(y, tt, P, W, mode_now, rigid, yd)
            return yd

        events = []
        for k in range(NE):
            # a slip begins with equal rates: its end event (EV_STICK) starts at 0, then < 0
            if g0[k] < 0.0 or (k == EV_STICK and g0[k] == 0.0 and slip_sign(mode_now) != 0.0):

                def ev(tt, y, k=k, mode_now=mode_now):
                    return event_function(k, y, tt, P, W, mode_now, rigid, sched)

                ev.terminal = True
                ev.direction = 1.0
                events.append((k, ev))
        # a hinge angle may pass its stop (or gamma0) and turn back inside one solver step,
        # unseen at the step ends: its event function's turning points (non-terminal events)
        turns = []
        for k in range(EV_LEAVE_STOP):
            if g0[k] < 0.0 and mode_now[k - EV_LOCK if k < EV_STOP else k - EV_STOP] == FREE:

                def turn(tt, y, k=k):
                    return -angle_event_rate(k, y)

                turn.direction = 1.0
                turns.append((k, turn))
        sol = solve_ivp(
            rhs,
            (t, t_next),
            x.copy(),
            method="DOP853",
            rtol=1e-10,
            atol=1e-10,
            events=[e for _, e in events + turns] or None,
            dense_output=True,
        )
        hit = None
        if sol.status == 1:
            for (k, _), te, ye in zip(events, sol.t_events, sol.y_events, strict=False):
                if len(te) and (hit is None or te[0] < hit[1]):
                    hit = (k, te[0], ye[0])
        for (k, _), tms in zip(turns, sol.t_events[len(events) :] if turns else (), strict=True):
            te = _hidden_crossing(sol, k, tms, P, W, mode_now, rigid, sched)
            if te is not None and (hit is None or te < hit[1]):
                hit = (k, te, sol.sol(te))
        if hit is None:
            x[:] = sol.y[:, -1]
            t = t_next
        else:
            k, te, ye = hit
            x[:] = ye
            t = float(te)
            # solve_ivp's root may sit on the g < 0 side; step just past it (as the RK4 path's
            # bracketing does) so that the event is not undone and found again
            nudge = 1e-13
            while event_function(k, x, t, P, W, mode_now, rigid, sched) < 0.0 and nudge < 1e-8:
                t_try = float(te) + nudge  # the last step's interpolant, just past its end
                x[:] = sol.sol(t_try)
                t = t_try
                nudge *= 10.0
        n_events += hit is not None
        if n_events > 10000:
            raise RuntimeError(f"reference integration: more than 10000 events before t = {t}")
        x[3:7] /= np.linalg.norm(x[3:7])
        # peak roll from the dense output, 8 points per solver step
        t_hi = t
        grid = np.linspace(sol.t[0], t_hi, 8 * max(len(sol.t) - 1, 1) + 1)[1:]
        deployed = mode_now[0] == LOCK and mode_now[1] == LOCK  # peak roll: until both lock
        for y in sol.sol(grid).T if len(grid) and not deployed else ():
            roll = abs(euler_321(y)[0])  # euler_321 normalises the quaternion
            met[METRIC.PEAK_ROLL] = max(met[METRIC.PEAK_ROLL], roll)
        s = slip_sign(mode_now)
        if s != 0.0:  # the clutch's friction work: Gauss-Legendre on each solver step
            met[METRIC.SLIP_TIME] += t_hi - sol.t[0]
            met[METRIC.SLIP_ENERGY] += P[PARAM.TRANS_KINETIC] * s * _rel_rate_integral(sol, t_hi)
        if hit is not None:
            apply_event(hit[0], x, t, P, W, mode, rigid, met)
            times.append(t)
            states.append(x.copy())
            engaged.append(int(mode[MODE_ENGAGED]))
    return t
