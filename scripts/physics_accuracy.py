"""The accuracy half of ``scripts/bench_physics.py``: RK4 at ``default_substep`` against the
DOP853 reference over a sweep of winds, gammas, both configurations, rigid and k = 500 wings
(lock times, lock impulses, peak roll against their targets), its convergence order, the energy
drift against the step, and the elastic mode's frequencies against ``default_substep``'s.

Imported by that script after it has set ``NUMBA_NUM_THREADS``; not run on its own.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
import scipy.linalg as sla

from deploy_env.physics.constraints import FREE, LOCK, basis_matrix
from deploy_env.physics.dynamics import energy, mass_matrix_and_forces
from deploy_env.physics.integrator import default_substep
from deploy_env.physics.params import AircraftParams
from deploy_env.physics.simulate import Schedule, initial_state, simulate
from deploy_env.physics.state import NU, SPEED, STATE
from deploy_env.wind.field import wind_vector

CONTROL_DT = 5e-3  # the environment's control interval (s)
K_ELASTIC = 500.0  # the elastic wing's hinge stiffness (N m/rad)


class EventStorm(RuntimeError):
    """The reference integration met more events than its limit (a chattering contact)."""


def _guarded_reference(p, sched, wind, rec, limit=2000):
    """simulate(method='reference') with a cap on the number of events (it can chatter): the
    simulate module's ``apply_event`` wrapped for the run and put back (the package's
    ``deploy_env.physics.simulate`` is the function, so the module is taken from
    ``sys.modules``)."""
    simulate_module = sys.modules["deploy_env.physics.simulate"]
    original = simulate_module.apply_event
    count = [0]

    def guarded(k, x, t, *a):
        count[0] += 1
        if count[0] > limit:
            raise EventStorm(f"{count[0]} events, t = {t:.9f}")
        return original(k, x, t, *a)

    simulate_module.apply_event = guarded
    try:
        return simulate(p, sched, wind=wind, record_interval=rec, method="reference")
    finally:
        simulate_module.apply_event = original


def accuracy_sweep(quick):
    if quick:
        winds = [(0.0, 0.0, 0.0), (0.0, 10.0, 0.0), (0.0, 20.0, 0.0), (-10.0, 0.0, 0.0)]
        gammas = (0.0, 70.0)
    else:
        winds = [(0.0, float(s), 0.0) for s in (0, 5, 10, 15, 20)]
        winds += [(float(n), 0.0, 0.0) for n in (-10, -5, 5, 10)]
        winds += [(-5.0, 10.0, 0.0), (5.0, 10.0, 0.0), (-10.0, 15.0, 0.0)]
        gammas = (0.0, 45.0, 70.0, 120.0)
    cases = []
    worst = {"t_lock_s": 0.0, "impulse_rel": 0.0, "peak_roll_deg": 0.0}
    worst_case = {}
    for cfg in ("LD", "UD"):
        for label, k in (("rigid", math.inf), ("k500", K_ELASTIC)):
            p = AircraftParams(configuration=cfg, wing_stiffness=k)
            for gamma in gammas:
                for wind in winds:
                    sched = Schedule.fixed_gamma(gamma)
                    c0 = time.perf_counter()
                    a = simulate(p, sched, wind=wind, record_interval=CONTROL_DT)
                    c1 = time.perf_counter()
                    case = {"configuration": cfg, "wing": label, "gamma": gamma, "wind": wind}
                    try:
                        ref = _guarded_reference(p, sched, wind, CONTROL_DT)
                    except EventStorm as e:
                        case.update(reference="event storm: " + str(e), rk4_success=a.success)
                        cases.append(case)
                        continue
                    c2 = time.perf_counter()
                    case.update(
                        rk4_s=c1 - c0,
                        reference_s=c2 - c1,
                        rk4_success=a.success,
                        reference_success=ref.success,
                    )
                    errs = {}
                    for name in ("t_B", "t_C"):
                        va, vb = getattr(a, name), getattr(ref, name)
                        if va is not None and vb is not None:
                            errs[name] = abs(va - vb)
                        elif (va is None) != (vb is None):
                            errs[name] = math.inf
                    for name in ("I_B", "I_C"):
                        va, vb = getattr(a, name), getattr(ref, name)
                        errs[name] = abs(va - vb) / max(abs(vb), 1e-12) if vb or va else 0.0
                    errs["peak_roll_deg"] = abs(a.peak_roll_deg - ref.peak_roll_deg)
                    case["errors"] = errs
                    for w_key, names in (
                        ("t_lock_s", ("t_B", "t_C")),
                        ("impulse_rel", ("I_B", "I_C")),
                        ("peak_roll_deg", ("peak_roll_deg",)),
                    ):
                        for nm in names:
                            if nm in errs and errs[nm] > worst[w_key]:
                                worst[w_key] = errs[nm]
                                worst_case[w_key] = {k2: case[k2] for k2 in list(case)[:4]}
                    case["within_targets"] = bool(
                        all(errs.get(n, 0.0) < 1e-4 for n in ("t_B", "t_C"))
                        and all(errs[n] < 5e-3 for n in ("I_B", "I_C"))
                        and errs["peak_roll_deg"] < 0.1
                    )
                    cases.append(case)
    failing = [c for c in cases if c.get("within_targets") is False]
    storms = [c for c in cases if "reference" in c]
    return {
        "n_cases": len(cases),
        "max_errors": worst,
        "max_error_cases": worst_case,
        "targets": {"t_lock_s": 1e-4, "impulse_rel": 5e-3, "peak_roll_deg": 0.1},
        "n_outside_targets": len(failing),
        "outside_targets": failing,
        "reference_event_storms": storms,
        "cases": cases,
    }


def convergence_order():
    out = {}
    T = 0.1
    for label, k in (("rigid", math.inf), ("k500", K_ELASTIC)):
        p = AircraftParams(wing_stiffness=k)

        def q9(dt, p=p):
            r = simulate(p, Schedule(), wind=(0.0, 10.0, 0.0), t_final=T, dt=dt, record_interval=T)
            return r.states[-1, 9]

        fine = q9(T / 4096)
        ns = (10, 20, 40, 80, 160, 320)
        errs = [abs(q9(T / n) - fine) for n in ns]
        dts = [T / n for n in ns]
        slopes = list(np.diff(np.log(errs)) / np.diff(np.log(dts)))
        out[label] = {"dt": dts, "q9_error": errs, "local_slopes": slopes}
    return out


def energy_drift():
    """Energy drift over 1 s (aero and dampers off) against dt, relative to max kinetic energy."""
    out = {}
    for label, k in (("rigid", math.inf), ("k500", K_ELASTIC)):
        p = AircraftParams(wing_stiffness=k, wing_damping_ratio=0.0, aerodynamics=False)
        p = p.replace(spring_preload=p.spring_rate * math.radians(60.0))
        P = p.pack()
        x0 = initial_state(p, 5.0)
        q = np.array([0.99, 0.05, -0.08, 0.1])
        x0[3:7] = q / np.linalg.norm(q)
        x0[9], x0[10] = math.radians(50.0), math.radians(65.0)
        x0[STATE.U + SPEED.V + 1 : STATE.U + SPEED.U7] = [1.0, -2.0, 1.5, -0.7, 0.9]
        x0[STATE.U + SPEED.U9], x0[STATE.U + SPEED.U9 + 1] = 2.0, -1.5
        if not p.rigid:
            x0[7], x0[8], x0[STATE.U + SPEED.U7], x0[STATE.U + SPEED.U7 + 1] = (
                0.02,
                -0.01,
                0.5,
                -0.3,
            )
        rows = []
        d0 = default_substep(p)
        for dt in (d0, d0 / 2, 1e-3, 5e-4, 2.5e-4, 1e-4):
            r = simulate(
                p, Schedule(), x0=x0, t_final=1.0, dt=dt, record_interval=1e-2,
                stop_when_locked=False,
            )  # fmt: skip
            E = np.array([energy(s, P) for s in r.states])
            kin = []
            for s in r.states:
                M, _ = mass_matrix_and_forces(s, 0.0, P, wind_vector())
                kin.append(0.5 * s[STATE.U :] @ M @ s[STATE.U :])
            rows.append(
                {"dt": dt, "drift_rel_max_kinetic": float(np.abs(E - E[0]).max() / max(kin))}
            )
        out[label] = rows
    return out


def elastic_frequencies():
    """Highest natural frequency of the constrained linearized system (rad/s) over q9 = q10."""
    p = AircraftParams(wing_stiffness=K_ELASTIC)
    P = p.pack()
    from deploy_env.physics.integrator import elastic_omega_max

    assumed = elastic_omega_max(p)  # what default_substep uses
    K = np.zeros((NU, NU))
    K[6, 6] = K[7, 7] = p.wing_stiffness
    rows = []
    for qd in range(0, 121, 20):
        x = initial_state(p, 0.0)
        x[9] = x[10] = math.radians(qd)
        M, _ = mass_matrix_and_forces(x, 0.0, P, wind_vector())
        row = {"q_deg": qd}
        for name, mode in (("free", (FREE, FREE, 0)), ("engaged", (FREE, FREE, 1))):
            C = basis_matrix(np.array(mode, np.int64), False)
            w2 = sla.eigh(C.T @ K @ C, C.T @ M @ C, eigvals_only=True)
            row[name] = float(math.sqrt(max(w2)))
        rows.append(row)
    x = initial_state(p, 0.0)
    x[9] = x[10] = p.gamma0
    M, _ = mass_matrix_and_forces(x, 0.0, P, wind_vector())
    C = basis_matrix(np.array((LOCK, LOCK, 0), np.int64), False)
    locked = float(math.sqrt(max(sla.eigh(C.T @ K @ C, C.T @ M @ C, eigvals_only=True))))
    omega_max = max(max(r["free"], r["engaged"]) for r in rows + [{"free": locked, "engaged": 0}])
    dt = default_substep(p)
    return {
        "omega_max_used_by_default_substep": assumed,
        "by_angle": rows,
        "locked_both": locked,
        "omega_max": omega_max,
        "default_substep": dt,
        "omega_max_times_dt": omega_max * dt,
        "dt_for_0.35_over_omega_max": 0.35 / omega_max,
    }
