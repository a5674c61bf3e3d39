"""Reward and episode end of one control interval, and the packed task constants they read.

The reward (weights in :class:`~deploy_env.envs.config.RewardWeights`)::

    r = - time * control_dt                          every step
        - lock_impulse * |I_B|, |I_C|                at each lock (note Eqs. 14-15)
        - transmission_impulse * (increase of sum |J9|)    (0 with the slip clutch)
        - peak_roll * (increase of the running peak |roll|, deg)
        + success_bonus                              when both wings have locked
        - failure_penalty                            on failure

Failures, by code (the index in ``FAILURES``): the deadline passed, the peak |roll| beyond the
roll limit, the state out of range (physically impossible or diverged: physics/validity.py;
or an observation outside its Box).  The last one ends the episode even where both wings have
locked: never a success.  The constants travel to the compiled
step as one flat vector ``K``, laid out by the table ``TASK_ROWS`` (offsets ``TASK.<name>``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from deploy_env.envs.observation import OBS_BOUND
from deploy_env.layout import packed_layout
from deploy_env.physics.constraints import LOCK
from deploy_env.physics.integrator import METRIC

__all__ = [
    "FAILURES",
    "TASK",
    "TASK_ROWS",
    "NK",
    "PREV",
    "NPREV",
    "task_constants",
    "reward_and_end",
]

FAILURES = ("deadline", "roll_limit", "state_out_of_range")
FAIL_DEADLINE, FAIL_ROLL, FAIL_RANGE = 0, 1, 2

TASK_ROWS = (
    ("SUCCESS", 1, "1", "success_bonus"),
    ("FAILURE", 1, "1", "failure_penalty"),
    ("TIME", 1, "1/s", "time weight"),
    ("LOCK", 1, "1/(N m s)", "lock_impulse weight"),
    ("TRANS", 1, "1/(N m s)", "transmission_impulse weight"),
    ("ROLL", 1, "1/deg", "peak_roll weight"),
    ("DT", 1, "s", "control interval"),
    ("DEADLINE", 1, "s", "deadline"),
    ("ROLL_LIMIT", 1, "deg", "roll limit"),
    ("PRIVILEGED", 1, "flag", "1: privileged observation"),
    ("AVIONICS", 1, "flag", "1: avionics observation"),
)
TASK, NK = packed_layout("TASK", TASK_ROWS)
# what the reward remembers of the previous step, per deployment
PREV_ROWS = (
    ("LOCKED", 2, "flag", "wing B, C locked"),
    ("TRANS_IMPULSE", 1, "N m s", "sum |J9| so far"),
    ("PEAK_ROLL", 1, "deg", "running peak |roll|"),
)
PREV, NPREV = packed_layout("PREV", PREV_ROWS)


def task_constants(config) -> np.ndarray:
    """The flat vector K of a :class:`~deploy_env.envs.config.TaskConfig`."""
    w = config.reward
    K = np.zeros(NK)
    K[TASK.SUCCESS] = w.success_bonus
    K[TASK.FAILURE] = w.failure_penalty
    K[TASK.TIME] = w.time
    K[TASK.LOCK] = w.lock_impulse
    K[TASK.TRANS] = w.transmission_impulse
    K[TASK.ROLL] = w.peak_roll
    K[TASK.DT] = config.control_dt
    K[TASK.DEADLINE] = config.deadline
    K[TASK.ROLL_LIMIT] = config.roll_limit_deg
    K[TASK.PRIVILEGED] = 1.0 if config.observation == "privileged" else 0.0
    K[TASK.AVIONICS] = 1.0 if config.observation == "avionics" else 0.0
    return K


@njit(cache=True)
def reward_and_end(x, mode, met, t, K, prev, o, diverged):
    """(reward, success, failure code or -1) of the step that led to ``x``; updates ``prev``
    and, on a state out of range, hands back a bounded, finite observation ``o``.

    ``diverged``: the step's state failed the physical validity check (physics/validity.py)
    and ``x`` is the last valid state.  A diverged step, or an observation outside
    [-OBS_BOUND, OBS_BOUND], is the failure FAIL_RANGE even where both wings have locked."""
    lock_b = mode[0] == LOCK
    lock_c = mode[1] == LOCK
    peak = math.degrees(met[METRIC.PEAK_ROLL])
    trans = met[METRIC.TRANS_IMPULSE]
    r = -K[TASK.TIME] * K[TASK.DT]
    if lock_b and prev[PREV.LOCKED] == 0.0:
        r -= K[TASK.LOCK] * abs(met[METRIC.I_B])
    if lock_c and prev[PREV.LOCKED + 1] == 0.0:
        r -= K[TASK.LOCK] * abs(met[METRIC.I_C])
    r -= K[TASK.TRANS] * (trans - prev[PREV.TRANS_IMPULSE])
    r -= K[TASK.ROLL] * (peak - prev[PREV.PEAK_ROLL])
    prev[PREV.LOCKED] = 1.0 if lock_b else 0.0
    prev[PREV.LOCKED + 1] = 1.0 if lock_c else 0.0
    prev[PREV.TRANS_IMPULSE] = trans
    prev[PREV.PEAK_ROLL] = peak
    success = lock_b and lock_c
    in_range = not diverged
    for i in range(o.shape[0]):
        if not (abs(o[i]) <= OBS_BOUND):  # also catches NaN
            in_range = False
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            in_range = False
    failure = -1
    if not success:
        if t >= K[TASK.DEADLINE] - 1e-9:
            failure = FAIL_DEADLINE
        if peak > K[TASK.ROLL_LIMIT]:
            failure = FAIL_ROLL
    if not in_range:  # never a success: the locks of an unphysical state are not real
        success = False
        failure = FAIL_RANGE
        for i in range(o.shape[0]):  # hand over a bounded, finite observation
            if not math.isfinite(o[i]):
                o[i] = 0.0
            o[i] = min(OBS_BOUND, max(-OBS_BOUND, o[i]))
    if success:
        r += K[TASK.SUCCESS]
    if failure >= 0:
        r -= K[TASK.FAILURE]
    return r, success, failure
