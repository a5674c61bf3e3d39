"""The note's findings, computed with the model: figures (PNG) and a table of key numbers.

    python -m deploy_env.figures [--out docs/figures] [--jobs 2] [--set name=value ...]

Djerassi & Viderman (1996), the note, show (Figs. 2-7) what synchronizing the two wings up to
an angle gamma (``Schedule.fixed_gamma``) does in a sidewind.  This module runs the same
experiments on the model and writes, into ``--out``:

==========================================  ===================================================
file                                        content
==========================================  ===================================================
``fig1_no_sidewind.png``                    finding 1: q9(t) = q10(t) at zero sidewind
``fig2_hinge_angles_gamma45.png``           note Fig. 2: q9, q10 against time, gamma = 45 deg
``fig3_impulse_vs_launch_speed.png``        note Fig. 3: equal lock impulses, zero sidewind
``fig4_max_sidewind_vs_gamma.png``          note Fig. 4: largest completing sidewind
``fig5_deployment_time_vs_gamma.png``       note Fig. 5: t_B, t_C at the reference sidewind
``fig6_lock_impulse_vs_gamma.png``          note Fig. 6: |I_B|, |I_C|
``fig7_peak_roll_vs_gamma.png``             note Fig. 7: largest |roll|
``fig8_head_back_wind.png``                 finding 5: LD and UD in a head or back wind
``key_numbers.json`` / ``key_numbers.md``   thresholds, peak gamma, the note's values beside
==========================================  ===================================================

Definitions (used by ``tests/test_findings.py`` too):

* *completes*: both wings locked (``Result.success``) within the deadline ``t_final``
  (default 1.5 s, the task's deadline), launch at 30 m/s heading north, wind constant.
* *largest completing sidewind* v*(gamma): the largest v on the grid 0, 0.25, 0.5, ... m/s
  such that **every** grid sidewind in [0, v] completes.  A grid and not a bisection: success
  is not monotonic in the sidewind (above the limit a deployment may fail, then complete again
  at a stronger wind, after the wings were blown back and re-deployed), so the first failure
  has to be found by walking up from zero.  A positive sidewind blows from the port side
  (+east, launch toward north); a negative one gives the mirror image (B and C exchanged).

``--set name=value`` overrides a field of ``AircraftParams`` (for example
``--set tail_area=0.008``), to evaluate a proposed calibration without editing params.py;
the overrides are recorded in ``key_numbers.json``.
"""

from __future__ import annotations

import ast
import dataclasses
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from deploy_env import cli
from deploy_env.files import atomic_path, atomic_write
from deploy_env.physics.params import AircraftParams
from deploy_env.physics.simulate import Schedule, simulate

__all__ = [
    "GRID_STEP",
    "completion",
    "sidewind_scan",
    "largest_completing_sidewind",
    "interior_maximum",
    "parse_set",
    "main",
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
_STBD = "#168a54"  # as deploy_env.render.frame / plotting: starboard green, port red
_PORT = "#c83030"
_K_COLOURS = ("#1f4e9c", "#d9822b", "#7a3c9c", "#2a9d8f", "#b8860b", "#555555")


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


# ------------------------------------------------------------------------ parallel helpers
def _scan_job(args):
    params, gamma, launch_speed = args
    vs, ts = sidewind_scan(params, gamma, launch_speed=launch_speed)
    return vs.tolist(), ts.tolist()


def _completion_job(args):
    params, gamma, wind, launch_speed, t_final = args
    return completion(params, gamma, wind, launch_speed=launch_speed, t_final=t_final)


def _map(pool, fn, jobs):
    if pool is None:
        return [fn(j) for j in jobs]
    return list(pool.map(fn, jobs, chunksize=max(1, len(jobs) // 64)))


# --------------------------------------------------------------------------- plotting
def _figure(nrows=1, ncols=1, size=(7.0, 4.4), **kw):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    for ax in axes.flat:
        ax.grid(True, color="0.9", lw=0.6)
        ax.set_axisbelow(True)
    return fig, axes


def _save(fig, path: Path):
    with atomic_path(path, "figure", suffix=".png") as tmp:
        fig.savefig(tmp, format="png")


def _k_label(k: float) -> str:
    return "rigid (k = inf)" if math.isinf(k) else f"k = {k:g} N m/rad"


# ------------------------------------------------------------------------------ the study
def run_study(params: AircraftParams, out: Path, *, jobs: int = 2, quick: bool = False) -> dict:
    """Compute every experiment, write the figures and the key numbers; returns the numbers."""
    t_start = time.time()
    out.mkdir(parents=True, exist_ok=True)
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
        numbers["finding1_zero_sidewind"] = {
            "max_abs_q9_minus_q10_rad": max(s["max_abs_q9_minus_q10_rad"] for s in sym),
            "max_abs_tB_minus_tC_s": max(abs(s["t_B"] - s["t_C"]) for s in sym),
            "max_abs_IB_minus_IC_N_m_s": max(abs(s["I_B"] - s["I_C"]) for s in sym),
            "cases": [_sym_label(*c) for c in sym_cases],
        }
        _plot_fig1(sym, sym_cases, out / "fig1_no_sidewind.png")

        # ---- Fig. 4: largest completing sidewind against gamma
        curves = [
            (rigid.replace(wing_stiffness=k), f"{params.configuration}, {_k_label(k)}") for k in ks
        ]
        curves.append(
            (rigid.replace(configuration=other_cfg), f"{other_cfg}, {_k_label(math.inf)}")
        )
        scan_jobs = [(p, float(g), LAUNCH_SPEED) for p, _ in curves for g in gammas4]
        scans = _map(pool, _scan_job, scan_jobs)
        fig4 = {}
        for ci, (_p, label) in enumerate(curves):
            rows = scans[ci * len(gammas4) : (ci + 1) * len(gammas4)]
            entry = {"gamma_deg": gammas4.tolist()}
            for dl in (DEADLINE, SHORT_DEADLINE):
                vals = [_v_star(np.array(vs), np.array(ts), dl) for vs, ts in rows]
                v = np.array([x for x, _ in vals])
                i_peak = int(np.argmax(v))
                entry[f"deadline_{dl:g}s"] = {
                    "v_star_m_s": v.tolist(),
                    "capped_at_scan_top": [bool(c) for _, c in vals],
                    "peak_gamma_deg": float(gammas4[i_peak]),
                    "peak_m_s": float(v[i_peak]),
                    "gamma0_m_s": float(v[0]),
                    "gamma70_m_s": float(np.interp(70.0, gammas4, v)),
                    "gamma120_m_s": float(v[-1]),
                    "interior_peak": bool(v[i_peak] > v[0] and v[i_peak] > v[-1]),
                    "note_maximum": interior_maximum(gammas4, v),
                }
            fig4[label] = entry
        numbers["fig4_largest_completing_sidewind"] = fig4
        _plot_fig4(fig4, out / "fig4_max_sidewind_vs_gamma.png")

        # ---- Figs. 5-7 at the reference sidewind (rigid, the note's k = 1e7 kgf mm/rad)
        jobs57 = [(rigid, float(g), (0.0, V_REF, 0.0), LAUNCH_SPEED, DEADLINE) for g in gammas57]
        res57 = _map(pool, _completion_job, jobs57)
        numbers["figs5_7_reference_sidewind"] = _summarise_57(gammas57, res57)
        _plot_fig5to7(gammas57, res57, out)

        # ---- Fig. 2: hinge angles against time, gamma = 45 deg (and 0, 120 for contrast)
        _plot_fig2(rigid, out / "fig2_hinge_angles_gamma45.png")

        # ---- Fig. 3: equal lock impulses at zero sidewind against launch speed
        jobs3 = [
            (rigid.replace(wing_stiffness=k), 0.0, (0.0, 0.0, 0.0), float(s), 3.0)
            for k in ks3
            for s in speeds3
        ]
        res3 = _map(pool, _completion_job, jobs3)
        numbers["fig3_impulse_vs_launch_speed"] = _plot_fig3(
            ks3, speeds3, res3, out / "fig3_impulse_vs_launch_speed.png"
        )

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
        res5 = _map(pool, _completion_job, jobs5)
        numbers["finding5_head_back_wind"] = _plot_fig8(
            north, res5, out / "fig8_head_back_wind.png"
        )
    finally:
        if pool is not None:
            pool.shutdown()
    numbers["run_time_s"] = round(time.time() - t_start, 1)
    atomic_write(out / "key_numbers.json", json.dumps(numbers, indent=2, default=_json_default))
    atomic_write(out / "key_numbers.md", _markdown(numbers))
    return numbers


def _json_default(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and math.isinf(x):
        return None
    raise TypeError(f"not JSON serialisable: {x!r}")


def _params_record(params: AircraftParams) -> dict:
    default = AircraftParams(configuration=params.configuration)
    rec = {}
    for f in dataclasses.fields(params):
        v = getattr(params, f.name)
        if v != getattr(default, f.name):
            rec[f.name] = "inf" if isinstance(v, float) and math.isinf(v) else v
    return {"configuration": params.configuration, "overrides_of_defaults": rec}


# ------------------------------------------------------------------------------- figures
def _sym_label(p, g, v, w):
    k = "rigid" if p.rigid else f"k={p.wing_stiffness:g}"
    wind = "" if not any(w) else f", wind N {w[0]:g} D {w[2]:g}"
    return f"{p.configuration}, {k}, gamma={g:g}, launch {v:g} m/s{wind}"


_SYM_COLOURS = ("#1f4e9c", "#d9822b", "#7a3c9c", "#2a9d8f", "#b8860b", "#555555")


def _plot_fig1(sym, cases, path):
    fig, axes = _figure(1, 2, size=(11.0, 4.3))
    ax, axd = axes[0]
    for i, (s, case) in enumerate(zip(sym, cases, strict=True)):
        c = _SYM_COLOURS[i % len(_SYM_COLOURS)]
        lab = _sym_label(*case)
        ax.plot(s["time"], s["q9"], color=c, lw=2.2, alpha=0.6, label=f"q9  {lab}")
        ax.plot(s["time"], s["q10"], color="k", lw=0.8, ls="--")
        axd.plot(s["time"], np.radians(s["q9"] - s["q10"]), color=c, lw=1.2, label=lab)
    ax.plot([], [], color="k", lw=0.8, ls="--", label="q10 (every case, dashed)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("hinge angle (deg)")
    ax.set_title("zero sidewind: q9(t) and q10(t) coincide")
    ax.legend(fontsize=7, loc="upper left")
    worst = max(s["max_abs_q9_minus_q10_rad"] for s in sym)
    axd.axhspan(-1e-9, 1e-9, color="0.85", label="+-1e-9 rad")
    axd.set_ylim(-2e-9, 2e-9)
    axd.set_xlabel("time (s)")
    axd.set_ylabel("q9 - q10 (rad)")
    axd.set_title(f"difference: max |q9 - q10| = {worst:.1e} rad")
    axd.legend(fontsize=7, loc="lower left")
    _save(fig, path)


def _plot_fig2(params, path):
    fig, axes = _figure(1, 1, size=(7.5, 4.6))
    ax = axes[0, 0]
    for g, ls, lw in ((45.0, "-", 2.0), (0.0, ":", 1.2)):
        r = simulate(params, Schedule.fixed_gamma(g), wind=(0.0, V_REF, 0.0), t_final=DEADLINE)
        t = r.time
        ax.plot(
            t, np.degrees(r.q9), color=_STBD, ls=ls, lw=lw, label=f"q9 (B, leeward), gamma={g:g}"
        )
        ax.plot(
            t, np.degrees(r.q10), color=_PORT, ls=ls, lw=lw, label=f"q10 (C, windward), gamma={g:g}"
        )
        if g == 45.0 and r.t_release is not None:
            ax.axvline(r.t_release, color="0.5", lw=0.8, ls="--")
            ax.annotate(
                "release (q9 = q10 = 45 deg)",
                xy=(r.t_release, 3),
                fontsize=7,
                color="0.35",
                xytext=(4, 0),
                textcoords="offset points",
            )
    ax.axhline(120.0, color="0.7", lw=0.8)
    ax.set_xlim(0, None)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("hinge angle (deg)")
    ax.set_title(
        f"note Fig. 2: gamma = 45 deg, sidewind {V_REF:g} m/s from port "
        f"({params.configuration}, rigid)"
    )
    ax.legend(fontsize=8, loc="lower right")
    _save(fig, path)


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


def _plot_fig5to7(gammas, res, out: Path):
    def arr(key, absval=False):
        v = np.array([np.nan if r[key] is None else r[key] for r in res], dtype=float)
        return np.abs(v) if absval else v

    title = f"sidewind {V_REF:g} m/s from port, rigid wings"
    fig, axes = _figure(size=(6.8, 4.2))
    ax = axes[0, 0]
    ax.plot(gammas, arr("t_B"), color=_STBD, marker="o", ms=3, label="t_B (starboard, leeward)")
    ax.plot(gammas, arr("t_C"), color=_PORT, marker="s", ms=3, label="t_C (port, windward)")
    ax.set_xlabel("gamma (deg)")
    ax.set_ylabel("lock time (s)")
    ax.set_title(f"note Fig. 5: deployment times; {title}", fontsize=9)
    ax.legend(fontsize=8)
    _save(fig, out / "fig5_deployment_time_vs_gamma.png")

    fig, axes = _figure(size=(6.8, 4.2))
    ax = axes[0, 0]
    ax.plot(gammas, arr("I_B", True), color=_STBD, marker="o", ms=3, label="|I_B| (starboard)")
    ax.plot(gammas, arr("I_C", True), color=_PORT, marker="s", ms=3, label="|I_C| (port)")
    ax.set_xlabel("gamma (deg)")
    ax.set_ylabel("lock impulse (N m s)")
    ax.set_ylim(0, None)
    ax.set_title(f"note Fig. 6: lock impulses (Eqs. 14-15); {title}", fontsize=9)
    ax.legend(fontsize=8)
    _save(fig, out / "fig6_lock_impulse_vs_gamma.png")

    fig, axes = _figure(size=(6.8, 4.2))
    ax = axes[0, 0]
    ax.plot(gammas, arr("peak_roll_deg"), color="#33415c", marker="o", ms=3)
    ax.set_xlabel("gamma (deg)")
    ax.set_ylabel("largest |roll| until both locked (deg)")
    ax.set_ylim(0, None)
    ax.set_title(f"note Fig. 7: peak roll; {title}", fontsize=9)
    _save(fig, out / "fig7_peak_roll_vs_gamma.png")


def _plot_fig3(ks, speeds, res, path):
    n = len(speeds)
    fig, axes = _figure(1, 2, size=(11.0, 4.3))
    ax, axr = axes[0]
    summary = {}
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
        c = _K_COLOURS[j % len(_K_COLOURS)]
        ax.plot(speeds, I, color=c, lw=1.5, label=_k_label(k))
        if not math.isinf(k):
            axr.plot(speeds, ratio, color=c, lw=1.5, label=_k_label(k))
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
    ax.set_xlabel("launch speed |v_f| (m/s)")
    ax.set_ylabel("|I_B| = |I_C| (N m s)")
    ax.set_ylim(0, None)
    ax.set_title("note Fig. 3: lock impulses, zero sidewind, uncoupled", fontsize=9)
    ax.legend(fontsize=8)
    axr.set_xlabel("launch speed |v_f| (m/s)")
    axr.set_ylabel("|I(k)| / |I(rigid)|")
    axr.set_title("the elastic modulation: impulse relative to the rigid wing's", fontsize=9)
    axr.legend(fontsize=8)
    _save(fig, path)
    return summary


def _plot_fig4(fig4, path):
    fig, axes = _figure(1, 2, size=(11.5, 4.6), sharey=True)
    for ax, dl in zip(axes[0], (DEADLINE, SHORT_DEADLINE), strict=True):
        for i, (label, entry) in enumerate(fig4.items()):
            d = entry[f"deadline_{dl:g}s"]
            g = np.array(entry["gamma_deg"])
            v = np.array(d["v_star_m_s"])
            ls = "--" if i == len(fig4) - 1 else "-"
            c = _K_COLOURS[i % len(_K_COLOURS)]
            ax.plot(g, v, color=c, ls=ls, marker="o", ms=2.5, lw=1.4, label=label)
            ax.plot([d["peak_gamma_deg"]], [d["peak_m_s"]], marker="*", ms=11, color=c, ls="none")
        ax.axhline(NOTE["uncoupled_max_sidewind_m_s"], color="0.6", lw=0.8, ls=":")
        ax.axvline(NOTE["peak_gamma_deg"], color="0.6", lw=0.8, ls=":")
        ax.annotate(
            "note: 13 m/s uncoupled, peak at ~70 deg", xy=(2, 13.3), fontsize=7, color="0.4"
        )
        ax.set_xlabel("gamma (deg): coupled until q9 = q10 = gamma")
        ax.set_title(
            f"deadline {dl:g} s" + (" (the task's)" if dl == DEADLINE else " (first attempt only)"),
            fontsize=9,
        )
    axes[0, 0].set_ylabel(f"largest completing sidewind (m/s, {GRID_STEP} m/s grid)")
    axes[0, 0].legend(fontsize=8, loc="lower right")
    fig.suptitle("note Fig. 4: every sidewind in [0, v*] completes; star = maximum", fontsize=10)
    _save(fig, path)


def _plot_fig8(north, res, path):
    n = len(north)
    fig, axes = _figure(size=(7.2, 4.4))
    ax = axes[0, 0]
    summary = {}
    for j, (cfg, c) in enumerate((("LD", "#1f4e9c"), ("UD", "#d9822b"))):
        rows = res[j * n : (j + 1) * n]
        t = np.array([r["completion_time"] if r["success"] else np.nan for r in rows], dtype=float)
        ok = np.array([r["success"] for r in rows])
        ax.plot(north, t, color=c, lw=1.6, label=f"{cfg}: completion time")
        fail = north[~ok]
        if len(fail):
            ax.plot(
                fail,
                np.full(len(fail), 0.96 - 0.05 * j),
                "x",
                color=c,
                ms=4,
                transform=ax.get_xaxis_transform(),
                label=f"{cfg}: does not complete",
            )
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
    ax.axvline(NOTE["ld_backwind_failure_above_m_s"], color="#1f4e9c", lw=0.8, ls=":")
    ax.axvline(-NOTE["ud_frontwind_failure_at_m_s"], color="#d9822b", lw=0.8, ls=":")
    ax.axvline(FINDING5_LAUNCH_SPEED, color="0.6", lw=0.8, ls="--")
    ax.axhline(SHORT_DEADLINE, color="0.6", lw=0.8, ls=":")
    ax.annotate(
        "note: LD fails\nabove 11 m/s",
        xy=(11.5, 0.05),
        fontsize=7,
        color="#1f4e9c",
        xycoords=("data", "axes fraction"),
    )
    ax.annotate(
        "note: UD fails\nat 5 m/s",
        xy=(-22, 0.05),
        fontsize=7,
        color="#d9822b",
        xycoords=("data", "axes fraction"),
    )
    ax.annotate(
        "zero airspeed\n(wind = launch speed)",
        xy=(FINDING5_LAUNCH_SPEED + 0.5, 0.05),
        fontsize=7,
        color="0.4",
        xycoords=("data", "axes fraction"),
    )
    ax.set_xlabel(
        "north wind (m/s): + backwind, - front (head) wind; launch "
        f"{FINDING5_LAUNCH_SPEED:g} m/s at {FINDING5_ELEVATION_DEG:g} deg elevation"
    )
    ax.set_ylabel("completion time (s)")
    ax.set_ylim(0, None)
    ax.set_title("finding 5: head and back winds, no sidewind, uncoupled, rigid wings", fontsize=9)
    ax.legend(fontsize=8)
    _save(fig, path)
    return summary


# ------------------------------------------------------------------------------- table
def _fmt(x, nd=2):
    if x is None:
        return "none"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        if math.isinf(x):
            return "-"
        return f"{x:.{nd}f}"
    return str(x)


def _markdown(n: dict) -> str:
    L = ["# Key numbers of the note's findings (generated by `python -m deploy_env.figures`)", ""]
    L.append(
        f"Parameters: `{n['params']['configuration']}`, overrides of the defaults: "
        f"`{n['params']['overrides_of_defaults'] or 'none'}`. Run time {n['run_time_s']} s."
    )
    L.append("")
    f1 = n["finding1_zero_sidewind"]
    L += [
        "## Finding 1: zero sidewind",
        "",
        "| quantity | model | note |",
        "|---|---|---|",
        f"| max abs(q9 - q10) (rad) | {f1['max_abs_q9_minus_q10_rad']:.1e} | 0 (q9 = q10) |",
        f"| max abs(t_B - t_C) (s) | {f1['max_abs_tB_minus_tC_s']:.1e} | 0 |",
        f"| max abs(I_B - I_C) (N m s) | {f1['max_abs_IB_minus_IC_N_m_s']:.1e} | 0 |",
        "",
    ]
    L += [
        "## Fig. 4: largest completing sidewind v* (m/s)",
        "",
        "| curve | deadline (s) | gamma = 0 | gamma = 70 | gamma = 120 | max | at gamma (deg) | "
        "interior peak | best in 50-90 deg minus v*(120) | note's maximum (>= +1 m/s) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, e in n["fig4_largest_completing_sidewind"].items():
        for dl in (DEADLINE, SHORT_DEADLINE):
            d = e[f"deadline_{dl:g}s"]
            L.append(
                f"| {label} | {dl:g} | {_fmt(d['gamma0_m_s'])} | {_fmt(d['gamma70_m_s'])} | "
                f"{_fmt(d['gamma120_m_s'])} | {_fmt(d['peak_m_s'])} | {d['peak_gamma_deg']:g} | "
                f"{_fmt(d['interior_peak'])} | {_fmt(d['note_maximum']['above_full_sync_m_s'])} | "
                f"{_fmt(d['note_maximum']['holds'])} |"
            )
    L.append("| note | ? | 13 | higher | lower than at 70 | | about 70 | yes | | yes |")
    L.append("")
    f57 = n["figs5_7_reference_sidewind"]
    L += [
        f"## Figs. 5-7: sidewind {f57['sidewind_m_s']:g} m/s, rigid",
        "",
        "| gamma (deg) | t_B (s) | t_C (s) | abs(I_B) (N m s) | abs(I_C) (N m s) | peak roll (deg) |",
        "|---|---|---|---|---|---|",
    ]
    for g, r in f57["at_gamma"].items():
        L.append(
            f"| {g} | {_fmt(r['t_B'], 3)} | {_fmt(r['t_C'], 3)} | {_fmt(r['abs_I_B'], 3)} | "
            f"{_fmt(r['abs_I_C'], 3)} | {_fmt(r['peak_roll_deg'], 1)} |"
        )
    L.append("| note | fall with gamma | fall with gamma | fall | fall | falls |")
    w = f57["larger_impulse_N_m_s"]
    L.append("")
    L.append(
        f"The larger lock impulse: {w['gamma0']:.3f} N m s uncoupled, {w['gamma120']:.3f} fully "
        f"synchronized, smallest {w['min']:.3f} at gamma = {w['min_at_gamma_deg']:g} deg."
    )
    L.append("")
    L += [
        "## Fig. 3: equal lock impulses at zero sidewind against launch speed (0-40 m/s)",
        "",
        "| k | abs(I) at 0 m/s | abs(I) at 30 m/s | decreasing steps | swing of I/I_rigid (%) "
        "| largest abs(I/I_rigid - 1) (%) |",
        "|---|---|---|---|---|---|",
    ]
    for label, r in n["fig3_impulse_vs_launch_speed"].items():
        L.append(
            f"| {label} | {r['I_at_0_m_s']:.3f} | {r['I_at_30_m_s']:.3f} | "
            f"{r['decreasing_steps']} | {r['ratio_swing_percent']:.2f} | "
            f"{r['ratio_to_rigid_max_deviation_percent']:.2f} |"
        )
    L.append("| note | | | non-monotonic | shrinks as k grows | small at k = 1e7 kgf mm/rad |")
    L.append("")
    f5 = n["finding5_head_back_wind"]
    L += [
        "## Finding 5: head and back wind (no sidewind)",
        "",
        f"Launch {FINDING5_LAUNCH_SPEED:g} m/s at {FINDING5_ELEVATION_DEG:g} deg elevation.",
        "",
        "| configuration | fails in a backwind from (m/s), 1.5 s / 0.5 s | "
        "fails in a front wind from (m/s), 1.5 s / 0.5 s | scanned (m/s) |",
        "|---|---|---|---|",
    ]
    for cfg, r in f5.items():
        L.append(
            f"| {cfg} | {_fmt(r['backwind_failure_from_m_s'], 1)} / "
            f"{_fmt(r['backwind_failure_from_m_s_0.5s'], 1)} | "
            f"{_fmt(r['frontwind_failure_from_m_s'], 1)} / "
            f"{_fmt(r['frontwind_failure_from_m_s_0.5s'], 1)} | "
            f"{r['scan_m_s'][0]:g} to {r['scan_m_s'][1]:g} |"
        )
    L.append("| note | LD: above 11 | UD: 5 | |")
    L.append("")
    return "\n".join(L)


# --------------------------------------------------------------------------------- CLI
def parse_set(items) -> dict:
    """``--set name=value`` items as AircraftParams fields (ValueError naming a bad one)."""
    fields = sorted(f.name for f in dataclasses.fields(AircraftParams))
    out = {}
    for item in items or ():
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq or not name:
            raise ValueError(f"--set expects name=value, got {item!r}")
        if name not in fields:
            raise ValueError(
                f"--set {item!r}: unknown AircraftParams field {name!r}; known: {fields}"
            )
        try:
            val = ast.literal_eval(value.strip())
        except (ValueError, SyntaxError):
            val = value
        if isinstance(val, int) and not isinstance(val, bool) and name != "n_strips":
            val = float(val)
        out[name] = val
    try:
        AircraftParams(**out)  # validates every value, naming the field and its range
    except ValueError as e:
        raise ValueError(f"--set: {e}") from None
    return out


def main(argv=None) -> int:
    ap = cli.Parser(prog="python -m deploy_env.figures", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=cli.output_dir, default="docs/figures", help="output directory")
    ap.add_argument(
        "--jobs",
        type=cli.int_in(1, 64),
        default=min(2, os.cpu_count() or 1),
        help="worker processes (1 to 64)",
    )
    ap.add_argument("--set", action="append", metavar="NAME=VALUE", help="AircraftParams override")
    ap.add_argument("--quick", action="store_true", help="coarser grids (a smoke run)")
    args = ap.parse_args(argv)
    try:
        params = AircraftParams(**parse_set(args.set))
    except ValueError as e:
        ap.error(str(e))
    numbers = run_study(params, Path(args.out), jobs=args.jobs, quick=args.quick)
    print(_markdown(numbers))
    print(f"wrote {args.out} in {numbers['run_time_s']} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(cli.run(main, prog="python -m deploy_env.figures"))
