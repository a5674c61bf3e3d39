"""The fuselage's flow field at the wing strips, its Munk loads and the rigging incidence.

Each quantity is checked against the textbook value it stands for, computed here independently
(docs/MODEL.md, "The fuselage's flow field and Munk loads"); ``tests/test_oracle.py`` checks the
whole of f, these terms included, against a second implementation in ``tests/oracle_kane.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from deploy_env import AircraftParams
from deploy_env.physics.bodyflow import body_crossflow_perturbation
from deploy_env.physics.dynamics import mass_matrix_and_forces
from deploy_env.physics.geometry import deployed_frame, hinge_rotation, rotation, stowed_frame
from deploy_env.physics.kinematics import euler_321
from deploy_env.physics.simulate import initial_state
from deploy_env.physics.state import STATE
from deploy_env.wind.field import wind_vector

U0 = STATE.U

P0 = AircraftParams()
A = P0.fuselage_diameter / 2
HALF = P0.fuselage_length / 2


def _perturbation(params, point, body_velocity, omega=(0.0, 0.0, 0.0)):
    P = params.pack()
    v = np.asarray(body_velocity, float)
    return body_crossflow_perturbation(P, *point, v, np.asarray(omega, float), np.zeros(3), A, HALF)


NO_WAKE = P0.replace(crossflow_wake_velocity_ratio=1.0)


@pytest.mark.parametrize("y_over_a", [1.2, 1.5, 3.0, 8.0])
def test_upwash_in_the_wing_plane_is_the_slender_body_value(y_over_a):
    """Body at incidence alpha: the air's normal velocity at span station y of the wing plane is
    V sin(alpha) (1 + a^2/y^2) (Beskin upwash, NACA Report 1307)."""
    V, alpha = 30.0, math.radians(8.0)
    y = y_over_a * A
    dy, dz = _perturbation(NO_WAKE, (-0.2, y, 0.0), (V * math.cos(alpha), 0.0, V * math.sin(alpha)))
    u_free = -V * math.sin(alpha)  # air relative to the body, along a3 (from below: < 0)
    assert dy == pytest.approx(0.0, abs=1e-15)
    # (rel 1e-9: the smooth maximum of r^2 and a^2 leaves exp(-22) at y = 1.2 a)
    assert u_free + dz == pytest.approx(u_free * (1.0 + 1.0 / y_over_a**2), rel=1e-9)


@pytest.mark.parametrize("r_over_a", [0.2, 0.6, 0.9, 1.0])
def test_inside_the_body_the_surface_value_holds(r_over_a):
    """A bent stowed wing may dip inside the body's circle: the kept perturbation is then about
    its surface value (upwash factor 2 at most), not the singular a^2/r^2."""
    V, alpha = 30.0, math.radians(8.0)
    _, dz = _perturbation(
        NO_WAKE, (-0.2, r_over_a * A, 0.0), (V * math.cos(alpha), 0.0, V * math.sin(alpha))
    )
    ratio = dz / (-V * math.sin(alpha))
    assert 0.98 < ratio <= 1.0


def test_stowed_windward_plate_sees_the_free_cross_flow():
    """Body-plus-plate: the plate flush on the windward flank is not shielded (no radial
    blockage; the full potential flow would give a stagnation point there)."""
    V, beta = 30.0, math.radians(20.0)
    v_body = (V * math.cos(beta), V * math.sin(beta), 0.0)  # air from starboard
    for x in (-0.15, 0.1, 0.4):
        dy, dz = _perturbation(P0, (x, A, 0.0), v_body)
        assert dy == pytest.approx(0.0, abs=1e-15) and dz == pytest.approx(0.0, abs=1e-15)


def test_flank_speed_is_twice_the_cross_flow():
    """Potential flow about a circle: the tangential speed on its surface at 90 deg from the
    stagnation line is 2 U (here on top of the body in sideslip)."""
    V, beta = 20.0, math.radians(15.0)
    u_free = -V * math.sin(beta)
    dy, dz = _perturbation(NO_WAKE, (0.0, 0.0, -A), (V * math.cos(beta), V * math.sin(beta), 0.0))
    # on the surface itself the smooth maximum of r^2 and a^2 lowers a^2/r^2 by 1.4 %
    assert u_free + dy == pytest.approx(2.0 * u_free, rel=1e-2)
    assert abs(u_free + dy) < abs(2.0 * u_free)
    assert dz == pytest.approx(0.0, abs=1e-15)


def test_leeward_wake_reduces_the_cross_flow_to_its_ratio():
    """Behind the body on the cross-flow's line, far from the leading end, the cross-flow is the
    wake's fraction of the free one; ahead of the body, or near the nose in a nearly axial
    flow, it is not reduced."""
    ratio = P0.crossflow_wake_velocity_ratio
    V, beta = 30.0, math.radians(30.0)
    v_body = (V * math.cos(beta), V * math.sin(beta), 0.0)
    u_free = -V * math.sin(beta)  # air moves toward -a2: the wake lies at y < 0
    dy, dz = _perturbation(P0, (-0.3, -1.5 * A, 0.0), v_body)
    # developed as 1 - exp(-travel / d): cross-flow travel from the nose, 0.75 m x tan(beta)
    developed = 1.0 - math.exp(-(HALF + 0.3) * math.tan(beta) / (2 * A))
    assert u_free + dy == pytest.approx(u_free * (1 - (1 - ratio) * developed), rel=1e-9)
    assert dz == pytest.approx(0.0, abs=1e-15)
    dy, _ = _perturbation(P0, (-0.3, 1.5 * A, 0.0), v_body)  # windward: radial, no change
    assert dy == pytest.approx(0.0, abs=1e-12)
    # at 1 cm behind the nose and 2 deg of sideslip the wake has not formed (1 - exp(-0.0035))
    b2 = math.radians(2.0)
    v2 = (V * math.cos(b2), V * math.sin(b2), 0.0)
    dy, _ = _perturbation(P0, (HALF - 0.01, -1.5 * A, 0.0), v2)
    assert abs(dy) < 0.01 * V * math.sin(b2)
    # beyond the formation length the flow is not reduced (and on the line of U the kept,
    # tangential perturbation is zero)
    far = P0.crossflow_wake_length * P0.fuselage_diameter + 10 * A
    dy, _ = _perturbation(P0, (-0.3, -far, 0.0), v_body)
    assert abs(dy) < 1e-9


def _aero_f(params, v_body, omega=(0.0, 0.0, 0.0)):
    x = np.zeros(21)
    x[3] = 1.0
    x[U0 : U0 + 3] = v_body
    x[U0 + 3 : U0 + 6] = omega
    _, f = mass_matrix_and_forces(x, 0.0, params.pack(), wind_vector())
    return f


@pytest.mark.parametrize("alpha_deg", [5.0, 20.0, 60.0, 150.0])
def test_munk_loads_are_jorgensens_slender_body_terms(alpha_deg):
    """Pitch: moment (k2 - k1) q (Vol - S_b l/2) sin 2a cos(a/2) nose up for 0 < a < 90 deg,
    normal force (k2 - k1) q S_b sin 2a cos(a/2) upward; yaw the same with sideslip."""
    p = P0.replace(gravity_on=False)
    off = p.replace(munk_k2_minus_k1=0.0)
    V, a = 25.0, math.radians(alpha_deg)
    q = 0.5 * p.air_density * V * V
    s_max = math.pi * p.fuselage_diameter**2 / 4
    s_b = p.body_base_area_ratio * s_max
    vol_arm = s_max * p.fuselage_length - s_b * p.fuselage_length / 2
    shape = p.munk_k2_minus_k1 * q * math.sin(2 * a) * math.cos(a / 2)
    df = _aero_f(p, (V * math.cos(a), 0.0, V * math.sin(a))) - _aero_f(
        off, (V * math.cos(a), 0.0, V * math.sin(a))
    )
    np.testing.assert_allclose(df[[0, 1, 3, 5, 6, 7, 8, 9]], 0.0, atol=1e-12)
    assert df[4] == pytest.approx(shape * vol_arm, rel=1e-12)
    assert df[2] == pytest.approx(-shape * s_b, rel=1e-12)
    # sideslip: the body moving toward +a2 is turned further broadside (nose toward -a2)
    dfy = _aero_f(p, (V * math.cos(a), V * math.sin(a), 0.0)) - _aero_f(
        off, (V * math.cos(a), V * math.sin(a), 0.0)
    )
    assert dfy[5] == pytest.approx(-shape * vol_arm, rel=1e-12)
    assert dfy[1] == pytest.approx(-shape * s_b, rel=1e-12)


def test_munk_moment_outweighs_nothing_at_zero_incidence_and_fins_restore():
    """The net static pitch stiffness of the default body and fins is stabilising (a real fin
    size against the Munk moment), and the Munk part is its destabilising share."""
    p = P0.replace(gravity_on=False)
    V, a = 30.0, math.radians(2.0)
    v = (V * math.cos(a), 0.0, V * math.sin(a))
    assert _aero_f(p, v)[4] < 0.0  # nose down: stable
    assert _aero_f(p.replace(munk_k2_minus_k1=0.0), v)[4] < _aero_f(p, v)[4]


@pytest.mark.parametrize("configuration", ["LD", "UD"])
@pytest.mark.parametrize("incidence", [-6.0, 0.0, 4.0])
def test_rigged_incidence_is_one_hinge_rotation_from_the_flush_stowage(configuration, incidence):
    axis, sweep = hinge_rotation(configuration, incidence)
    assert np.linalg.norm(axis) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(
        rotation(axis, sweep) @ stowed_frame(configuration), deployed_frame(incidence), atol=1e-13
    )
    b2 = deployed_frame(incidence)[:, 1]
    assert math.degrees(math.atan2(-b2[2], b2[0])) == pytest.approx(incidence, abs=1e-12)
    p = AircraftParams(configuration=configuration, wing_incidence_deg=incidence)
    assert p.gamma0 - math.radians(p.gamma0_deg) == pytest.approx(sweep - 2 * math.pi / 3)


def test_launch_elevation_pitches_the_launch_state_with_the_velocity_along_the_axis():
    x = initial_state(P0.replace(launch_elevation_deg=45.0), 12.0)
    roll, pitch, yaw = euler_321(x)
    assert pitch == pytest.approx(math.radians(45.0), abs=1e-14)
    assert roll == pytest.approx(0.0, abs=1e-14) and yaw == pytest.approx(0.0, abs=1e-14)
    np.testing.assert_allclose(x[U0 : U0 + 3], (12.0, 0.0, 0.0))


@pytest.mark.parametrize(
    "field, value, allowed",
    [
        ("crossflow_wake_velocity_ratio", 1.5, r"\[0, 1\]"),
        ("crossflow_wake_length", 0.1, r"\[0.5, 3\]"),
        ("munk_k2_minus_k1", -0.1, r"\[0, 1\]"),
        ("body_base_area_ratio", math.nan, r"\[0, 1\]"),
        ("wing_incidence_deg", 12.0, r"\[-10, 10\]"),
        ("launch_elevation_deg", 95.0, r"\[-90, 90\]"),
    ],
)
def test_bad_values_name_the_field_and_its_range(field, value, allowed):
    with pytest.raises(ValueError, match=field + ".*" + allowed):
        AircraftParams(**{field: value})


def _reference_perturbation(params, point, v, w, wind):
    """The cross-flow perturbation written out as docs/MODEL.md 2.4 states it: the kept
    tangential part, then the wake's reduction with the full product of its three logistic
    edges (every edge evaluated), applied where that product exceeds 1e-12."""
    xs, ys, zs = point
    radius, half_length = A, HALF
    ratio = params.crossflow_wake_velocity_ratio
    wake_len = params.crossflow_wake_length * params.fuselage_diameter
    ux = wind[0] - v[0]
    uy = wind[1] - (v[1] + w[2] * xs)
    uz = wind[2] - (v[2] - w[1] * xs)
    r2, a2 = ys * ys + zs * zs, radius * radius
    t = (r2 - a2) / (0.02 * a2)
    soft = t if t >= 37.0 else (t + math.log1p(math.exp(-t)) if t > 0 else math.log1p(math.exp(t)))
    k = a2 / (a2 + 0.02 * a2 * soft)
    ut = (-zs * uy + ys * uz) / r2
    dy, dz = -k * ut * zs, k * ut * ys
    un = math.sqrt(uy * uy + uz * uz)
    down = (ys * uy + zs * uz) / un
    lateral = abs(ys * uz - zs * uy) / un
    edge = 0.03 * radius

    def logistic(s):
        return 0.0 if s < -50.0 else (1.0 if s >= 37.0 else 1.0 / (1.0 + math.exp(-s)))

    inside = logistic(down / edge) * logistic((wake_len - down) / (2.0 * edge))
    inside *= logistic((radius - lateral) / edge)
    if inside > 1e-12:
        lead = half_length - xs if ux <= 0.0 else xs + half_length
        travel, aux = max(lead, 0.0) * un, abs(ux) * 2.0 * radius
        develop = 1.0 if travel >= 50.0 * aux else 1.0 - math.exp(-travel / aux)
        c = (1.0 - ratio) * inside * develop
        dy, dz = dy - c * (uy + dy), dz - c * (uz + dz)
    return dy, dz


def test_the_wake_edges_skipped_below_the_floor_change_nothing():
    """The strip loop skips the wake's remaining edges once one edge alone lies below the
    floor (t < -28); on points swept across every edge's transition (behind, at the wake's end,
    beside it, and where an edge is small but not zero), the result is the full product's to
    the last bit."""
    rng = np.random.default_rng(7)
    V, beta = 30.0, math.radians(25.0)
    v = np.array([V * math.cos(beta), V * math.sin(beta), 1.5])
    w = np.array([0.3, -0.8, 1.1])
    edge = 0.03 * A
    wake_len = P0.crossflow_wake_length * P0.fuselage_diameter
    n, skipped, reduced = 0, 0, 0
    for down in np.concatenate(
        [np.linspace(-60, 40, 41) * edge, wake_len + np.linspace(-80, 120, 41) * edge]
    ):
        for lateral in np.concatenate([np.linspace(-60, 40, 21) * edge + A, [0.2 * A, -0.5 * A]]):
            xs = float(rng.uniform(-HALF, HALF))
            uy = -(v[1] + w[2] * xs)
            uz = -(v[2] - w[1] * xs)
            un = math.hypot(uy, uz)
            e, lat = (uy / un, uz / un), (-uz / un, uy / un)  # along and across U
            ys = float(down * e[0] + lateral * lat[0])
            zs = float(down * e[1] + lateral * lat[1])
            got = _perturbation(P0, (xs, ys, zs), v, w)
            want = _reference_perturbation(P0, (xs, ys, zs), v, w, (0.0, 0.0, 0.0))
            assert got == want, (xs, ys, zs, got, want)
            t = (down / edge, (wake_len - down) / (2 * edge), (A - abs(lateral)) / edge)
            skipped += min(t) < -28.0 and min(t) >= -50.0
            reduced += min(t) >= -28.0
            n += 1
    assert skipped > 50 and reduced > 50, (n, skipped, reduced)
