"""The fuselage's flow field at the wing strips and its potential (Munk) loads.

Slender-body theory, term by term with sources and parameter ranges in docs/MODEL.md 2.4: the
cross-flow about the body (tangential part of the 2-D circle flow, body-plus-plate rule), the
separated leeward near wake, and the body's potential normal force and moment (Munk 1924,
Jorgensen NASA TR R-474).  Called from ``aero.py``.
"""

from __future__ import annotations

import math

from numba import njit

from deploy_env.physics.params import PARAM

SURFACE_BLEND = 0.02  # relative width of the smooth maximum of r^2 and a^2 (1.4 % at r = a)
WAKE_EDGE = 0.03  # width of the wake's edges (the separated shear layers), in body radii
# exp(-t) < 2^-53 for t >= 37: then 1 + exp(-t) rounds to 1 and t + log1p(exp(-t)) to t, so
# the edges and the smooth maximum are exactly 1 and t there without calling exp (no number
# changes; most strips lie far outside the body and its wake)
SATURATED = 37.0
WAKE_FLOOR = 1e-12  # the wake's edges' product below which the strip is outside the wake
# an edge below WAKE_FLOOR on its own: 1 / (1 + exp(28)) = 6.9e-13, and the edge rises with t
EDGE_BELOW_FLOOR = -28.0


@njit(cache=True, inline="always")
def _logistic(t):
    """1 / (1 + exp(-t)): a smooth (C-infinity) edge, so that RK4 keeps its order."""
    if t < -50.0:
        return 0.0
    if t >= SATURATED:
        return 1.0
    return 1.0 / (1.0 + math.exp(-t))


@njit(cache=True, inline="always")
def body_crossflow_perturbation(P, xs, ys, zs, v, w, wA, radius, half_length):
    """Change (y, z components in A) of the air velocity at (xs, ys, zs) due to the fuselage:
    :func:`crossflow_perturbation_at` of the body's velocity ``v``, rate ``w`` and the wind
    ``wA`` (in A), with the wake parameters of ``P``."""
    return crossflow_perturbation_at(
        xs,
        ys,
        zs,
        wA[0] - v[0],
        wA[1],
        wA[2],
        v[1],
        v[2],
        w[1],
        w[2],
        P[PARAM.WAKE_RATIO],
        P[PARAM.WAKE_LEN],
        radius,
        half_length,
    )


@njit(cache=True, inline="always")
def crossflow_perturbation_at(
    xs, ys, zs, ux, wA1, wA2, v1, v2, w1, w2, ratio, wake_len, radius, half_length
):
    """:func:`body_crossflow_perturbation` on scalars (the strip loop's form: no array is
    touched per strip, so the compiled loop holds no reference counting); ``ux`` = wA[0] -
    v[0], the axial air velocity, < 0 when the nose leads.

    At body station xs the flow normal to the axis is the 2-D flow of the local cross-flow U
    (the air relative to the axis point (xs, 0, 0)) about a circle of the body's radius a.  Its
    perturbation (a^2/r^2) (U - 2 (U.e) e) is split into a radial part -(a^2/r^2) (U.e) e, left
    to the plate (body-plus-plate rule), and the tangential part (a^2/r^2) (U.t) t that is kept
    (flank acceleration, upwash, sidewash).  Inside the separated leeward near wake (behind the
    axis, within one radius of it, up to ``WAKE_LEN``; smooth edges) the cross-flow is reduced
    to the fraction ``WAKE_RATIO`` of U; the wake develops along the body as 1 - exp(-travel/d),
    travel = the cross-flow distance covered since the leading end (impulsive-flow analogy,
    Allen & Perkins NACA Report 1048).
    """
    uy = wA1 - (v1 + w2 * xs)
    uz = wA2 - (v2 - w1 * xs)
    r2 = ys * ys + zs * zs
    a2 = radius * radius
    if r2 <= 1e-6 * a2:  # (never reached: the strips lie outside the body)
        return -uy, -uz
    # k = a^2 / r^2 outside the body; a bent stowed wing may dip inside r = a, where the surface
    # value k = 1 holds: a smooth maximum of r^2 and a^2 (softplus, width SURFACE_BLEND a^2)
    t = (r2 - a2) / (SURFACE_BLEND * a2)
    if t >= SATURATED:
        soft = t
    elif t > 0.0:
        soft = t + math.log1p(math.exp(-t))
    else:
        soft = math.log1p(math.exp(t))
    k = a2 / (a2 + SURFACE_BLEND * a2 * soft)
    ut = (-zs * uy + ys * uz) / r2  # (U . t) / r with t = (-z, y) / r
    dy = -k * ut * zs
    dz = k * ut * ys
    u2 = uy * uy + uz * uz
    if ratio < 1.0 and u2 > 0.0:
        un = math.sqrt(u2)
        down = (ys * uy + zs * uz) / un  # along the cross-flow, from the axis
        edge = WAKE_EDGE * radius
        # the wake's three edges; their product is applied only above WAKE_FLOOR, and each
        # factor lies in [0, 1], so one edge below it (t < EDGE_BELOW_FLOOR) settles the
        # strip without an exp: the same result as the full product
        t_behind = down / edge
        inside = 0.0
        if t_behind >= EDGE_BELOW_FLOOR:
            t_before_end = (wake_len - down) / (2.0 * edge)
            if t_before_end >= EDGE_BELOW_FLOOR:
                lateral = abs(ys * uz - zs * uy) / un
                t_beside = (radius - lateral) / edge
                if t_beside >= EDGE_BELOW_FLOOR:
                    inside = _logistic(t_behind) * _logistic(t_before_end)
                    inside *= _logistic(t_beside)
        if inside > WAKE_FLOOR:
            lead = half_length - xs if ux <= 0.0 else xs + half_length
            travel = max(lead, 0.0) * un
            aux = abs(ux) * 2.0 * radius
            develop = 1.0 if travel >= 50.0 * aux else 1.0 - math.exp(-travel / aux)
            c = (1.0 - ratio) * inside * develop
            # the reduced cross-flow: U + dU -> (1 - c) (U + dU)
            dy = dy - c * (uy + dy)
            dz = dz - c * (uz + dz)
    return dy, dz


@njit(cache=True, inline="always")
def munk_loads(P, Va0, Va1, Va2, speed, rho, f):
    """Slender-body potential loads of the body (Jorgensen NASA TR R-474), into f.

    With V = airspeed of A* (V1 axial): the normal force (k2 - k1) rho S_b V1 V_perp cos(a/2)
    against V_perp at A*, and the moment about A* (k2 - k1) rho (Vol - S_b l_b) V1 (V x a1)
    cos(a/2), destabilizing (Munk 1924); a = incidence, Vol = pi d^2 L/4, l_b = L/2.
    """
    kmunk = P[PARAM.MUNK]
    if kmunk <= 0.0 or speed <= 0.0:
        return
    d = P[PARAM.FDIAM]
    length = P[PARAM.FLEN]
    area = 0.25 * math.pi * d * d
    cos_half = math.sqrt(max(0.0, 0.5 * (1.0 + Va0 / speed)))  # cos(a/2)
    base = P[PARAM.BASE_RATIO] * area
    kf = kmunk * rho * Va0 * cos_half
    f[1] -= kf * base * Va1
    f[2] -= kf * base * Va2
    km = kf * (area * length - base * 0.5 * length)
    f[4] += km * Va2
    f[5] -= km * Va1
