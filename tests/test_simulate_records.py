"""simulate()'s record loop on the RK4 path (compiled) against the same loop written in Python.

The loop advances from record to record (the next record time or schedule mark), checks the
state's physical validity, applies the schedule's marks and records; a failing segment ends
the run at the last valid record.  The Python loop below is that rule written out with the
same compiled pieces (``advance``, ``state_is_physical``, ``set_transmission``): every record,
state and metric must be the same to the bit.
"""

from __future__ import annotations

import functools
import math
import sys

import numpy as np
import pytest

from deploy_env.physics.cache import new_cache
from deploy_env.physics.constraints import FREE, LOCK, MODE_ENGAGED
from deploy_env.physics.integrator import (
    METRIC,
    advance,
    default_substep,
    new_metrics,
    resolve_contacts,
    set_transmission,
)
from deploy_env.physics.params import PARAM, AircraftParams
from deploy_env.physics.simulate import Schedule, initial_state, simulate
from deploy_env.physics.state import STATE
from deploy_env.physics.validity import (
    invalid_reason,
    state_is_physical,
    validity_bounds,
    wind_speed_bound,
)
from deploy_env.wind.field import wind_vector

SIM = sys.modules["deploy_env.physics.simulate"]  # the module (the package exports the function)


def _setup(params, schedule, wind):
    """What simulate() does before its loop (launch state, contacts, bounds)."""
    P = params.pack()
    W = wind_vector(mean=np.asarray(wind, dtype=float))
    x = initial_state(params, 30.0)
    mode = np.array([FREE, FREE, 1 if schedule.engaged_at_launch else 0], dtype=np.int64)
    met = new_metrics()
    sched = schedule.sched_vector()
    cache = new_cache()
    if mode[MODE_ENGAGED] and sched[0] <= 0.5 * (x[STATE.Q9] + x[STATE.Q9 + 1]):
        set_transmission(x, 0.0, P, W, mode, met, False, cache)
    resolve_contacts(x, 0.0, P, W, mode, params.rigid, met, cache)
    bounds = validity_bounds(params, x, wind_speed_bound(W))
    return P, W, x, mode, met, sched, cache, bounds


def _python_loop(params, schedule, wind, t_final, record_interval, stop_when_locked):
    """The record loop in Python: (times, states, engaged, metrics, invalid)."""
    P, W, x, mode, met, sched, cache, bounds = _setup(params, schedule, wind)
    marks = SIM._time_marks(schedule, t_final)
    dt = default_substep(params)
    times, states, engaged = [0.0], [x.copy()], [int(mode[MODE_ENGAGED])]
    t, invalid = 0.0, None
    while t < t_final - 1e-15:
        t_next = min(t_final, t + record_interval)
        for tm, _ in marks:
            if t < tm < t_next:
                t_next = tm
        last = (x.copy(), mode.copy(), met.copy())
        t = advance(x, mode, met, t, t_next, P, W, dt, sched, cache)
        code = state_is_physical(x, met, t, bounds, METRIC.I_B, METRIC.I_C)
        if code != 0:
            x[:], mode[:], met[:] = last
            invalid = invalid_reason(code, x, t, bounds)
            break
        for tm, on in marks:
            if abs(t - tm) < 1e-12:
                set_transmission(x, t, P, W, mode, met, on, cache)
        times.append(t)
        states.append(x.copy())
        engaged.append(int(mode[MODE_ENGAGED]))
        if stop_when_locked and mode[0] == LOCK and mode[1] == LOCK:
            break
    return np.array(times), np.array(states), np.array(engaged), met, invalid


CASES = {
    "rigid_gamma70": (
        AircraftParams(),
        Schedule.fixed_gamma(70),
        (0.0, 13.0, 0.0),
        1.5,
        5e-3,
        True,
    ),
    "k500_gamma40": (
        AircraftParams(wing_stiffness=500.0),
        Schedule.fixed_gamma(40),
        (0.0, 10.0, 0.0),
        1.5,
        5e-3,
        True,
    ),
    "marks_not_a_divisor": (
        AircraftParams(),
        Schedule(engaged_at_launch=False, engage_time=0.0312, release_time=0.0871),
        (3.0, 12.0, 0.0),
        0.25,
        7e-3,
        False,
    ),
    "uncoupled_strong_wind": (AircraftParams(), Schedule(), (0.0, 25.0, 0.0), 0.4, 1e-2, True),
}


@pytest.mark.parametrize("case", CASES)
def test_the_compiled_record_loop_is_the_python_loop_bit_for_bit(case):
    params, schedule, wind, t_final, interval, stop = CASES[case]
    r = simulate(
        params,
        schedule,
        wind=wind,
        t_final=t_final,
        record_interval=interval,
        stop_when_locked=stop,
    )
    times, states, engaged, met, invalid = _python_loop(
        params, schedule, wind, t_final, interval, stop
    )
    assert r.time.tobytes() == times.tobytes()
    assert r.states.tobytes() == states.tobytes()
    assert np.array_equal(r.transmission, engaged) and r.transmission.dtype == np.int64
    assert r.metrics.tobytes() == met.tobytes()
    assert r.invalid == invalid
    assert len(r.time) > 5


def test_full_record_arrays_grow_and_change_nothing(monkeypatch):
    params, schedule, wind, t_final, interval, stop = CASES["marks_not_a_divisor"]
    kwargs = dict(wind=wind, t_final=t_final, record_interval=interval, stop_when_locked=stop)
    ref = simulate(params, schedule, **kwargs)
    monkeypatch.setattr(SIM, "Records", functools.partial(SIM.Records, capacity=2))
    grown = simulate(params, schedule, **kwargs)
    assert len(ref.time) == math.ceil(t_final / interval) + 2  # the two marks split intervals
    for name in ("time", "states", "transmission", "metrics"):
        assert getattr(grown, name).tobytes() == getattr(ref, name).tobytes(), name


def test_a_failing_segment_ends_the_run_at_the_last_record():
    """The core raising inside a segment (here a division by zero: no strips) ends the run
    with the reason, the state, modes and metrics those of the last record."""
    params, schedule = AircraftParams(), Schedule.fixed_gamma(70)
    P, W, x, mode, met, sched, cache, bounds = _setup(params, schedule, (0.0, 13.0, 0.0))
    records = SIM.Records(x, mode, 1.0, 5e-3, 0)
    before = (x.copy(), mode.copy(), met.copy())
    P[PARAM.NSTRIP] = 0.0  # wing_aero divides the span by the strip count
    why = records.run(x, mode, met, P, W, 5e-3, sched, new_cache(), bounds, [], True)
    assert why == "the integration failed (ZeroDivisionError) before t = 0.005 s"
    times, states, engaged = records.trajectory()
    assert times.tolist() == [0.0] and states.tobytes() == before[0].tobytes()
    for now, then in zip((x, mode, met), before, strict=True):
        assert now.tobytes() == then.tobytes()
