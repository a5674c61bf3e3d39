"""The record loop of :func:`~deploy_env.physics.simulate.simulate` on its RK4 path, compiled.

From record to record (the next record time or schedule mark): one ``advance``, the physical
validity check (physics/validity.py), the schedule's transmission changes, the record; until
the end time, an invalid state or (optionally) both locks.  In Python this loop cost about a
fifth of a rigid deployment (a compiled call, the validity check's call and the records' copies
per 5 ms record); ``tests/test_simulate_records.py`` checks it against the same loop written in
Python, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from deploy_env.physics.constraints import LOCK, MODE_ENGAGED
from deploy_env.physics.integrator import METRIC, advance, set_transmission
from deploy_env.physics.local import borrowed
from deploy_env.physics.state import NX
from deploy_env.physics.validity import invalid_reason, state_is_physical

__all__ = ["Records"]


class Records:
    """The RK4 path's record loop (compiled: :func:`_rk4_records`), its trajectory arrays
    (grown when full) and the state at the last record, restored when a segment fails."""

    def __init__(self, x, mode, t_final, record_interval, n_marks, capacity=None):
        self.t_final, self.record_interval = t_final, record_interval
        if capacity is None:  # one record per interval and mark (and room for rounding)
            capacity = int(math.ceil(t_final / record_interval)) + n_marks + 3
        self.times = np.empty(capacity)
        self.states = np.empty((capacity, NX))
        self.engaged = np.empty(capacity, dtype=np.int64)
        self.times[0], self.states[0], self.engaged[0] = 0.0, x, mode[MODE_ENGAGED]
        self.count = np.ones(1, dtype=np.int64)  # records made (the launch's)
        self.segment_end = np.zeros(1)  # the end of the segment being integrated

    def run(self, x, mode, met, P, W, dt, sched, cache, bounds, marks, stop_when_locked):
        """Integrate record by record to the end: None, or why the state became invalid (then
        x, mode and met are those of the last record, the last valid one)."""
        last = (np.empty_like(x), np.empty_like(mode), np.empty_like(met))
        mark_t = np.array([tm for tm, _ in marks], dtype=float)
        mark_on = np.array([on for _, on in marks], dtype=np.bool_)
        t = 0.0
        while True:
            try:
                code, t, full = _rk4_records(
                    x,
                    mode,
                    met,
                    t,
                    self.t_final,
                    self.record_interval,
                    P,
                    W,
                    dt,
                    sched,
                    cache,
                    bounds,
                    mark_t,
                    mark_on,
                    stop_when_locked,
                    self.times,
                    self.states,
                    self.engaged,
                    self.count,
                    *last,
                    self.segment_end,
                )
            except (ZeroDivisionError, FloatingPointError) as error:  # the core diverged
                x[:], mode[:], met[:] = last
                t_next = float(self.segment_end[0])
                return f"the integration failed ({type(error).__name__}) before t = {t_next:.6g} s"
            if not full:
                return invalid_reason(code, x, t, bounds)
            n = self.times.shape[0]
            self.times = np.concatenate([self.times, np.empty(n)])
            self.states = np.concatenate([self.states, np.empty((n, NX))])
            self.engaged = np.concatenate([self.engaged, np.empty(n, dtype=np.int64)])

    def trajectory(self):
        """(times, states, engaged) of the records made."""
        n = int(self.count[0])
        return self.times[:n].copy(), self.states[:n].copy(), self.engaged[:n].copy()


@njit(cache=True)
def _rk4_records(
    x,
    mode,
    met,
    t,
    t_final,
    record_interval,
    P,
    W,
    dt,
    sched,
    cache,
    bounds,
    mark_t,
    mark_on,
    stop_when_locked,
    times,
    states,
    engaged,
    count,
    last_x,
    last_mode,
    last_met,
    segment_end,
):
    """:func:`simulate`'s loop on the RK4 path: from t, one ``advance`` per record (to the next
    record time or schedule mark), the physical validity check, the marks' transmission
    changes, the record; until t_final, an invalid state or (``stop_when_locked``) both locks.

    Returns (validity code, t, full): code != 0 (``state_is_physical``) leaves x, mode and met
    at the last record; full: the record arrays are full (grow them and call again).  An
    exception of the core leaves the last record's state in ``last_*``."""
    # views that own nothing (local.py): the loop's slices of them count no references
    x, mode, met, P, W = borrowed(x), borrowed(mode), borrowed(met), borrowed(P), borrowed(W)
    sched, cache, bounds = borrowed(sched), borrowed(cache), borrowed(bounds)
    n = count[0]
    while t < t_final - 1e-15:
        if n >= times.shape[0]:
            return 0, t, True
        t_next = min(t_final, t + record_interval)
        for j in range(mark_t.shape[0]):
            if t < mark_t[j] < t_next:
                t_next = mark_t[j]
        last_x[:] = x
        last_mode[:] = mode
        last_met[:] = met
        segment_end[0] = t_next
        t = advance(x, mode, met, t, t_next, P, W, dt, sched, cache)
        code = state_is_physical(x, met, t, bounds, METRIC.I_B, METRIC.I_C)
        if code != 0:  # back to the last valid record
            x[:] = last_x
            mode[:] = last_mode
            met[:] = last_met
            return code, t, False
        for j in range(mark_t.shape[0]):
            if abs(t - mark_t[j]) < 1e-12:
                set_transmission(x, t, P, W, mode, met, mark_on[j], cache)
        times[n] = t
        states[n] = x
        engaged[n] = mode[MODE_ENGAGED]
        n += 1
        count[0] = n
        if stop_when_locked and mode[0] == LOCK and mode[1] == LOCK:
            break
    return 0, t, False
