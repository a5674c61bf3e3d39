"""Guards of docs/findings.md: the note's findings against the model with every piece of
issue 12 on (the defaults: slip clutch, stiff-wing locks, the fuselage's flow field).

* Finding 1: with no sidewind the two wings move identically, q9(t) = q10(t), whether the
  transmission couples them or not, rigid or elastic, LD or UD, in a head or back wind.
* Fig. 4: coupling raises the largest sidewind that still completes.  "Largest completing
  sidewind" v*(gamma) is the largest v on the 0.25 m/s grid such that every grid sidewind in
  [0, v] completes (both wings locked within the 1.5 s deadline, launch at 30 m/s); it is found
  by walking up the grid from 0 (``deploy_env.paper.studies.largest_completing_sidewind``), not by
  bisection, because success is not monotonic in the sidewind above the limit.
* Fig. 4's interior maximum (issue 12, target a): the slip clutch alone (leeward wake off) gives
  it; with the leeward cross-flow wake on (the defaults) it is out of reach (strict xfail, the
  measured numbers in the reason).
* Figs. 5-7 at the note's 13 m/s: completion time falls with gamma, partial synchronization
  gives the smallest of the larger lock impulses, any coupling lowers the peak roll.
* Fig. 3 (stiff-wing locks, docs/MODEL.md): at zero sidewind the lock impulse of an elastic
  wing tends to the rigid wing's as k grows (within 2 % at k = 1e5 N m/rad, the note's
  k = 1e7 kgf mm/rad), and its variation about the rigid one shrinks as k grows.  The note's
  non-monotonic I(v) is out of reach (strict xfail).
* Finding 5: without sidewind, a backwind stops LD and a front wind stops UD (the note: above
  11 m/s and at 5 m/s), launched at ``FINDING5_LAUNCH_SPEED`` from a tube at
  ``FINDING5_ELEVATION_DEG``, first attempt (``SHORT_DEADLINE``); the note's factor of two
  between them is out of reach (strict xfail).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from deploy_env import AircraftParams
from deploy_env.paper.studies import (
    DEADLINE,
    FIG4_MARGIN,
    FINDING5_ELEVATION_DEG,
    FINDING5_LAUNCH_SPEED,
    GRID_STEP,
    NOTE,
    SHORT_DEADLINE,
    V_REF,
    _v_star,
    completion,
    interior_maximum,
    largest_completing_sidewind,
    max_asymmetry,
    sidewind_scan,
)


@pytest.mark.parametrize(
    "configuration, stiffness, gamma, launch_speed, wind",
    [
        ("LD", math.inf, 0.0, 30.0, (0.0, 0.0, 0.0)),
        ("LD", math.inf, 45.0, 30.0, (0.0, 0.0, 0.0)),
        ("LD", math.inf, 120.0, 15.0, (0.0, 0.0, 0.0)),
        ("LD", 500.0, 0.0, 0.0, (0.0, 0.0, 0.0)),
        ("LD", 500.0, 70.0, 40.0, (0.0, 0.0, 0.0)),
        ("UD", math.inf, 0.0, 30.0, (8.0, 0.0, 2.0)),
        ("UD", 500.0, 45.0, 20.0, (-6.0, 0.0, 0.0)),
    ],
)
def test_no_sidewind_wings_move_identically(configuration, stiffness, gamma, launch_speed, wind):
    params = AircraftParams(configuration=configuration, wing_stiffness=stiffness)
    s = max_asymmetry(params, gamma, launch_speed=launch_speed, wind=wind)
    assert s["t_B"] is not None and s["t_C"] is not None, "deployment did not complete"
    assert s["max_abs_q9_minus_q10_rad"] <= 1e-9
    assert abs(s["t_B"] - s["t_C"]) <= 1e-9  # both lock together ...
    assert abs(s["I_B"] - s["I_C"]) <= 1e-9  # ... with identical impulses


def test_negative_sidewind_is_the_mirror_image():
    """The definition scans positive sidewinds only: a negative one exchanges B and C."""
    params = AircraftParams()
    a = completion(params, 45.0, (0.0, 13.0, 0.0))
    b = completion(params, 45.0, (0.0, -13.0, 0.0))
    assert a["success"] and b["success"]
    assert b["t_B"] == pytest.approx(a["t_C"], abs=1e-9)
    assert b["t_C"] == pytest.approx(a["t_B"], abs=1e-9)
    assert b["I_B"] == pytest.approx(a["I_C"], abs=1e-9)
    assert b["peak_roll_deg"] == pytest.approx(a["peak_roll_deg"], abs=1e-6)


def test_coupling_to_70_deg_raises_the_largest_completing_sidewind():
    params = AircraftParams()
    v0 = largest_completing_sidewind(params, 0.0)
    v70 = largest_completing_sidewind(params, 70.0)
    # both are genuine limits: the wind just above each does not complete
    for gamma, v in ((0.0, v0), (70.0, v70)):
        assert completion(params, gamma, (0.0, v, 0.0))["success"]
        assert not completion(params, gamma, (0.0, v + GRID_STEP, 0.0))["success"]
    assert v70 - v0 >= 1.0, f"v*(70) = {v70} m/s, v*(0) = {v0} m/s"


def _fig4_margins(params: AircraftParams) -> dict:
    """Four gammas (50, 60, 70 deg and full synchronization), each walked up the sidewind grid
    from 0 to its first failure (one scan gives both deadlines): the interior-maximum verdict
    (``interior_maximum``) for each deadline, and the scan of full synchronization."""
    gammas = [50.0, 60.0, 70.0, params.gamma0_deg]
    scans = [sidewind_scan(params, g, v_top=30.0, t_final=DEADLINE) for g in gammas]
    out = {}
    for deadline in (SHORT_DEADLINE, DEADLINE):
        v = [_v_star(vs, ts, deadline)[0] for vs, ts in scans]
        out[deadline] = (dict(zip(gammas, v, strict=True)), interior_maximum(gammas, v))
    return out, scans[-1]


def _assert_interior_maximum(params: AircraftParams):
    margins, full_sync_scan = _fig4_margins(params)
    for deadline, (v, m) in margins.items():
        assert m["holds"], f"deadline {deadline} s: v* = {v}"
        assert m["above_full_sync_m_s"] >= FIG4_MARGIN
    # and the limit is genuine: just above v*(gamma0) full synchronization does not complete
    v_full = _v_star(*full_sync_scan, DEADLINE)[0]
    assert not completion(params, params.gamma0_deg, (0.0, v_full + GRID_STEP, 0.0))["success"]


STIFFNESSES = [math.inf, 500.0, 2000.0]
K_IDS = ["rigid", "k500", "k2000"]


@pytest.mark.slow
@pytest.mark.parametrize("stiffness", STIFFNESSES, ids=K_IDS)
def test_fig4_the_slip_clutch_alone_gives_the_interior_maximum(stiffness):
    """With the leeward cross-flow wake off (velocity ratio 1), the clutch's braking of the
    lagging windward wing after the leeward one has locked costs full synchronization
    1.5-2.25 m/s (docs/findings.md, Fig. 4)."""
    _assert_interior_maximum(
        AircraftParams(wing_stiffness=stiffness, crossflow_wake_velocity_ratio=1.0)
    )


_WAKE_REASON = (
    "out of reach with every piece on (docs/findings.md, Fig. 4): the leeward wake shields the "
    "stowed leeward wing, the clutch sticks at launch and full synchronization no longer loses; "
    "v*(50, 60, 70; 120) at 0.5 s and 1.5 s alike: "
)


@pytest.mark.slow
@pytest.mark.parametrize(
    "stiffness",
    [
        pytest.param(
            math.inf,
            id="rigid",
            marks=pytest.mark.xfail(strict=True, reason=_WAKE_REASON + "16.75, 17.0, 17.0; 17.25"),
        ),
        pytest.param(
            500.0,
            id="k500",
            marks=pytest.mark.xfail(strict=True, reason=_WAKE_REASON + "16.0, 16.5, 16.75; 16.75"),
        ),
        pytest.param(
            2000.0,
            id="k2000",
            marks=pytest.mark.xfail(strict=True, reason=_WAKE_REASON + "16.5, 16.75, 17.0; 17.0"),
        ),
    ],
)
def test_fig4_interior_maximum_above_full_synchronization(stiffness):
    """Issue 12 target a with the defaults: the best of 50-70 deg beats full synchronization by
    FIG4_MARGIN at both deadlines."""
    _assert_interior_maximum(AircraftParams(wing_stiffness=stiffness))


def test_uncoupled_limit_near_the_notes_13_m_s():
    """The note: the unsynchronized deployment fails above about 13 m/s (13 +- 2 here)."""
    v0 = largest_completing_sidewind(AircraftParams(), 0.0)
    assert 11.0 <= v0 <= 15.0, v0


def test_figs5_to_7_trends_at_the_notes_reference_sidewind():
    """13 m/s, rigid (the note's k = 1e7 kgf mm/rad): completion time falls with gamma, the
    larger lock impulse is smallest at a partial gamma, and any coupling lowers the peak roll."""
    params = AircraftParams()
    r = {g: completion(params, g, (0.0, V_REF, 0.0)) for g in (0.0, 20.0, 62.5, params.gamma0_deg)}
    assert all(c["success"] for c in r.values())
    g0, g20, g_mid, g_full = r.values()
    assert g0["completion_time"] > g20["completion_time"] > g_full["completion_time"]
    larger = {g: max(abs(c["I_B"]), abs(c["I_C"])) for g, c in r.items()}
    assert larger[62.5] < min(larger[0.0], larger[params.gamma0_deg]), larger
    assert max(c["peak_roll_deg"] for c in (g20, g_mid, g_full)) < g0["peak_roll_deg"]


def _lock_impulses(stiffness: float, speeds, **changes) -> np.ndarray:
    params = AircraftParams(wing_stiffness=stiffness, **changes)
    out = []
    for v in speeds:
        c = completion(params, 0.0, launch_speed=float(v), t_final=3.0)
        assert c["success"] and abs(c["I_B"] - c["I_C"]) <= 1e-12 * abs(c["I_B"])
        out.append(abs(c["I_B"]))
    return np.array(out)


@pytest.mark.slow
def test_stiff_wing_lock_impulse_tends_to_the_rigid_one():
    speeds = np.arange(0.0, 40.1, 5.0)
    rigid = _lock_impulses(math.inf, speeds)
    assert np.all(np.diff(rigid) > 0.0)  # the aerodynamic opening moment grows with airspeed
    stiff = _lock_impulses(1e5, speeds) / rigid
    assert np.max(np.abs(stiff - 1.0)) < 0.02, stiff
    swing = {k: np.ptp(_lock_impulses(k, speeds) / rigid) for k in (100.0, 1e4)}
    assert swing[1e4] < swing[100.0], swing
    # the lock that stops only the hinge (the wing flaps on) gives about half, at any k
    hinge_only = _lock_impulses(1e5, speeds[::4], wing_seating=False) / rigid[::4]
    assert np.all(hinge_only < 0.6), hinge_only


@pytest.mark.xfail(
    strict=True,
    reason=(
        "out of reach (docs/MODEL.md, Stiff-wing locks): I(v) increases at every step of the "
        "0.5 m/s grid for every k; the phase of the elastic vibration moves the seated impulse "
        "by at most 0.34 % (k = 100), the rigid trend is 0.9-2.4 % per m/s"
    ),
)
def test_fig3_lock_impulse_non_monotonic_in_launch_speed():
    speeds = np.arange(0.0, 40.1, 2.5)
    assert np.any(np.diff(_lock_impulses(100.0, speeds)) < 0.0)


def _completes_first_attempt(configuration: str, north_wind: float) -> bool:
    params = AircraftParams(
        configuration=configuration, launch_elevation_deg=FINDING5_ELEVATION_DEG
    )
    c = completion(
        params,
        0.0,
        (north_wind, 0.0, 0.0),
        launch_speed=FINDING5_LAUNCH_SPEED,
        t_final=SHORT_DEADLINE,
    )
    return c["success"]


LD_BACK = NOTE["ld_backwind_failure_above_m_s"]  # 11 m/s
UD_FRONT = NOTE["ud_frontwind_failure_at_m_s"]  # 5 m/s


def test_finding5_backwind_stops_ld_within_a_factor_two_of_the_note():
    """LD completes in a backwind of 11/2 m/s and does not in one of 2 x 11 m/s."""
    assert _completes_first_attempt("LD", LD_BACK / 2)
    assert not _completes_first_attempt("LD", 2 * LD_BACK)


def test_finding5_backwind_stops_ld_and_front_wind_stops_ud():
    """The pairing: a front wind that stops UD leaves LD alone, a backwind that stops LD leaves
    UD alone (the winds bracket the model's thresholds, 11 and 14 m/s on a 1 m/s grid)."""
    front, back = -1.25 * 2 * UD_FRONT, 1.5 * LD_BACK  # 12.5 m/s front, 16.5 m/s back
    assert _completes_first_attempt("UD", -UD_FRONT / 2)
    assert not _completes_first_attempt("UD", front)
    assert _completes_first_attempt("LD", front)
    assert not _completes_first_attempt("LD", back)
    assert _completes_first_attempt("UD", back)


@pytest.mark.xfail(
    strict=True,
    reason=(
        "out of reach (docs/findings.md, finding 5): first attempt, UD is first stopped by an "
        "11 m/s front wind (note 5, so not <= 10) and LD by a 14 m/s backwind, not >= 2 x 10; "
        "over 110 launch speeds and elevations (experiments/finding5_launch_scan.py) LD/UD <= 1.37"
    ),
)
def test_finding5_front_wind_stops_ud_within_a_factor_two_and_ld_twice_as_robust():
    """The note's ratio: UD stopped by a front wind of at most 2 x 5 m/s, while LD completes in
    a backwind twice that."""
    assert not _completes_first_attempt("UD", -2 * UD_FRONT)
    assert _completes_first_attempt("LD", 2 * 2 * UD_FRONT)


@pytest.mark.slow
def test_finding5_launch_scan_script_agrees_with_the_experiment(tmp_path):
    """experiments/finding5_launch_scan.py at finding 5's own launch gives the thresholds the
    tests above bracket (LD 14, UD 11 m/s; neither the other way), and its summary counts the
    pairing and the ratio from its rows."""
    import json

    from experiments import finding5_launch_scan as mod

    out = tmp_path / "scan.json"
    argv = ["--speeds", str(FINDING5_LAUNCH_SPEED), "--elevations", str(FINDING5_ELEVATION_DEG)]
    assert mod.main([*argv, "--jobs", "1", "--json", str(out)]) == 0
    (row,) = json.loads(out.read_text())["rows"]
    assert (row["LD_back"], row["UD_front"]) == (14.0, 11.0)
    assert row["LD_front"] is None and row["UD_back"] is None
    s = mod.summarise([row, dict(row, UD_back=3.0), dict(row, LD_back=20.0, UD_front=8.0)])
    assert s["with_the_notes_pairing"] == 2 and s["best_ratio"] == 2.5
