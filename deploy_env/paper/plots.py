"""The note's figures drawn (matplotlib, PNG): one function per figure, each taking the data
``deploy_env.paper.findings.run_study`` computed for it and a path, and drawing only.

``draw`` writes all of them into a directory under the file names of the command's table
(:mod:`deploy_env.paper.figures`).  Figure numbers are the note's (Djerassi & Viderman 1996).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from deploy_env.outputs import StagedOutputs
from deploy_env.paper.studies import (
    DEADLINE,
    FINDING5_ELEVATION_DEG,
    FINDING5_LAUNCH_SPEED,
    GRID_STEP,
    NOTE,
    SHORT_DEADLINE,
    V_REF,
)

__all__ = [
    "draw",
    "fig1_no_sidewind",
    "fig2_hinge_angles",
    "fig3_impulse_vs_launch_speed",
    "fig4_max_sidewind",
    "fig5_deployment_time",
    "fig6_lock_impulse",
    "fig7_peak_roll",
    "fig8_head_back_wind",
]

_STBD = "#168a54"  # as deploy_env.render.frame / plotting: starboard green, port red
_PORT = "#c83030"
_K_COLOURS = ("#1f4e9c", "#d9822b", "#7a3c9c", "#2a9d8f", "#b8860b", "#555555")
_SYM_COLOURS = ("#1f4e9c", "#d9822b", "#7a3c9c", "#2a9d8f", "#b8860b", "#555555")


def draw(figures: dict, out: Path, stage: StagedOutputs) -> None:
    """Every figure of ``run_study(...)["figures"]``, staged in ``stage`` for the directory
    ``out`` (all of them or none: :class:`~deploy_env.outputs.StagedOutputs`)."""
    for draw_one, key, name in (
        (fig1_no_sidewind, "fig1", "fig1_no_sidewind.png"),
        (fig4_max_sidewind, "fig4", "fig4_max_sidewind_vs_gamma.png"),
        (fig5_deployment_time, "figs5_7", "fig5_deployment_time_vs_gamma.png"),
        (fig6_lock_impulse, "figs5_7", "fig6_lock_impulse_vs_gamma.png"),
        (fig7_peak_roll, "figs5_7", "fig7_peak_roll_vs_gamma.png"),
        (fig2_hinge_angles, "fig2", "fig2_hinge_angles_gamma45.png"),
        (fig3_impulse_vs_launch_speed, "fig3", "fig3_impulse_vs_launch_speed.png"),
        (fig8_head_back_wind, "fig8", "fig8_head_back_wind.png"),
    ):
        draw_one(figures[key], stage.path(out / name, "figure", ".png"))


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
    fig.savefig(path, format="png")  # a staged file (draw): moved into place with the rest


def fig1_no_sidewind(data: dict, path: Path) -> None:
    """Finding 1: q9(t), q10(t) and their difference at zero sidewind, one colour per case
    (``data``: ``runs`` as ``max_asymmetry`` returns them, their ``labels``)."""
    sym = data["runs"]
    fig, axes = _figure(1, 2, size=(11.0, 4.3))
    ax, axd = axes[0]
    for i, (s, lab) in enumerate(zip(sym, data["labels"], strict=True)):
        c = _SYM_COLOURS[i % len(_SYM_COLOURS)]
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


def fig2_hinge_angles(data: dict, path: Path) -> None:
    """Note Fig. 2: q9, q10 against time at gamma = 45 deg, and uncoupled for contrast
    (``data``: the ``configuration``, ``runs`` as ``hinge_angles`` returns them, 45 then 0)."""
    fig, axes = _figure(1, 1, size=(7.5, 4.6))
    ax = axes[0, 0]
    for r, (ls, lw) in zip(data["runs"], (("-", 2.0), (":", 1.2)), strict=True):
        g, t = r["gamma_deg"], r["time"]
        ax.plot(t, r["q9"], color=_STBD, ls=ls, lw=lw, label=f"q9 (B, leeward), gamma={g:g}")
        ax.plot(t, r["q10"], color=_PORT, ls=ls, lw=lw, label=f"q10 (C, windward), gamma={g:g}")
        if g == 45.0 and r["t_release"] is not None:
            ax.axvline(r["t_release"], color="0.5", lw=0.8, ls="--")
            ax.annotate(
                "release (q9 = q10 = 45 deg)",
                xy=(r["t_release"], 3),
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
        f"({data['configuration']}, rigid)"
    )
    ax.legend(fontsize=8, loc="lower right")
    _save(fig, path)


def fig3_impulse_vs_launch_speed(data: dict, path: Path) -> None:
    """Note Fig. 3: |I| against launch speed per k, and relative to the rigid wing's
    (``data``: ``launch_speed_m_s`` and ``curves`` with ``label``, ``rigid``, ``I``, ``ratio``)."""
    speeds = data["launch_speed_m_s"]
    fig, axes = _figure(1, 2, size=(11.0, 4.3))
    ax, axr = axes[0]
    for j, cv in enumerate(data["curves"]):
        c = _K_COLOURS[j % len(_K_COLOURS)]
        ax.plot(speeds, cv["I"], color=c, lw=1.5, label=cv["label"])
        if not cv["rigid"]:
            axr.plot(speeds, cv["ratio"], color=c, lw=1.5, label=cv["label"])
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


def fig4_max_sidewind(fig4: dict, path: Path) -> None:
    """Note Fig. 4: v*(gamma) per curve at both deadlines, a star at each maximum (``fig4``:
    the key numbers' ``fig4_largest_completing_sidewind``; the last curve is drawn dashed)."""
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


# Figs. 5-7 (``data``: ``gamma_deg`` and the curves t_B, t_C, abs_I_B, abs_I_C, peak_roll_deg)
_TITLE_57 = f"sidewind {V_REF:g} m/s from port, rigid wings"


def _wing_pair(data: dict, keys, labels, ylabel: str, title: str, path: Path, floor=False):
    """Figs. 5-6: one curve per wing (B starboard, C port) against gamma."""
    fig, axes = _figure(size=(6.8, 4.2))
    ax = axes[0, 0]
    for key, label, color, marker in zip(keys, labels, (_STBD, _PORT), "os", strict=True):
        ax.plot(data["gamma_deg"], data[key], color=color, marker=marker, ms=3, label=label)
    ax.set_xlabel("gamma (deg)")
    ax.set_ylabel(ylabel)
    if floor:
        ax.set_ylim(0, None)
    ax.set_title(f"{title}; {_TITLE_57}", fontsize=9)
    ax.legend(fontsize=8)
    _save(fig, path)


def fig5_deployment_time(data: dict, path: Path) -> None:
    """Note Fig. 5: the lock times t_B, t_C against gamma at the reference sidewind."""
    labels = ("t_B (starboard, leeward)", "t_C (port, windward)")
    _wing_pair(data, ("t_B", "t_C"), labels, "lock time (s)", "note Fig. 5: deployment times", path)


def fig6_lock_impulse(data: dict, path: Path) -> None:
    """Note Fig. 6: the lock impulses |I_B|, |I_C| (Eqs. 14-15) against gamma."""
    labels = ("|I_B| (starboard)", "|I_C| (port)")
    title = "note Fig. 6: lock impulses (Eqs. 14-15)"
    _wing_pair(
        data, ("abs_I_B", "abs_I_C"), labels, "lock impulse (N m s)", title, path, floor=True
    )


def fig7_peak_roll(data: dict, path: Path) -> None:
    """Note Fig. 7: the largest |roll| until both wings locked, against gamma."""
    fig, axes = _figure(size=(6.8, 4.2))
    ax = axes[0, 0]
    ax.plot(data["gamma_deg"], data["peak_roll_deg"], color="#33415c", marker="o", ms=3)
    ax.set_xlabel("gamma (deg)")
    ax.set_ylabel("largest |roll| until both locked (deg)")
    ax.set_ylim(0, None)
    ax.set_title(f"note Fig. 7: peak roll; {_TITLE_57}", fontsize=9)
    _save(fig, path)


def fig8_head_back_wind(data: dict, path: Path) -> None:
    """Finding 5: LD's and UD's completion time against a head or back wind, crosses where
    they do not complete (``data``: ``north_wind_m_s`` and per configuration ``curves`` with
    ``completion_time_s``, NaN where it fails, and ``completes``)."""
    north = data["north_wind_m_s"]
    fig, axes = _figure(size=(7.2, 4.4))
    ax = axes[0, 0]
    for j, (cv, c) in enumerate(zip(data["curves"], ("#1f4e9c", "#d9822b"), strict=True)):
        cfg = cv["configuration"]
        ax.plot(north, cv["completion_time_s"], color=c, lw=1.6, label=f"{cfg}: completion time")
        fail = north[~cv["completes"]]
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
