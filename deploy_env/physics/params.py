"""Physical parameters of the deploying aircraft, validated and packed for the compiled core.

Every field is in SI units.  The note (Djerassi & Viderman 1996) does not print its parameter
table (it lives in its Ref. 1, Djerassi & Kotzev 1995, not available), so each value is a
reasoned choice for a tube-launched UAV of the AeroVironment/BAE Coyote class (13 lb, 1.47 m
span); the reason stands beside each field (docs/MODEL.md, section 4, gives the class of
aircraft).

:class:`AircraftParams` is frozen; change a value with :meth:`AircraftParams.replace`, which
validates again.  :meth:`AircraftParams.pack` gives the flat ``float64`` vector that the
compiled dynamics read; its layout is the table ``PARAM_ROWS`` below (offsets ``PARAM.<name>``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from deploy_env import checks
from deploy_env.layout import packed_layout
from deploy_env.physics.geometry import CONFIGURATIONS, hinge_axis, hinge_rotation, stowed_frame

__all__ = ["AircraftParams", "PARAM", "PARAM_ROWS", "NP", "CONFIGURATIONS"]

# ---- layout of the packed parameter vector (read by the compiled dynamics) -----------------
PARAM_ROWS = (
    ("M_A", 1, "kg", "fuselage mass"),
    ("IA", 3, "kg m^2", "fuselage central principal inertia about a1, a2, a3"),
    ("M_W", 1, "kg", "wing mass"),
    ("IW", 3, "kg m^2", "wing central principal inertia in (b1, b2, b3)"),
    ("SPAN", 1, "m", "wing semispan (root to tip along b1)"),
    ("CHORD", 1, "m", "wing chord"),
    ("CG_SPAN", 1, "m", "wing mass centre from the hinge point along b1"),
    ("CG_CHORD", 1, "m", "wing mass centre from the hinge line along b2"),
    ("HINGE", 3, "m", "starboard hinge point from A* in A (port: y mirrored)"),
    ("LAM", 3, "1", "starboard hinge axis lambda_B in A (unit)"),
    ("STOWED", 9, "1", "stowed frame of B, row-major, columns b1 b2 b3 in A"),
    ("SPRING_T0", 1, "N m", "deployment spring preload torque"),
    ("SPRING_KT", 1, "N m/rad", "deployment spring rate"),
    ("K", 1, "N m/rad", "elastic (flapwise) spring rate (0 when rigid)"),
    ("C", 1, "N m s/rad", "elastic damping"),
    ("RIGID", 1, "flag", "1: rigid wings (q7, q8 removed), 0: elastic"),
    ("GAMMA0", 1, "rad", "lock angle"),
    ("RHO", 1, "kg/m^3", "air density"),
    ("G", 1, "m/s^2", "gravity"),
    ("NSTRIP", 1, "count", "strips per wing"),
    ("CLA", 1, "1/rad", "wing attached-flow normal-force slope"),
    ("SIN_ASTALL", 1, "1", "sine of the wing stall angle"),
    ("CN90", 1, "1", "wing normal-force coefficient at 90 deg"),
    ("CF", 1, "1", "wing skin-friction coefficient (both faces)"),
    ("BLEND", 1, "1/rad", "sharpness of the attached/post-stall blend"),
    ("CDX", 1, "1", "fuselage axial drag coefficient (frontal area)"),
    ("CDC", 1, "1", "fuselage cross-flow drag coefficient (planform area)"),
    ("FDIAM", 1, "m", "fuselage diameter"),
    ("FLEN", 1, "m", "fuselage length"),
    ("TAILX", 1, "m", "tail aerodynamic centre, x in A"),
    ("TAILS", 1, "m^2", "area of each tail plane (horizontal pair, vertical pair)"),
    ("TAILCLA", 1, "1/rad", "tail normal-force slope"),
    ("SIN_TAILSTALL", 1, "1", "sine of the tail stall angle"),
    ("DAMP", 3, "m^4", "fuselage rotational damping K_p, K_q, K_r"),
    ("AERO_ON", 1, "flag", "1: aerodynamics on (0 for conservation tests)"),
    ("GRAV_ON", 1, "flag", "1: gravity on"),
    ("TRANS_CAP", 1, "N m", "transmission (slip clutch) static torque capacity (inf: rigid)"),
    ("TRANS_KINETIC", 1, "N m", "kinetic (slipping) torque of the clutch (inf: rigid)"),
    ("SEATING", 1, "flag", "1: a stop's plastic impact also arrests the wing's elastic rate"),
    ("BODY_FLOW", 1, "flag", "1: the fuselage's potential cross-flow at the wing strips"),
    ("WAKE_RATIO", 1, "1", "cross-flow speed ratio inside the leeward near wake (1: none)"),
    ("WAKE_LEN", 1, "m", "length of the separated near wake behind the body axis"),
    ("MUNK", 1, "1", "apparent-mass factor difference k2 - k1 of the body (0: no Munk loads)"),
    ("BASE_RATIO", 1, "1", "base area over maximum cross-section area of the body"),
)
PARAM, NP = packed_layout("PARAM", PARAM_ROWS)


# The wing must outweigh the air its strips carry along: the 2-D apparent mass of a flat plate
# moving normal to itself, (pi/4) rho c^2 per metre of span, over the semispan s, at the upper
# limit of air_density (so a randomized density never makes a valid aircraft invalid).  The
# quasi-steady strip model has no apparent mass, and a lighter wing is outside it: its hinge's
# aerodynamic damping rate, about rho c s^2 |u9| / m, exceeds what RK4 integrates at the 5 ms
# step (issue 25: wing_mass = 0.001 kg, 0.003 kg diverge at the default geometry, 0.01 kg does
# not; the bound there is 0.0102 kg, the default wing 0.25 kg is 24 times it).
APPARENT_MASS_DENSITY = 2.0  # kg/m^3, the upper limit of air_density


def wing_apparent_mass(chord: float, semispan: float) -> float:
    """kg, (pi/4) rho c^2 s at rho = APPARENT_MASS_DENSITY: the least ``wing_mass``."""
    return APPARENT_MASS_DENSITY * math.pi / 4.0 * chord * chord * semispan


# name: (lo, hi, lo_open, unit) of every scalar field (checks.number: a bool or a string is
# not a number; finite; the message names the field, the range and the unit)
FIELD_RANGES = {
    "fuselage_mass": (1e-3, 1e3, True, "kg"),
    "fuselage_length": (1e-2, 1e2, True, "m"),
    "fuselage_diameter": (1e-3, 10.0, True, "m"),
    "wing_mass": (1e-4, 1e2, True, "kg"),  # and >= the apparent mass (APPARENT_MASS_DENSITY)
    "wing_semispan": (1e-2, 1e2, True, "m"),
    "wing_chord": (1e-3, 10.0, True, "m"),
    "air_density": (0.0, 2.0, False, "kg/m^3"),
    "gravity": (0.0, 30.0, False, "m/s^2"),
    "spring_preload": (0.0, 100.0, False, "N m"),
    "spring_rate": (0.0, 100.0, False, "N m/rad"),
    "wing_damping_ratio": (0.0, 2.0, False, ""),
    "wing_lift_slope": (0.0, 2 * math.pi * 1.5, False, "1/rad"),
    "wing_cn90": (0.0, 3.0, False, ""),
    "wing_friction": (0.0, 0.2, False, ""),
    "stall_blend": (1.0, 1000.0, False, "1/rad"),
    "fuselage_cd_axial": (0.0, 3.0, False, ""),
    "fuselage_cd_crossflow": (0.0, 3.0, False, ""),
    "tail_area": (0.0, 10.0, False, "m^2"),
    "tail_lift_slope": (0.0, 2 * math.pi * 1.5, False, "1/rad"),
    "wing_stall_deg": (1.0, 45.0, False, "deg"),
    "tail_stall_deg": (1.0, 45.0, False, "deg"),
    "tail_x": (-100.0, 100.0, False, "m"),
    "wing_incidence_deg": (-10.0, 10.0, False, "deg"),
    "launch_elevation_deg": (-90.0, 90.0, False, "deg"),
    "crossflow_wake_velocity_ratio": (0.0, 1.0, False, ""),
    "crossflow_wake_length": (0.5, 3.0, False, "fuselage diameters"),
    "munk_k2_minus_k1": (0.0, 1.0, False, ""),
    "body_base_area_ratio": (0.0, 1.0, False, ""),
}


@dataclass(frozen=True)
class AircraftParams:
    """Physical parameters (SI).  Values: reasoned Coyote-class choices (see module docstring).

    ``wing_stiffness = math.inf`` selects rigid wings: q7 and q8 are removed exactly (their
    speeds are constrained to zero), which is the model of the note's Figs. 4-7.
    """

    configuration: str = "LD"
    """"LD" (tip path dips below the root plane, leading edge up when stowed) or "UD"."""
    # --- fuselage A (rigid cylinder, Coyote-like) ---
    fuselage_mass: float = 5.4  # kg; 5.9 kg total less two 0.25 kg wings
    fuselage_inertia: tuple[float, float, float] = (0.010, 0.37, 0.37)
    """kg m^2 about a1, a2, a3; a 0.90 m x 0.10 m cylinder gives (0.007, 0.37, 0.37), roll
    raised for internal equipment."""
    fuselage_length: float = 0.90  # m
    fuselage_diameter: float = 0.10  # m
    # --- wings B, C (flat plates) ---
    wing_mass: float = 0.25  # kg each
    wing_semispan: float = 0.65  # m, root (hinge) to tip; span about 1.4 m deployed
    wing_chord: float = 0.10  # m
    wing_cg_chord_offset: float = 0.0
    """m, mass centre ahead (+) of the hinge line along b2; 0 for a uniform plate hinged at
    mid-chord."""
    hinge_point: tuple[float, float, float] = (-0.20, 0.05, 0.0)
    """m, starboard hinge from A's mass centre in A; the port one mirrored. Stowed, the tip
    reaches x = -0.20 + 0.65 = 0.45 m, the nose."""
    gamma0_deg: float = 120.0  # lock angle (note): 120 deg about a cube diagonal
    wing_incidence_deg: float = 0.0
    """deg, rigging incidence of the deployed wing on the fuselage (leading edge up), [-10, 10].
    The stowed wing stays flush with the fuselage side; the hinge axis and the sweep to the lock
    are those of the one rotation between the two poses (geometry.hinge_rotation)."""
    # --- deployment springs (torsion, preloaded) ---
    spring_preload: float = 1.0  # N m, T0: springs alone complete deployment in still air
    spring_rate: float = 0.3  # N m/rad, kT: torque falls to 0.37 N m at lock
    # --- elasticity of the wings (flapwise, about b2 at the root) ---
    wing_stiffness: float = math.inf
    """N m/rad, k.  Default rigid (math.inf), the model of the note's Figs. 4-7 (k = 1e7
    kgf-mm/rad, 9.8e4 N m/rad, "unrealistically high").  Elastic wings: 500 N m/rad is the
    reference value (about 19 Hz on the wing's root inertia), plausible range 1e2..1e4."""
    wing_damping_ratio: float = 0.02  # structural damping of a bolted aluminium/composite wing
    wing_seating: bool = True
    """True: the plastic impact of a stop (the lock at gamma0, the fold-back stop) seats the
    wing as a whole, arresting its elastic rate with its hinge rate; the elastic joint is free
    again right after (docs/MODEL.md, "Stiff-wing locks").  False: only the hinge is stopped
    and the wing keeps flapping (the lock impulse is then about half the rigid one at any k)."""
    tube_preload: bool = True
    """True: at launch the elastic joints carry the deployment-spring preload, reacted in the
    tube by the wall on the wing, and the wall's release excites the elastic mode
    (``simulate.tube_exit_deflection``); False: the wings leave the tube undeflected.
    No effect on rigid wings."""
    # --- air and gravity ---
    air_density: float = 1.225  # kg/m^3, ISA sea level (3000 m: 0.909)
    gravity: float = 9.80665  # m/s^2, standard gravity
    # --- wing aerodynamics (strip theory, flat plate over +-180 deg) ---
    n_strips: int = 8  # strips per wing (design: at least 8)
    wing_lift_slope: float = 2 * math.pi * 6.5 / (6.5 + 2)
    """1/rad, Helmbold/Prandtl a = 2 pi AR/(AR+2) for one panel of aspect ratio 6.5."""
    wing_stall_deg: float = 14.0  # thin flat plate stalls early, 12-15 deg (Hoerner)
    wing_cn90: float = 1.23  # Viterna-Corrigan: C_Dmax = 1.11 + 0.018 AR, AR = 6.5
    wing_friction: float = 0.01  # both faces, Re ~ 2e5, mostly laminar (2 x Blasius + margin)
    stall_blend: float = 30.0  # 1/rad, sigmoid sharpness (Beard & McLain 2012 use M = 50)
    # --- fuselage aerodynamics ---
    fuselage_cd_axial: float = 0.35  # on the frontal area, cylinder with ogive nose
    fuselage_cd_crossflow: float = 1.2  # Hoerner, subcritical circular cylinder
    tail_x: float = -0.40  # m, tail aerodynamic centre behind A's mass centre
    tail_area: float = 0.02
    """m^2 for each of the horizontal and vertical fin pairs: real fins (two fins of about 9 cm
    span and 11 cm chord at AR 1.5).  Their weathercock stiffness 2.69 x 0.02 x 0.40 = 0.0215 q
    per radian, less the body's Munk moment (0.0117 q, ``munk_k2_minus_k1``), is the 0.0099 q
    of a net 0.009 m^2 tail, close to the 0.008 m^2 that the model without Munk loads was
    calibrated to (docs/findings.md)."""
    tail_lift_slope: float = 2 * math.pi * 1.5 / (1.5 + 2)  # 1/rad, AR 1.5 fins
    tail_stall_deg: float = 20.0  # low aspect ratio fins stall late
    fuselage_damping: tuple[float, float, float] = (4.0e-4, 1.0e-3, 1.0e-3)
    """m^4, K in M_i = -rho |V| K_i omega_i / 2: roll from the cruciform fins
    (a_t S r^2 = 2.7 * 0.024 * 0.08^2); pitch and yaw of the body itself (the tail
    planes add their own damping)."""
    # --- transmission (note Eq. 3) with a slip clutch (docs/MODEL.md, "Transmission of finite
    # torque") ---
    transmission_torque_capacity: float = 2.0
    """N m, the static (breakaway) torque of the slip clutch in the transmission that couples
    the hinges; math.inf is the note's rigid transmission u10 = u9 (impulsive engagement,
    unlimited torque).  2.0 N m: 1.25 times the rigid transmission's peak torque in the note's
    reference sidewind of 13 m/s (1.62 N m), twice the spring preload (docs/MODEL.md)."""
    transmission_kinetic_ratio: float = 0.8
    """Slipping torque / static capacity of the clutch, in (0, 1]: mu_k / mu_s of dry metal
    clutch faces, 0.77-0.86 (docs/MODEL.md)."""
    # --- launch ---
    launch_elevation_deg: float = 0.0
    """deg, elevation of the launch tube: the aircraft leaves it pitched up by this angle with
    its velocity along the fuselage axis, [-90, 90]."""
    # --- the fuselage's flow field at the wings and its potential loads (docs/MODEL.md 2.4) ---
    body_flow_field: bool = True
    """Each wing strip sees the slender-body cross-flow about the fuselage (2-D potential flow
    about a circle of the fuselage's radius, tangential part: flank acceleration, upwash and
    sidewash; Munk 1924, NACA Report 1307).  The radial part is left to the plate (body-plus-
    plate rule, docs/MODEL.md 2.4)."""
    crossflow_wake_velocity_ratio: float = 0.3
    """Cross-flow speed inside the separated leeward near wake over the free cross-flow speed,
    [0, 1] (1: no wake).  Recirculating near wake of a subcritical circular cylinder: mean
    speeds of 0.2-0.4 of the free stream (Roshko 1954 / NACA TN 3169, Williamson 1996)."""
    crossflow_wake_length: float = 1.5
    """Length of that near wake behind the body axis, in fuselage diameters, [0.5, 3]: the
    formation length of a circular cylinder at Re = 1e4-1e5, 1-2 diameters (Williamson 1996)."""
    munk_k2_minus_k1: float = 0.92
    """k2 - k1 of the fuselage (Lamb's apparent-mass factors of a prolate spheroid of fineness
    ratio 9: 0.945 - 0.029 ... 0.960 - 0.021 for 8 ... 10), [0, 1]; 0 removes the Munk loads."""
    body_base_area_ratio: float = 0.2
    """Base area of the fuselage over its cross-section, [0, 1]: a boat-tail to a pusher hub of
    about 0.45 d.  Slender-body theory (Jorgensen, NASA TR R-474): the potential normal force
    (k2 - k1) q S_b sin 2a cos(a/2) and the moment (k2 - k1) q (Vol - S_b l_b) sin 2a cos(a/2)
    about A* (l_b: A* to the base); ratio 0 is Munk's closed airship hull."""
    # --- switches for validation ---
    aerodynamics: bool = True
    gravity_on: bool = True

    def __post_init__(self):
        self._validate()

    # ------------------------------------------------------------------ validation
    def _validate(self) -> None:
        checks.choice("configuration", self.configuration, sorted(CONFIGURATIONS))
        for name, (lo, hi, lo_open, unit) in FIELD_RANGES.items():
            checks.number(name, getattr(self, name), lo, hi, lo_open=lo_open, unit=unit)
        checks.number(
            "gamma0_deg", self.gamma0_deg, 0.0, 180.0, lo_open=True, hi_open=True, unit="deg"
        )
        m_min = wing_apparent_mass(float(self.wing_chord), float(self.wing_semispan))
        if float(self.wing_mass) < m_min:
            raise ValueError(
                f"wing_mass must be >= {m_min:.3g} kg, the apparent mass (pi/4) rho c^2 s of a "
                f"wing of chord {float(self.wing_chord):g} m and semispan "
                f"{float(self.wing_semispan):g} m at rho = {APPARENT_MASS_DENSITY:g} kg/m^3 (a "
                "lighter wing is outside the strip model and too stiff for its 5 ms step), "
                f"got {self.wing_mass!r}"
            )
        half = float(self.wing_chord) / 2
        checks.number("wing_cg_chord_offset", self.wing_cg_chord_offset, -half, half, unit="m")
        checks.integer("n_strips", self.n_strips, 1, 64)
        checks.flag("wing_seating", self.wing_seating)
        checks.flag("tube_preload", self.tube_preload)
        k = self.wing_stiffness
        if not (checks.is_number(k) and float(k) == math.inf):
            checks.number("wing_stiffness (math.inf for rigid wings)", k, 1.0, 1e7, unit="N m/rad")
        cap = self.transmission_torque_capacity
        if not (checks.is_number(cap) and float(cap) == math.inf):
            checks.number(
                "transmission_torque_capacity (math.inf for a rigid transmission)",
                cap,
                0.0,
                1e3,
                lo_open=True,
                unit="N m",
            )
        checks.number(
            "transmission_kinetic_ratio", self.transmission_kinetic_ratio, 0.0, 1.0, lo_open=True
        )
        checks.flag("aerodynamics", self.aerodynamics)
        checks.flag("gravity_on", self.gravity_on)
        checks.flag("body_flow_field", self.body_flow_field)
        i1, i2, i3 = checks.vector("fuselage_inertia", self.fuselage_inertia, 3, unit="kg m^2")
        if min(i1, i2, i3) <= 0 or i1 + i2 < i3 or i2 + i3 < i1 or i1 + i3 < i2:
            raise ValueError(
                "fuselage_inertia must be positive definite and satisfy the triangle "
                f"inequalities (each moment <= sum of the other two), got {self.fuselage_inertia!r}"
            )
        checks.vector("fuselage_damping", self.fuselage_damping, 3, 0.0, unit="m^4")
        hinge = checks.vector("hinge_point", self.hinge_point, 3, -10.0, 10.0, unit="m")
        checks.number("hinge_point[1] (starboard, y)", hinge[1], 0.0, 10.0, lo_open=True, unit="m")
        # store plain Python values: hashable, and equal whatever numpy scalar type came in
        scalars = (*FIELD_RANGES, "gamma0_deg", "wing_cg_chord_offset", "wing_stiffness")
        scalars += ("transmission_torque_capacity", "transmission_kinetic_ratio")
        plain = {name: float(getattr(self, name)) for name in scalars}
        plain |= {"n_strips": int(self.n_strips)}
        flags = ("aerodynamics", "gravity_on", "wing_seating", "tube_preload", "body_flow_field")
        plain |= {name: bool(getattr(self, name)) for name in flags}
        for name in ("fuselage_inertia", "fuselage_damping", "hinge_point"):
            plain[name] = tuple(float(v) for v in getattr(self, name))
        for name, value in plain.items():
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ derived values
    @property
    def rigid(self) -> bool:
        return math.isinf(self.wing_stiffness)

    @property
    def gamma0(self) -> float:
        """Lock angle, rad: ``gamma0_deg`` plus the change of the sweep that a rigging incidence
        makes (geometry.hinge_rotation; none at zero incidence)."""
        if self.wing_incidence_deg == 0.0:
            return math.radians(self.gamma0_deg)
        sweep = hinge_rotation(self.configuration, self.wing_incidence_deg)[1]
        return math.radians(self.gamma0_deg) + sweep - 2.0 * math.pi / 3.0

    @property
    def wing_inertia(self) -> tuple[float, float, float]:
        """Central inertia of a uniform thin plate in (b1 span, b2 chord, b3 normal), kg m^2."""
        m, s, c = self.wing_mass, self.wing_semispan, self.wing_chord
        return (m * c * c / 12.0, m * s * s / 12.0, m * (s * s + c * c) / 12.0)

    @property
    def wing_root_inertia(self) -> float:
        """Inertia of one wing about its root chord axis (the elastic axis), kg m^2."""
        return self.wing_inertia[1] + self.wing_mass * (self.wing_semispan / 2) ** 2

    @property
    def wing_damping(self) -> float:
        """Elastic damping c = 2 zeta sqrt(k I_root), N m s/rad (0 when rigid)."""
        if self.rigid:
            return 0.0
        return (
            2.0 * self.wing_damping_ratio * math.sqrt(self.wing_stiffness * self.wing_root_inertia)
        )

    @property
    def total_mass(self) -> float:
        return self.fuselage_mass + 2 * self.wing_mass

    def replace(self, **changes) -> AircraftParams:
        """A copy with some fields changed (validated again)."""
        names = {f.name for f in dataclasses.fields(self)}
        unknown = set(changes) - names
        if unknown:
            raise TypeError(
                f"unknown AircraftParams field(s) {sorted(unknown)}; known: {sorted(names)}"
            )
        return dataclasses.replace(self, **changes)

    def pack(self) -> np.ndarray:
        """The flat float64 vector read by the compiled dynamics (layout: ``PARAM_ROWS``): a new
        copy of the vector, which is computed once per instance (the instance is frozen, and
        ``replace`` makes a new one)."""
        packed = self.__dict__.get("_packed")
        if packed is None:
            packed = self._pack()
            object.__setattr__(self, "_packed", packed)
        return packed.copy()

    def _pack(self) -> np.ndarray:
        values = {
            "M_A": self.fuselage_mass,
            "IA": self.fuselage_inertia,
            "M_W": self.wing_mass,
            "IW": self.wing_inertia,
            "SPAN": self.wing_semispan,
            "CHORD": self.wing_chord,
            "CG_SPAN": self.wing_semispan / 2,
            "CG_CHORD": self.wing_cg_chord_offset,
            "HINGE": self.hinge_point,
            "LAM": hinge_axis(self.configuration, self.wing_incidence_deg),
            "STOWED": stowed_frame(self.configuration).ravel(),
            "SPRING_T0": self.spring_preload,
            "SPRING_KT": self.spring_rate,
            "K": 0.0 if self.rigid else self.wing_stiffness,
            "C": self.wing_damping,
            "RIGID": 1.0 if self.rigid else 0.0,
            "GAMMA0": self.gamma0,
            "RHO": self.air_density,
            "G": self.gravity,
            "NSTRIP": self.n_strips,
            "CLA": self.wing_lift_slope,
            "SIN_ASTALL": math.sin(math.radians(self.wing_stall_deg)),
            "CN90": self.wing_cn90,
            "CF": self.wing_friction,
            "BLEND": self.stall_blend,
            "CDX": self.fuselage_cd_axial,
            "CDC": self.fuselage_cd_crossflow,
            "FDIAM": self.fuselage_diameter,
            "FLEN": self.fuselage_length,
            "TAILX": self.tail_x,
            "TAILS": self.tail_area,
            "TAILCLA": self.tail_lift_slope,
            "SIN_TAILSTALL": math.sin(math.radians(self.tail_stall_deg)),
            "DAMP": self.fuselage_damping,
            "AERO_ON": 1.0 if self.aerodynamics else 0.0,
            "GRAV_ON": 1.0 if self.gravity_on else 0.0,
            "TRANS_CAP": self.transmission_torque_capacity,
            "TRANS_KINETIC": (
                math.inf
                if math.isinf(self.transmission_torque_capacity)
                else self.transmission_torque_capacity * self.transmission_kinetic_ratio
            ),
            "SEATING": 1.0 if self.wing_seating else 0.0,
            "BODY_FLOW": 1.0 if self.body_flow_field else 0.0,
            "WAKE_RATIO": self.crossflow_wake_velocity_ratio,
            "WAKE_LEN": self.crossflow_wake_length * self.fuselage_diameter,
            "MUNK": self.munk_k2_minus_k1,
            "BASE_RATIO": self.body_base_area_ratio,
        }
        p = np.empty(NP)
        for name, width, _unit, _meaning in PARAM_ROWS:
            at = getattr(PARAM, name)
            p[at : at + width] = values[name]
        return p
