"""The note's findings computed: ``run_study`` runs every experiment the figures need (Djerassi
& Viderman 1996, Figs. 1-8) and reduces the runs to the key numbers and each figure's curves, as
plain data (dicts, lists, NumPy arrays; no drawing).  The experiments and the constants are
:mod:`deploy_env.paper.studies`; :mod:`deploy_env.paper.plots` draws, :mod:`deploy_env.paper.report`
writes.
"""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from deploy_env.paper.studies import (
    DEADLINE,
    FINDING5_ELEVATION_DEG,
    FINDING5_LAUNCH_SPEED,
    GRID_STEP,
    LAUNCH_SPEED,
    NOTE,
    SHORT_DEADLINE,
    V_REF,
    completion_job,
    fig4_curve,
    hinge_angles,
    max_asymmetry,
    pool_map,
    scan_job,
)
from deploy_env.physics.params import AircraftParams

__all__ = ["run_study"]


def _k_label(k: float) -> str:
    return "rigid (k = inf)" if math.isinf(k) else f"k = {k:g} N m/rad"


def run_study(params: AircraftParams, *, jobs: int = 2, quick: bool = False) -> dict:
    """Compute every experiment: ``{"numbers": the key numbers (JSON-ready; the command adds
    run_time_s), "figures": {fig1 ... fig8: the data each figure draws}}``."""
    rigid = params.replace(wing_stiffness=math.inf)
    other_cfg = "UD" if params.configuration == "LD" else "LD"
    ks = (math.inf, 500.0, 2000.0)  # Fig. 4 curves (the note: two finite k and a stiff one)
    gammas4 = np.arange(0.0, 120.1, 10.0 if quick else 5.0)
    gammas57 = np.arange(0.0, 120.1, 5.0 if quick else 2.5)
    speeds3 = np.arange(0.0, 40.01, 2.0 if quick else 0.5)
    ks3 = (100.0, 300.0, 1000.0, 1e4, 1e5, math.inf)  # 1e5: about the note's k = 1e7 kgf mm/rad
    north = np.arange(-30.0, 30.01, 1.0 if quick else 0.5)
    numbers: dict = {
        "params": _params_record(params),
        "definitions": {
            "completes": f"both wings locked within the deadline; launch {LAUNCH_SPEED} m/s",
            "largest_completing_sidewind": (
                f"largest v on a {GRID_STEP} m/s grid such that every grid sidewind in [0, v] "
                "completes (+east = from the port side)"
            ),
            "deadlines_s": [DEADLINE, SHORT_DEADLINE],
            "reference_sidewind_m_s": V_REF,
        },
        "note": NOTE,
    }
    figures: dict = {}
    pool = ProcessPoolExecutor(max_workers=jobs) if jobs > 1 else None
    try:
        # ---- finding 1: symmetry at zero sidewind
        elastic = rigid.replace(wing_stiffness=500.0)
        sym_cases = [  # (params, gamma, launch speed, wind): distinct curves, no sidewind
            (rigid, 0.0, LAUNCH_SPEED, (0.0, 0.0, 0.0)),
            (rigid, 120.0, 15.0, (0.0, 0.0, 0.0)),
            (elastic, 0.0, 0.0, (0.0, 0.0, 0.0)),
            (elastic, 45.0, 40.0, (0.0, 0.0, 0.0)),
            (rigid.replace(configuration=other_cfg), 0.0, LAUNCH_SPEED, (8.0, 0.0, 2.0)),
            (elastic.replace(configuration=other_cfg), 70.0, 20.0, (-6.0, 0.0, 0.0)),
        ]
        sym = [max_asymmetry(p, g, launch_speed=v, wind=w) for p, g, v, w in sym_cases]
        labels = [_sym_label(*c) for c in sym_cases]
        numbers["finding1_zero_sidewind"] = {
            "max_abs_q9_minus_q10_rad": max(s["max_abs_q9_minus_q10_rad"] for s in sym),
            "max_abs_tB_minus_tC_s": max(abs(s["t_B"] - s["t_C"]) for s in sym),
            "max_abs_IB_minus_IC_N_m_s": max(abs(s["I_B"] - s["I_C"]) for s in sym),
            "cases": labels,
        }
        figures["fig1"] = {"runs": sym, "labels": list(labels)}

        # ---- Fig. 4: largest completing sidewind against gamma
        curves = [
            (rigid.replace(wing_stiffness=k), f"{params.configuration}, {_k_label(k)}") for k in ks
        ]
        curves.append(
            (rigid.replace(configuration=other_cfg), f"{other_cfg}, {_k_label(math.inf)}")
        )
        scan_jobs = [(p, float(g), LAUNCH_SPEED) for p, _ in curves for g in gammas4]
        scans = pool_map(pool, scan_job, scan_jobs)
        fig4 = {}
        for ci, (_p, label) in enumerate(curves):
            fig4[label] = fig4_curve(gammas4, scans[ci * len(gammas4) : (ci + 1) * len(gammas4)])
        numbers["fig4_largest_completing_sidewind"] = fig4
        figures["fig4"] = fig4

        # ---- Figs. 5-7 at the reference sidewind (rigid, the note's k = 1e7 kgf mm/rad)
        jobs57 = [(rigid, float(g), (0.0, V_REF, 0.0), LAUNCH_SPEED, DEADLINE) for g in gammas57]
        res57 = pool_map(pool, completion_job, jobs57)
        numbers["figs5_7_reference_sidewind"] = _summarise_57(gammas57, res57)
        figures["figs5_7"] = _curves_57(gammas57, res57)

        # ---- Fig. 2: hinge angles against time, gamma = 45 deg (and 0 for contrast)
        figures["fig2"] = {
            "configuration": rigid.configuration,
            "runs": [hinge_angles(rigid, g) for g in (45.0, 0.0)],
        }

        # ---- Fig. 3: equal lock impulses at zero sidewind against launch speed
        jobs3 = [
            (rigid.replace(wing_stiffness=k), 0.0, (0.0, 0.0, 0.0), float(s), 3.0)
            for k in ks3
            for s in speeds3
        ]
        res3 = pool_map(pool, completion_job, jobs3)
        numbers["fig3_impulse_vs_launch_speed"], figures["fig3"] = _fig3(ks3, speeds3, res3)

        # ---- finding 5: head / back wind, both configurations (gamma irrelevant: symmetric)
        launch5 = rigid.replace(launch_elevation_deg=FINDING5_ELEVATION_DEG)
        jobs5 = [
            (
                launch5.replace(configuration=c),
                0.0,
                (float(w), 0.0, 0.0),
                FINDING5_LAUNCH_SPEED,
                DEADLINE,
            )
            for c in ("LD", "UD")
            for w in north
        ]
        res5 = pool_map(pool, completion_job, jobs5)
        numbers["finding5_head_back_wind"], figures["fig8"] = _finding5(north, res5)
    finally:
        if pool is not None:
            pool.shutdown()
    return {"numbers": numbers, "figures": figures}


def _params_record(params: AircraftParams) -> dict:
    default = AircraftParams(configuration=params.configuration)
    rec = {}
    for f in dataclasses.fields(params):
        v = getattr(params, f.name)
        if v != getattr(default, f.name):
            rec[f.name] = "inf" if isinstance(v, float) and math.isinf(v) else v
    return {"configuration": params.configuration, "overrides_of_defaults": rec}


def _sym_label(p, g, v, w):
    k = "rigid" if p.rigid else f"k={p.wing_stiffness:g}"
    wind = "" if not any(w) else f", wind N {w[0]:g} D {w[2]:g}"
    return f"{p.configuration}, {k}, gamma={g:g}, launch {v:g} m/s{wind}"


def _summarise_57(gammas, res):
    def at(g):
        i = int(np.argmin(np.abs(gammas - g)))
        r = res[i]
        return {
            "success": r["success"],
            "t_B": r["t_B"],
            "t_C": r["t_C"],
            "abs_I_B": abs(r["I_B"]),
            "abs_I_C": abs(r["I_C"]),
            "peak_roll_deg": r["peak_roll_deg"],
        }

    ok = [r for r in res if r["success"]]
    worst = np.array([max(abs(r["I_B"]), abs(r["I_C"])) for r in res])
    i_min = int(np.argmin(worst))
    return {
        "larger_impulse_N_m_s": {
            "gamma0": float(worst[0]),
            "gamma120": float(worst[-1]),
            "min": float(worst[i_min]),
            "min_at_gamma_deg": float(gammas[i_min]),
        },
        "peak_roll_deg": {
            "gamma0": res[0]["peak_roll_deg"],
            "gamma120": res[-1]["peak_roll_deg"],
            "min": min(r["peak_roll_deg"] for r in res),
        },
        "sidewind_m_s": V_REF,
        "at_gamma": {f"{g:g}": at(g) for g in (0.0, 20.0, 45.0, 70.0, 90.0, 120.0)},
        "all_complete": len(ok) == len(res),
        "min_peak_roll_gamma_deg": float(gammas[int(np.argmin([r["peak_roll_deg"] for r in res]))]),
        "completion_time_gamma0_s": res[0]["completion_time"],
        "completion_time_min_s": min(r["completion_time"] for r in ok) if ok else None,
    }


def _curves_57(gammas, res) -> dict:
    """Figs. 5-7's curves against gamma: lock times (NaN if not locked), |I_B|, |I_C| (Eqs.
    14-15) and the peak roll."""

    def arr(key, absval=False):
        v = np.array([np.nan if r[key] is None else r[key] for r in res], dtype=float)
        return np.abs(v) if absval else v

    return {
        "gamma_deg": gammas,
        "t_B": arr("t_B"),
        "t_C": arr("t_C"),
        "abs_I_B": arr("I_B", True),
        "abs_I_C": arr("I_C", True),
        "peak_roll_deg": arr("peak_roll_deg"),
    }


def _fig3(ks, speeds, res):
    """Fig. 3's key numbers per k and its curves: |I_B| against launch speed (NaN where the
    deployment failed) and its ratio to the rigid wing's."""
    n = len(speeds)
    summary, curves = {}, []
    rigid_I = None
    for j, k in enumerate(ks):
        rows = res[j * n : (j + 1) * n]
        if math.isinf(k):
            rigid_I = np.array([abs(r["I_B"]) for r in rows])
    for j, k in enumerate(ks):
        rows = res[j * n : (j + 1) * n]
        I = np.array([abs(r["I_B"]) if r["success"] else np.nan for r in rows])
        same = max(abs(r["I_B"] - r["I_C"]) for r in rows)
        d = np.diff(I)
        decreases = int(np.sum(d < -1e-6))
        ratio = I / rigid_I
        curves.append({"label": _k_label(k), "rigid": math.isinf(k), "I": I, "ratio": ratio})
        summary[_k_label(k)] = {
            "I_at_0_m_s": float(I[0]),
            "I_at_30_m_s": float(np.interp(30.0, speeds, I)),
            "decreasing_steps": decreases,
            "monotonic_in_launch_speed": decreases == 0,
            "ratio_to_rigid_min": float(np.nanmin(ratio)),
            "ratio_to_rigid_max": float(np.nanmax(ratio)),
            "ratio_swing_percent": float(
                100 * (np.nanmax(ratio) - np.nanmin(ratio)) / np.nanmean(ratio)
            ),
            "ratio_to_rigid_max_deviation_percent": float(100 * np.nanmax(np.abs(ratio - 1.0))),
            "max_abs_IB_minus_IC": float(same),
        }
    return summary, {"launch_speed_m_s": speeds, "curves": curves}


def _finding5(north, res):
    """Finding 5's key numbers per configuration and Fig. 8's curves: the completion time
    against the north wind (NaN where it does not complete) and whether it completes."""
    n = len(north)
    summary, curves = {}, []
    for j, cfg in enumerate(("LD", "UD")):
        rows = res[j * n : (j + 1) * n]
        t = np.array([r["completion_time"] if r["success"] else np.nan for r in rows], dtype=float)
        ok = np.array([r["success"] for r in rows])
        curves.append({"configuration": cfg, "completion_time_s": t, "completes": ok})
        fail = north[~ok]
        first = north[~(np.nan_to_num(t, nan=np.inf) <= SHORT_DEADLINE)]
        back = fail[fail > 0]
        front = fail[fail < 0]
        summary[cfg] = {
            "backwind_failure_from_m_s": float(back.min()) if len(back) else None,
            "frontwind_failure_from_m_s": float(-front.max()) if len(front) else None,
            "backwind_failure_from_m_s_0.5s": (
                float(first[first > 0].min()) if (first > 0).any() else None
            ),
            "frontwind_failure_from_m_s_0.5s": (
                float(-first[first < 0].max()) if (first < 0).any() else None
            ),
            "launch_speed_m_s": FINDING5_LAUNCH_SPEED,
            "launch_elevation_deg": FINDING5_ELEVATION_DEG,
            "completes_everywhere_in_scan": bool(ok.all()),
            "scan_m_s": [float(north[0]), float(north[-1])],
            "completion_time_backwind_11_s": float(np.interp(11.0, north, t)),
            "completion_time_frontwind_5_s": float(np.interp(-5.0, north, t)),
        }
    return summary, {"north_wind_m_s": north, "curves": curves}
