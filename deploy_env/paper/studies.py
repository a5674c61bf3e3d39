"""The experiments of the note's findings (Djerassi & Viderman 1996) on the model, no drawing.

The single runs and scans (``completion``, ``sidewind_scan``, ``largest_completing_sidewind``,
``max_asymmetry``, ``hinge_angles``), the criteria on their results (``_v_star``,
``interior_maximum``, ``fig4_curve``), the constants they share (deadlines, grids, the note's
values) and the worker-pool helpers.  The definitions ("completes", v*) are those of the
command's docstring, :mod:`deploy_env.paper.figures`; :mod:`deploy_env.paper.findings` runs
the whole study with them.
"""

from __future__ import annotations

import math

import numpy as np

from deploy_env.physics.params import AircraftParams
from deploy_env.physics.simulate import Schedule, simulate

__all__ = [
    "GRID_STEP",
    "completion",
    "sidewind_scan",
    "largest_completing_sidewind",
    "interior_maximum",
    "max_asymmetry",
    "hinge_angles",
    "fig4_curve",
    "scan_job",
    "completion_job",
    "pool_map",
]

GRID_STEP = 0.25  # m/s, sidewind grid of the largest completing sidewind
DEADLINE = 1.5  # s, the task's deployment deadline (deploy_env.envs.batch default)
SHORT_DEADLINE = 0.5  # s, "first attempt only": no time to be blown back and re-deploy
LAUNCH_SPEED = 30.0  # m/s, simulate's default
V_REF = 13.0  # m/s, the note's reference sidewind of Figs. 2, 5-7
# finding 5's launch (docs/MODEL.md, "Launch"): the note's 11 m/s backwind stopping LD reads as a
# launch speed not far above it, from a tube at a launcher's elevation (head and back winds then
# blow across the pitched-up fuselage, from below and from above)
FINDING5_LAUNCH_SPEED = 12.0  # m/s
FINDING5_ELEVATION_DEG = 45.0
SCAN_TOP = 40.0  # m/s, the largest sidewind a scan tries
NOTE = {
    "uncoupled_max_sidewind_m_s": 13.0,
    "peak_gamma_deg": 70.0,
    "ld_backwind_failure_above_m_s": 11.0,
    "ud_frontwind_failure_at_m_s": 5.0,
}


# ----------------------------------------------------------------------------- experiments
def completion(
    params: AircraftParams,
    gamma_deg: float,
    wind=(0.0, 0.0, 0.0),
    *,
    launch_speed: float = LAUNCH_SPEED,
    t_final: float = DEADLINE,
) -> dict:
    """One deployment under ``Schedule.fixed_gamma(gamma_deg)``: its metrics as a dict
    (times in s, impulses in N m s, signed as ``Result``; ``t_B``/``t_C`` None if not locked)."""
    r = simulate(
        params,
        Schedule.fixed_gamma(gamma_deg),
        wind=tuple(float(w) for w in wind),
        launch_speed=launch_speed,
        t_final=t_final,
        # only the metrics are used: a coarse record is fast, and 5 ms (the environment's
        # control interval) stops the run, and the peak-roll tracking, within 5 ms of the lock
        record_interval=0.005,
    )
    return {
        "success": bool(r.success),
        "t_B": r.t_B,
        "t_C": r.t_C,
        "completion_time": r.completion_time,
        "I_B": r.I_B,
        "I_C": r.I_C,
        "peak_roll_deg": r.peak_roll_deg,
    }


def sidewind_scan(
    params: AircraftParams,
    gamma_deg: float,
    *,
    step: float = GRID_STEP,
    v_top: float = SCAN_TOP,
    launch_speed: float = LAUNCH_SPEED,
    t_final: float = DEADLINE,
) -> tuple[np.ndarray, np.ndarray]:
    """Sidewinds 0, step, 2 step, ... up to the first one that does not complete by
    ``t_final`` (included) or ``v_top``; returns (sidewinds, completion times), inf for the
    failure.  Any shorter deadline's v* follows from the same scan (see ``_v_star``)."""
    vs, ts = [], []
    n = int(round(v_top / step))
    for i in range(n + 1):
        v = i * step
        c = completion(params, gamma_deg, (0.0, v, 0.0), launch_speed=launch_speed, t_final=t_final)
        vs.append(v)
        ts.append(c["completion_time"] if c["success"] else math.inf)
        if not c["success"]:
            break
    return np.array(vs), np.array(ts)


def _v_star(vs: np.ndarray, ts: np.ndarray, deadline: float) -> tuple[float, bool]:
    """(v*, capped) for ``deadline`` from a scan; capped = no failure up to the scan's top."""
    bad = np.nonzero(~(ts <= deadline))[0]
    if len(bad) == 0:
        return float(vs[-1]), True
    if bad[0] == 0:
        return -math.inf, False  # not even the still-air deployment completes
    return float(vs[bad[0] - 1]), False


FIG4_BAND_DEG = (50.0, 90.0)  # where the note's maximum ("gamma of about 70 deg") must lie
FIG4_MARGIN = 1.0  # m/s, how far above full synchronization (issue 12, target a)


def interior_maximum(gammas, v_star) -> dict:
    """The note's Fig. 4 criterion on a v*(gamma) curve whose last entry is full
    synchronization: the best gamma inside FIG4_BAND_DEG beats v*(gamma0) by FIG4_MARGIN."""
    g = np.asarray(gammas, dtype=float)
    v = np.asarray(v_star, dtype=float)
    band = (g >= FIG4_BAND_DEG[0]) & (g <= FIG4_BAND_DEG[1])
    i = int(np.flatnonzero(band)[np.argmax(v[band])])
    margin = float(v[i] - v[-1])
    return {
        "gamma_best_deg": float(g[i]),
        "v_best_m_s": float(v[i]),
        "above_full_sync_m_s": margin,
        "best_overall_in_band": bool(v[i] >= v.max()),
        "holds": bool(margin >= FIG4_MARGIN and v[i] >= v.max()),
    }


def largest_completing_sidewind(
    params: AircraftParams | None = None,
    gamma_deg: float = 0.0,
    *,
    step: float = GRID_STEP,
    v_top: float = SCAN_TOP,
    launch_speed: float = LAUNCH_SPEED,
    t_final: float = DEADLINE,
) -> float:
    """v*(gamma): the largest v on the grid 0, step, ... such that every grid sidewind in
    [0, v] completes by ``t_final`` (``v_top`` if none up to it fails; -inf if 0 fails)."""
    params = params or AircraftParams()
    vs, ts = sidewind_scan(
        params, gamma_deg, step=step, v_top=v_top, launch_speed=launch_speed, t_final=t_final
    )
    return _v_star(vs, ts, t_final)[0]


def max_asymmetry(
    params: AircraftParams,
    gamma_deg: float,
    *,
    launch_speed: float = LAUNCH_SPEED,
    wind=(0.0, 0.0, 0.0),
) -> dict:
    """A deployment without sidewind (``wind[1]`` should be 0): its hinge angles (deg) and
    max |q9 - q10| (rad), lock times and impulses (finding 1: q9 = q10 throughout)."""
    r = simulate(
        params,
        Schedule.fixed_gamma(gamma_deg),
        wind=tuple(float(w) for w in wind),
        launch_speed=launch_speed,
        t_final=1.0,
    )
    return {
        "time": r.time,
        "q9": np.degrees(r.q9),
        "q10": np.degrees(r.q10),
        "max_abs_q9_minus_q10_rad": float(np.max(np.abs(r.q9 - r.q10))),
        "t_B": r.t_B,
        "t_C": r.t_C,
        "I_B": r.I_B,
        "I_C": r.I_C,
    }


def hinge_angles(params: AircraftParams, gamma_deg: float) -> dict:
    """Fig. 2's run: q9, q10 (deg) against time at the reference sidewind V_REF, deadline
    DEADLINE, the default launch; with the release time (None if never released)."""
    r = simulate(params, Schedule.fixed_gamma(gamma_deg), wind=(0.0, V_REF, 0.0), t_final=DEADLINE)
    return {
        "gamma_deg": gamma_deg,
        "time": r.time,
        "q9": np.degrees(r.q9),
        "q10": np.degrees(r.q10),
        "t_release": r.t_release,
    }


def fig4_curve(gammas, rows) -> dict:
    """Note Fig. 4: one v*(gamma) curve, at DEADLINE and SHORT_DEADLINE, from its sidewind
    scans ``rows`` (one (sidewinds, completion times) per gamma, as ``scan_job`` returns)."""
    entry = {"gamma_deg": gammas.tolist()}
    for dl in (DEADLINE, SHORT_DEADLINE):
        vals = [_v_star(np.array(vs), np.array(ts), dl) for vs, ts in rows]
        v = np.array([x for x, _ in vals])
        i_peak = int(np.argmax(v))
        entry[f"deadline_{dl:g}s"] = {
            "v_star_m_s": v.tolist(),
            "capped_at_scan_top": [bool(c) for _, c in vals],
            "peak_gamma_deg": float(gammas[i_peak]),
            "peak_m_s": float(v[i_peak]),
            "gamma0_m_s": float(v[0]),
            "gamma70_m_s": float(np.interp(70.0, gammas, v)),
            "gamma120_m_s": float(v[-1]),
            "interior_peak": bool(v[i_peak] > v[0] and v[i_peak] > v[-1]),
            "note_maximum": interior_maximum(gammas, v),
        }
    return entry


# ------------------------------------------------------------------------ parallel helpers
def scan_job(args):
    """``sidewind_scan`` of (params, gamma, launch speed), as lists: a pool's job."""
    params, gamma, launch_speed = args
    vs, ts = sidewind_scan(params, gamma, launch_speed=launch_speed)
    return vs.tolist(), ts.tolist()


def completion_job(args):
    """``completion`` of (params, gamma, wind, launch speed, t_final): a pool's job."""
    params, gamma, wind, launch_speed, t_final = args
    return completion(params, gamma, wind, launch_speed=launch_speed, t_final=t_final)


def pool_map(pool, fn, jobs):
    """``[fn(j) for j in jobs]``, in ``pool`` (a ProcessPoolExecutor) unless it is None."""
    if pool is None:
        return [fn(j) for j in jobs]
    return list(pool.map(fn, jobs, chunksize=max(1, len(jobs) // 64)))
