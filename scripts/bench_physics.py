"""Cost and accuracy of the physics core (dynamics, constraints, RK4 with located events).

Measures, after a warm-up that triggers (or loads) the numba compilation:

* one right-hand side ``rk4.derivative`` (mass matrix and forces, constrained solve,
  kinematics) for one state, called in a compiled loop (no Python overhead) and from Python;
  its parts alone (``mass_matrix_and_forces_into``, ``constrained_solve``), one RK4 step and one
  evaluation of the eight event functions; and ``derivative_batch`` at N = 1, 16, 256, 1024
  (time per state);
* one whole deployment (launch to both wings locked), rigid wings and k = 500 N m/rad, gamma =
  0, 70, 120 deg, 10 m/s sidewind: CPU (``time.process_time``) and wall time, median over
  repetitions, for (a) a compiled driver calling ``advance`` per 5 ms control interval as the
  environment does, (b) the same loop in Python, (c) ``simulate()`` with its defaults (which
  records every 1 ms and so steps at most 1 ms); targets (a): <= 3 ms rigid, <= 10 ms k = 500;
* where the time of (a) goes: RHS evaluations (M and f, constrained solve, the rest), event
  functions at step ends, and event location and application (the remainder);
* what each term of the model costs (each row one more term off: the leeward wake, the body
  flow field, the Munk loads, the aerodynamics): one assembly of M and f, one right-hand side
  (released and engaged), and whole
  deployments and the vector env's step with the batch's compiled step in it
  (``term_costs_whole``); the assemblies per env step by what asks for them (counted with the
  kernels run as plain Python);
* the accuracy of RK4 at ``default_substep`` (stepped per 5 ms like the environment) against the
  DOP853 reference over a sweep of winds, gammas, both configurations, rigid and k = 500: lock
  times, lock impulses, peak roll (targets 1e-4 s, 0.5 %, 0.1 deg); the convergence order; the
  energy drift against the step; the elastic mode frequencies against ``default_substep``'s
  (``scripts/physics_accuracy.py``).

Single core by default: NUMBA_NUM_THREADS=1 is set before numba is imported (``--threads N``
to change; the batched kernels are ``parallel=True``).  Prints a summary and writes JSON
(default ``results/bench_physics.json``).

    python scripts/bench_physics.py [--out results/bench_physics.json] [--quick] [--threads 1]
"""

from __future__ import annotations

import os
import sys
from pathlib import Path


def _threads_word(argv):
    """The word after --threads, read before anything imports numba (NUMBA_NUM_THREADS must
    be set first); the parser below validates it."""
    for i, word in enumerate(argv):
        if word == "--threads" and i + 1 < len(argv):
            return argv[i + 1]
        if word.startswith("--threads="):
            return word.split("=", 1)[1]
    return "1"


if __name__ == "__main__" and _threads_word(sys.argv[1:]).isdigit():
    os.environ["NUMBA_NUM_THREADS"] = str(max(1, int(_threads_word(sys.argv[1:]))))

PUBLIC_CASES = {  # (wing stiffness N m/rad, gamma deg, sidewind m/s): the public-API deployments
    "rigid_gamma70_sw13": (float("inf"), 70.0, 13.0),
    "k500_gamma70_sw13": (500.0, 70.0, 13.0),
    "rigid_gamma120_sw13": (float("inf"), 120.0, 13.0),
}


def public_deployments(reps: int) -> dict:
    """CPU ms (median and minimum over ``reps``) of one deployment through the public API that
    every checkout has: ``simulate(AircraftParams(wing_stiffness=k), Schedule.fixed_gamma(g),
    wind=(0, v, 0), record_interval=5e-3)``, launch to both wings locked (one ``advance`` per
    5 ms record, as the environment steps)."""
    import statistics
    import time

    from deploy_env import AircraftParams, Schedule, simulate

    out = {}
    for name, (k, g, v) in PUBLIC_CASES.items():
        p, sched = AircraftParams(wing_stiffness=k), Schedule.fixed_gamma(g)

        def run(p=p, sched=sched, v=v):
            return simulate(p, sched, wind=(0.0, v, 0.0), record_interval=5e-3)

        r = run()  # compile / load
        times = []
        for _ in range(reps):
            c0 = time.process_time()
            run()
            times.append(1e3 * (time.process_time() - c0))
        out[name] = {
            "cpu_ms_median": statistics.median(times),
            "cpu_ms_min": min(times),
            "t_B": float(r.t_B),
            "t_C": float(r.t_C),
        }
    return out


def _child(argv) -> int:
    """``--child OUT REPS``: the public deployments of whichever checkout is imported."""
    import json

    Path(argv[0]).write_text(json.dumps(public_deployments(int(argv[1]))))
    return 0


if __name__ == "__main__" and sys.argv[1:2] == ["--child"]:
    raise SystemExit(_child(sys.argv[2:]))


def count_assemblies(policy: str, steps: int) -> dict:
    """Assemblies of M and f per env step of ``deploy_env/WingDeploy-v2`` (random or always
    engaged actions), by what asked for them.  Run with NUMBA_DISABLE_JIT=1 (the same code as
    plain Python, so every call can be counted; the numbers do not depend on the compiler)."""
    import collections
    import traceback

    import gymnasium as gym
    import numpy as np

    import deploy_env  # noqa: F401
    import deploy_env.physics.cache as cache_module

    counts = collections.Counter()
    assemble = cache_module.mass_matrix_and_forces_into
    kinds = (  # the innermost named caller wins
        ("locate_crossing", "event location (partial steps)"),
        ("earliest_crossing", "earlier crossings before a cut"),
        ("hidden_angle_crossing", "turning points of hinge angles"),
        ("apply_event", "event application, contacts, clutch"),
        ("set_transmission", "engage / release (the action)"),
        ("reset_one", "reset"),
        ("observe_one", "observation (avionics)"),
        ("all_events", "event functions at a sub-step's end (clutch torque)"),
        ("rk4_from_k1", "RK4 stages 2-4"),
        ("advance", "RK4 stage 1 (not shared)"),
    )

    def counted(*args):
        names = [f.name for f in traceback.extract_stack(limit=16)]
        for fn, label in kinds:
            if fn in names:
                counts[label] += 1
                break
        else:
            counts["other"] += 1
        return assemble(*args)

    cache_module.mass_matrix_and_forces_into = counted
    env = gym.make("deploy_env/WingDeploy-v2").unwrapped
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    episodes = 0
    for _ in range(steps):
        a = int(rng.integers(2)) if policy == "random" else 1
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            episodes += 1
            env.reset()
    per = {k: v / steps for k, v in counts.most_common()}
    return {
        "steps": steps,
        "episodes": episodes,
        "per_step": per,
        "total_per_step": sum(per.values()),
    }


if __name__ == "__main__" and sys.argv[1:2] == ["--count-child"]:
    import json

    Path(sys.argv[2]).write_text(
        json.dumps({pol: count_assemblies(pol, 600) for pol in ("random", "engaged")})
    )
    raise SystemExit(0)

from deploy_env import cli  # noqa: E402  (imports numba)

ROOT = Path(__file__).resolve().parents[1]


def _parse():
    ap = cli.Parser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--out",
        type=lambda text: cli.output_file(text if Path(text).is_absolute() else ROOT / text),
        default="results/bench_physics.json",
        help="JSON output path (relative: to the repository)",
    )
    ap.add_argument("--quick", action="store_true", help="small sweep, fewer repetitions")
    ap.add_argument(
        "--threads", type=cli.int_in(1, 256), default=1, help="NUMBA_NUM_THREADS (default 1)"
    )
    ap.add_argument("--no-sweep", action="store_true", help="skip the accuracy sweep")
    ap.add_argument(
        "--against",
        metavar="REF",
        help="another checkout (a directory or a git revision): only the public-API "
        "deployments, side by side, alternating --rounds rounds",
    )
    ap.add_argument("--rounds", type=cli.int_in(1, 100), default=4)
    ap.add_argument("--reps", type=cli.int_in(3, 10_000), default=51, help="deployments per round")
    return ap.parse_args()


ARGS = _parse() if __name__ == "__main__" else None

import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numba  # noqa: E402
import numpy as np  # noqa: E402
from numba import njit  # noqa: E402
from physics_accuracy import (  # noqa: E402
    CONTROL_DT,
    K_ELASTIC,
    accuracy_sweep,
    convergence_order,
    elastic_frequencies,
    energy_drift,
)

from deploy_env.files import atomic_write  # noqa: E402
from deploy_env.physics.cache import new_cache  # noqa: E402
from deploy_env.physics.constraints import (  # noqa: E402
    FREE,
    LOCK,
    constrained_solve,
    hinge_columns,
)
from deploy_env.physics.dynamics import mass_matrix_and_forces, mass_matrix_and_forces_into  # noqa: E402
from deploy_env.physics.events import NE, all_events  # noqa: E402
from deploy_env.physics.integrator import advance, default_substep, derivative_batch, new_metrics  # noqa: E402
from deploy_env.physics.params import AircraftParams  # noqa: E402
from deploy_env.physics.rk4 import derivative, rk4_step  # noqa: E402
from deploy_env.physics.simulate import Schedule, initial_state, simulate  # noqa: E402
from deploy_env.physics.state import NU, NX, SPEED, STATE  # noqa: E402
from deploy_env.wind.field import wind_vector  # noqa: E402

TARGET_RIGID_S = 1e-3  # one deployment, CPU median, quiet machine
TARGET_ELASTIC_S = 3e-3


# ----------------------------------------------------------------------------- compiled loops
@njit
def _loop_derivatives(X, P, W, mode, rigid, n):
    """n right-hand sides (assembly, constrained solve, kinematics) at each of the states X."""
    xd = np.empty(NX)
    acc = 0.0
    for i in range(n):
        for j in range(X.shape[0]):
            derivative(X[j], 1e-9 * i, P, W, mode, rigid, xd)
            acc += xd[STATE.U + SPEED.U9]
    return acc


@njit
def _loop_mass_forces(X, P, W, n):
    """n assemblies of M and f at each of the states X (2-D)."""
    M = np.empty((NU, NU))
    f = np.empty(NU)
    acc = 0.0
    for i in range(n):
        for j in range(X.shape[0]):
            mass_matrix_and_forces_into(X[j], 1e-9 * i, P, W, M, f)
            acc += f[8] + M[8, 8]
    return acc


@njit
def _loop_solve(M, f, n0, mode, n):
    h = np.empty((2, 2))
    nh = hinge_columns(mode, h)
    out = np.empty(NU)
    A = np.empty((NU, NU))
    y = np.empty(NU)
    acc = 0.0
    for _ in range(n):
        constrained_solve(M, f, n0, h, nh, out, A, y)
        acc += out[8]
    return acc


@njit
def _loop_rk4(x, h, P, W, mode, rigid, n):
    out = np.empty(NX)
    acc = 0.0
    for i in range(n):
        rk4_step(x, 1e-9 * i, h, P, W, mode, rigid, out)
        acc += out[9]
    return acc


@njit
def _loop_events(x, P, W, mode, rigid, sched, n):
    g = np.empty(NE)
    at = new_cache()  # t changes every call: each call assembles, as at a sub-step's end
    acc = 0.0
    for i in range(n):
        all_events(x, 1e-9 * i, P, W, mode, rigid, sched, g, at)
        acc += g[0]
    return acc


@njit
def _smooth_steps(x, mode, P, W, dt, sched, nsteps, with_events):
    """``nsteps`` plain RK4 steps (optionally evaluating the event functions after each)."""
    rigid = P[31] > 0.5
    xn = np.empty(NX)
    g = np.empty(NE)
    at = new_cache()
    t = 0.0
    acc = 0.0
    for _ in range(nsteps):
        rk4_step(x, t, dt, P, W, mode, rigid, xn)
        if with_events:
            all_events(xn, t + dt, P, W, mode, rigid, sched, g, at)
            acc += g[0]
        x[:] = xn
        t += dt
    return acc


@njit
def _deploy(x, mode, met, P, W, dt, sched, control_dt, t_final):
    """Launch to both wings locked, one ``advance`` per control interval (the env's loop)."""
    t = 0.0
    n = 0
    cache = new_cache()  # kept across control intervals, as the environments keep it
    while t < t_final - 1e-12:
        t = advance(x, mode, met, t, t + control_dt, P, W, dt, sched, cache)
        n += 1
        if mode[0] == LOCK and mode[1] == LOCK:
            break
    return t, n


# ----------------------------------------------------------------------------- timing helpers
def _per_call_compiled(fn, args, target_s=0.2):
    """CPU seconds (process_time) per inner iteration of a compiled loop ``fn(*args, n)``:
    the minimum of 7 runs (robust to other processes on the machine)."""
    fn(*args, 10)
    n = 10
    while True:
        t0 = time.process_time()
        fn(*args, n)
        el = time.process_time() - t0
        if el > 0.02 or n > 10_000_000:
            break
        n *= 4
    n = max(10, int(n * target_s / 7 / max(el, 1e-9)))
    times = []
    for _ in range(7):
        t0 = time.process_time()
        fn(*args, n)
        times.append((time.process_time() - t0) / n)
    return min(times)


def _per_call_python(call, reps=2000):
    """CPU seconds per call from Python (minimum of 7 batches)."""
    call()
    times = []
    for _ in range(7):
        t0 = time.process_time()
        for _ in range(reps):
            call()
        times.append((time.process_time() - t0) / reps)
    return min(times)


def _mid_deployment_state(p, engaged):
    """A state from a real deployment, 0.12 s after launch in a 10 m/s sidewind."""
    sched = Schedule(engaged_at_launch=engaged)
    r = simulate(p, sched, wind=(0.0, 10.0, 0.0), t_final=0.12)
    return r.states[-1].copy()


# ----------------------------------------------------------------------------- sections
def bench_rhs(quick):
    out = {}
    W = wind_vector(mean=(0.0, 10.0, 0.0))
    for label, k in (("rigid", math.inf), ("k500", K_ELASTIC)):
        p = AircraftParams(wing_stiffness=k)
        P = p.pack()
        row = {}
        for eng in (0, 1):
            x = _mid_deployment_state(p, bool(eng))
            mode = np.array([FREE, FREE, eng], np.int64)
            key = "engaged" if eng else "released"
            M, f = mass_matrix_and_forces(x, 0.0, P, W)
            n0 = 6 if p.rigid else 8
            xd = np.empty(NX)
            row[key] = {
                "derivative_compiled_us": 1e6
                * _per_call_compiled(_loop_derivatives, (x[None, :], P, W, mode, p.rigid)),
                "derivative_python_us": 1e6
                * _per_call_python(
                    lambda x=x, mode=mode, P=P, rigid=p.rigid, xd=xd: derivative(
                        x, 0.0, P, W, mode, rigid, xd
                    )
                ),
                "mass_forces_compiled_us": 1e6
                * _per_call_compiled(_loop_mass_forces, (x[None, :], P, W)),
                "constrained_solve_compiled_us": 1e6
                * _per_call_compiled(_loop_solve, (M, f, n0, mode)),
                "rk4_step_compiled_us": 1e6
                * _per_call_compiled(_loop_rk4, (x, default_substep(p), P, W, mode, p.rigid)),
                "event_functions_compiled_us": 1e6
                * _per_call_compiled(
                    _loop_events, (x, P, W, mode, p.rigid, Schedule.fixed_gamma(70).sched_vector())
                ),
            }
        batch = {}
        x = _mid_deployment_state(p, False)
        for n in (1, 16, 256, 1024):
            X = np.repeat(x[None, :], n, axis=0)
            X[:, 9] += np.linspace(0.0, 0.5, n)
            modes = np.zeros((n, 3), np.int64)
            derivative_batch(X, 0.0, P, W, modes)
            reps = 200 if n <= 16 else (20 if n <= 256 else 5)
            if quick:
                reps = max(3, reps // 4)
            times = []
            for _ in range(7):
                t0 = time.process_time()
                for _ in range(reps):
                    derivative_batch(X, 0.0, P, W, modes)
                times.append((time.process_time() - t0) / reps / n)
            batch[str(n)] = 1e6 * min(times)
        row["derivative_batch_us_per_state"] = batch
        out[label] = row
    return out


def bench_deployment(quick):
    reps = 7 if quick else 31
    out = {}
    W = wind_vector(mean=(0.0, 10.0, 0.0))
    for label, k in (("rigid", math.inf), ("k500", K_ELASTIC)):
        p = AircraftParams(wing_stiffness=k)
        P = p.pack()
        dt = default_substep(p)
        for gamma in (0.0, 70.0, 120.0):
            sched = Schedule.fixed_gamma(gamma)
            sv = sched.sched_vector()
            x0 = initial_state(p, 30.0)
            mode0 = np.array([FREE, FREE, int(sched.engaged_at_launch)], np.int64)

            def compiled(x0=x0, mode0=mode0, sv=sv, dt=dt, P=P):
                x = x0.copy()
                mode = mode0.copy()
                met = new_metrics()
                t, n = _deploy(x, mode, met, P, W, dt, sv, CONTROL_DT, 1.5)
                return t, n, met

            def python_loop(x0=x0, mode0=mode0, sv=sv, dt=dt, P=P):
                x = x0.copy()
                mode = mode0.copy()
                met = new_metrics()
                t = 0.0
                n = 0
                cache = new_cache()
                while t < 1.5 - 1e-12:
                    t = advance(x, mode, met, t, t + CONTROL_DT, P, W, dt, sv, cache)
                    n += 1
                    if mode[0] == LOCK and mode[1] == LOCK:
                        break
                return t, n, met

            def via_simulate(sched=sched, p=p):
                return simulate(p, sched, wind=(0.0, 10.0, 0.0))

            t_end, n_int, met = compiled()
            ref = via_simulate()
            row = {
                "dt": dt,
                "t_complete": max(met[0], met[1]),
                "control_intervals": n_int,
                "simulate_t_complete": ref.completion_time,
            }
            for name, fn in (
                ("compiled_driver", compiled),
                ("python_loop", python_loop),
                ("simulate_default", via_simulate),
            ):
                fn()
                cpu, wall = [], []
                for _ in range(reps if name != "simulate_default" else max(3, reps // 3)):
                    c0, w0 = time.process_time(), time.perf_counter()
                    fn()
                    cpu.append(time.process_time() - c0)
                    wall.append(time.perf_counter() - w0)
                row[name] = {
                    "cpu_ms_median": 1e3 * statistics.median(cpu),
                    "cpu_ms_min": 1e3 * min(cpu),
                    "wall_ms_median": 1e3 * statistics.median(wall),
                    "wall_ms_min": 1e3 * min(wall),
                }
            target = TARGET_RIGID_S if p.rigid else TARGET_ELASTIC_S
            row["target_ms"] = 1e3 * target
            row["meets_target"] = row["compiled_driver"]["cpu_ms_median"] <= 1e3 * target
            # step count of the compiled driver: per control interval ceil(5 ms / dt) steps
            # (4 RHS evaluations each); the partial steps cut at events are in the remainder
            steps_per_interval = math.ceil(CONTROL_DT / dt - 1e-9)
            row["rk4_steps_estimate"] = n_int * steps_per_interval
            out[f"{label}_gamma{int(gamma)}"] = row
    return out


def profile_breakdown(rhs, deploy):
    """Split the compiled deployment's CPU time: the same number of plain RK4 steps from launch
    (measured), plus the event functions after each step (measured), and the remainder (event
    location by regula falsi, impose, contacts, the driver); M, f and the constrained solve
    inside the RK4 steps from the one-state costs (4 RHS evaluations per step)."""
    out = {}
    W = wind_vector(mean=(0.0, 10.0, 0.0))
    for key, row in deploy.items():
        label, gname = key.split("_")
        p = AircraftParams(wing_stiffness=math.inf if label == "rigid" else K_ELASTIC)
        P = p.pack()
        sched = Schedule.fixed_gamma(float(gname.removeprefix("gamma")))
        mode = np.array([FREE, FREE, int(sched.engaged_at_launch)], np.int64)
        steps = row["rk4_steps_estimate"]
        x0 = initial_state(p, 30.0)
        timings = {}
        for with_events in (False, True):
            _smooth_steps(x0.copy(), mode, P, W, row["dt"], sched.sched_vector(), 2, with_events)
            best = math.inf
            for _ in range(9):
                x = x0.copy()
                c0 = time.process_time()
                _smooth_steps(x, mode, P, W, row["dt"], sched.sched_vector(), steps, with_events)
                best = min(best, time.process_time() - c0)
            timings[with_events] = 1e6 * best
        r = rhs[label]["released"]
        total = 1e3 * row["compiled_driver"]["cpu_ms_min"]
        smooth = timings[False]
        mf = min(smooth, 4 * steps * r["mass_forces_compiled_us"])
        solve = min(smooth - mf, 4 * steps * r["constrained_solve_compiled_us"])
        parts = {
            "mass_forces": mf,
            "constrained_solve": solve,
            "kinematics_and_rk4_rest": smooth - mf - solve,
            "event_functions": timings[True] - smooth,
            "event_location_application_driver": total - timings[True],
        }
        out[key] = {
            "total_us": total,
            "rk4_steps": steps,
            "plain_rk4_us": smooth,
            "rk4_plus_event_functions_us": timings[True],
            "parts_us": parts,
            "fractions": {k: v / total for k, v in parts.items()},
        }
    return out


# ----------------------------------------------------------------------------- term costs
TERM_SWITCHES = (  # (label, {AircraftParams field: value}): each row one more term off
    ("full model", {}),
    ("leeward wake off (ratio 1)", {"crossflow_wake_velocity_ratio": 1.0}),
    ("body flow field off", {"body_flow_field": False}),
    ("body flow and Munk loads off", {"body_flow_field": False, "munk_k2_minus_k1": 0.0}),
    ("aerodynamics off", {"aerodynamics": False}),
)
WHOLE_TERM_ROWS = 4  # the rows that still deploy (without aerodynamics no wing locks)


def term_costs(quick: bool) -> dict:
    """Where an assembly of M and f goes (per term, each row one more term off, over the states
    of a real deployment: rigid, gamma 70, 10 m/s sidewind), the other per-step pieces, and the
    assemblies per env step by what asks for them (counted, ``count_assemblies``)."""
    import subprocess
    import tempfile

    p = AircraftParams()
    W = wind_vector(mean=(0.0, 10.0, 0.0))
    r = simulate(p, Schedule.fixed_gamma(70.0), wind=(0.0, 10.0, 0.0), t_final=0.3)
    X = np.ascontiguousarray(r.states[:: max(1, len(r.states) // 40)])
    reps = 40 if quick else 200

    def per_state(loop, *args):  # CPU us per state, the best of 7
        loop(X, *args[:-1], 2)
        best = math.inf
        for _ in range(7):
            c0 = time.process_time()
            loop(X, *args)
            best = min(best, (time.process_time() - c0) / (reps * X.shape[0]))
        return 1e6 * best

    rows, derivatives = {}, {}
    for label, switches in TERM_SWITCHES:
        P = p.replace(**switches).pack()
        rows[label] = per_state(_loop_mass_forces, P, W, reps)
        derivatives[label] = {
            key: per_state(_loop_derivatives, P, W, np.array([FREE, FREE, eng], np.int64),
                           p.rigid, reps)
            for key, eng in (("released", 0), ("engaged", 1))
        }  # fmt: skip
    labels = [lab for lab, _ in TERM_SWITCHES]
    parts = {
        f"{labels[i]} -> {labels[i + 1]}": rows[labels[i]] - rows[labels[i + 1]]
        for i in range(len(labels) - 1)
    }
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "counts.json"
        env = dict(os.environ, NUMBA_DISABLE_JIT="1")
        subprocess.run(
            [sys.executable, __file__, "--count-child", str(out)], env=env, check=True, cwd=ROOT
        )
        counts = json.loads(out.read_text())
    return {
        "mass_forces_us": rows,
        "derivative_us": derivatives,
        "term_differences_us": parts,
        "n_states": int(X.shape[0]),
        "assemblies_per_env_step": counts,
    }


def term_costs_whole(quick: bool) -> dict:
    """What each term costs whole deployments and the vector env's step: the first
    ``WHOLE_TERM_ROWS`` rows of ``TERM_SWITCHES`` (each one more term off, so each row is
    another model, with trajectories of its own), one process, the rows interleaved in every
    round; medians over the rounds.  Per row: ``simulate`` from launch to both wings locked
    (gamma 70, 13 m/s sidewind, rigid and k = 500: CPU ms) and ``WingDeployVectorEnv`` at
    N = 256, serial kernel, random actions, resets included (CPU us per env-step), and of it
    the batch's step (``DeploymentBatch.step``: the compiled call and its outputs' arrays; a
    CPU timer around it)."""
    import bench_env

    from deploy_env.envs import batch as batch_layer
    from deploy_env.envs.vector import WingDeployVectorEnv

    rounds, reps, steps = (3, 5, 20) if quick else (8, 15, 40)
    schedule, wind = Schedule.fixed_gamma(70.0), (0.0, 13.0, 0.0)

    def deployment(params):  # CPU ms
        run = bench_env.cpu_per_call(lambda: simulate(params, schedule, wind=wind), reps)
        return lambda: 1e3 * run()

    kernel_s = [0.0]  # CPU seconds in the batch's step since the last vector run started
    batch_step = batch_layer.DeploymentBatch.step

    def timed_kernel(self, actions, active):
        c0 = time.process_time()
        result = batch_step(self, actions, active)
        kernel_s[0] += time.process_time() - c0
        return result

    def vector(params):  # CPU us per env-step: (whole, the compiled step's)
        envs = WingDeployVectorEnv(num_envs=256, params=params)
        envs.reset(seed=0)
        run = bench_env.cpu_per_call(bench_env.batch_stepper(envs, 256), steps, 256)

        def timed():
            kernel_s[0] = 0.0
            whole = run()
            return 1e6 * whole, 1e6 * kernel_s[0] / (steps * 256)

        return timed

    cases = {}
    for label, switches in TERM_SWITCHES[:WHOLE_TERM_ROWS]:
        rigid = AircraftParams(**switches)
        cases[label] = {
            "rigid_gamma70_sw13_ms": deployment(rigid),
            "k500_gamma70_sw13_ms": deployment(rigid.replace(wing_stiffness=K_ELASTIC)),
            "vector256_serial_us_per_env_step": vector(rigid),
        }
    for row in cases.values():  # compile, load, fill the caches
        for run in row.values():
            run()
    samples = {label: {key: [] for key in row} for label, row in cases.items()}
    kernel_key = "vector256_serial_kernel_us_per_env_step"
    for row in samples.values():
        row[kernel_key] = []
    batch_layer.DeploymentBatch.step = timed_kernel
    try:
        for _ in range(rounds):
            for label, row in cases.items():
                for key, run in row.items():
                    value = run()
                    if isinstance(value, tuple):
                        value, kernel = value
                        samples[label][kernel_key].append(kernel)
                    samples[label][key].append(value)
    finally:
        batch_layer.DeploymentBatch.step = batch_step
    return {
        "rounds": rounds,
        "deployments_per_round": reps,
        "vector_steps_per_round": steps,
        "median": {
            label: {key: statistics.median(v) for key, v in row.items()}
            for label, row in samples.items()
        },
        "range": {
            label: {key: [min(v), max(v)] for key, v in row.items()}
            for label, row in samples.items()
        },
    }


# ----------------------------------------------------------------------------- side by side
def against_main(args):
    """``--against REF``: the public deployments in this checkout and REF, alternating."""
    import side_by_side as sbs

    load0 = sbs.loadavg()
    print(f"side by side with {args.against}: {args.rounds} rounds x {args.reps} deployments")
    with sbs.checkout(args.against) as ref_tree:
        runs = sbs.alternate(
            Path(__file__), {"now": ROOT, "ref": ref_tree}, [str(args.reps)], args.rounds
        )
    med = {side: sbs.medians(rs) for side, rs in runs.items()}
    ratio = {k: med["ref"][k]["cpu_ms_median"] / med["now"][k]["cpu_ms_median"] for k in med["now"]}
    targets = {
        "rigid_gamma70_sw13": TARGET_RIGID_S * 1e3,
        "k500_gamma70_sw13": TARGET_ELASTIC_S * 1e3,
    }
    results = {
        "against": args.against,
        "rounds": args.rounds,
        "reps": args.reps,
        "loadavg_start": load0,
        "loadavg_end": sbs.loadavg(),
        "cpu_count": os.cpu_count(),
        "runs": runs,
        "median": med,
        "speedup_ref_over_now": ratio,
        "targets_cpu_ms": {
            k: {"target": t, "reached": med["now"][k]["cpu_ms_median"],
                "met": med["now"][k]["cpu_ms_median"] <= t}
            for k, t in targets.items()
        },
    }  # fmt: skip
    print(
        f"{'deployment':22s} {'now ms':>8s} {'ref ms':>8s} {'speed-up':>9s}  (median CPU; "
        "the rounds' range, now / ref: the host's noise)"
    )
    for k in med["now"]:
        a, b = med["now"][k]["cpu_ms_median"], med["ref"][k]["cpu_ms_median"]
        ranges = []
        for side in ("now", "ref"):
            values = [r[k]["cpu_ms_median"] for r in runs[side]]
            ranges.append(f"{min(values):.3f}-{max(values):.3f}")
        print(f"{k:22s} {a:8.3f} {b:8.3f} {ratio[k]:8.2f}x  {' / '.join(ranges)}")
    for k, t in results["targets_cpu_ms"].items():
        print(
            f"target {k}: {t['reached']:.3f} ms (<= {t['target']:g}) -> {'met' if t['met'] else 'NOT met'}"
        )
    print(f"load average at start / end: {load0} / {results['loadavg_end']}")
    atomic_write(Path(args.out), json.dumps(results, indent=1, default=float))
    print(f"wrote {args.out}")


# ----------------------------------------------------------------------------- main
def main(args):
    if args.against:
        return against_main(args)
    t_start = time.perf_counter()
    meta = {
        "python": platform.python_version(),
        "numba": numba.__version__,
        "numpy": np.__version__,
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "numba_threads": numba.config.NUMBA_NUM_THREADS,
        "load_average_start": list(os.getloadavg()),
    }
    print(f"numba threads: {meta['numba_threads']}, load average: {meta['load_average_start']}")
    # warm-up / compilation
    c0 = time.perf_counter()
    for k in (math.inf, K_ELASTIC):
        p = AircraftParams(wing_stiffness=k)
        simulate(p, Schedule.fixed_gamma(70.0), wind=(0.0, 10.0, 0.0))
        x = initial_state(p, 30.0)
        _deploy(
            x, np.zeros(3, np.int64), new_metrics(), p.pack(), wind_vector(), default_substep(p),
            Schedule().sched_vector(), CONTROL_DT, 0.01,
        )  # fmt: skip
    meta["warmup_s"] = time.perf_counter() - c0
    results = {"meta": meta}

    rhs = bench_rhs(args.quick)
    results["rhs"] = rhs
    print("\nRHS (one state, released / engaged), microseconds:")
    for label, row in rhs.items():
        for key in ("released", "engaged"):
            r = row[key]
            print(
                f"  {label:5s} {key:8s} derivative {r['derivative_compiled_us']:6.2f} compiled, "
                f"{r['derivative_python_us']:6.2f} from Python | M,f {r['mass_forces_compiled_us']:5.2f}"
                f" | solve {r['constrained_solve_compiled_us']:5.2f} | RK4 step "
                f"{r['rk4_step_compiled_us']:6.2f} | events {r['event_functions_compiled_us']:5.2f}"
            )
        per_size = row["derivative_batch_us_per_state"]
        print(
            f"  {label:5s} derivative_batch per state: "
            + ", ".join(f"N={n}: {v:.2f}" for n, v in per_size.items())
        )

    deploy = bench_deployment(args.quick)
    results["deployment"] = deploy
    print(
        "\nWhole deployment, 10 m/s sidewind (median CPU ms; compiled / Python loop / simulate()):"
    )
    for key, row in deploy.items():
        print(
            f"  {key:14s} dt={row['dt'] * 1e3:.2f} ms t_done={row['t_complete']:.3f} s "
            f"{row['compiled_driver']['cpu_ms_median']:6.3f} / {row['python_loop']['cpu_ms_median']:6.3f}"
            f" / {row['simulate_default']['cpu_ms_median']:7.2f}  (target {row['target_ms']:.0f} ms:"
            f" {'met' if row['meets_target'] else 'MISSED'})"
        )
    terms = term_costs(args.quick)
    results["terms"] = terms
    print(
        "\nOne assembly of M and f, and one right-hand side released / engaged (compiled, us per"
        " state; each row one more term off):"
    )
    for label, us in terms["mass_forces_us"].items():
        d = terms["derivative_us"][label]
        print(f"  {label:32s} {us:6.2f}   {d['released']:6.2f} / {d['engaged']:6.2f}")
    terms["whole"] = whole = term_costs_whole(args.quick)
    print(
        "\nWhole deployments (gamma 70, 13 m/s; CPU ms) and the vector env's step (N = 256, "
        "serial, random actions; CPU us per env-step), each row one more term off:"
    )
    for label, row in whole["median"].items():
        print(
            f"  {label:32s} rigid {row['rigid_gamma70_sw13_ms']:6.3f}  k500 "
            f"{row['k500_gamma70_sw13_ms']:6.3f}  vector {row['vector256_serial_us_per_env_step']:6.2f}"
            f" (compiled step {row['vector256_serial_kernel_us_per_env_step']:6.2f})"
        )
    for pol, row in terms["assemblies_per_env_step"].items():
        print(f"Assemblies per env step, {pol} actions: {row['total_per_step']:.2f}")
        for label, v in row["per_step"].items():
            print(f"  {label:52s} {v:5.2f}")
    prof = profile_breakdown(rhs, deploy)
    results["profile"] = prof
    print("\nWhere the compiled deployment time goes (fractions):")
    for key, row in prof.items():
        fr = row["fractions"]
        print(f"  {key:14s} " + ", ".join(f"{n} {v:.0%}" for n, v in fr.items()))

    results["convergence_order"] = convergence_order()
    print("\nConvergence, q9 at t = 0.1 s: local slopes")
    for label, row in results["convergence_order"].items():
        print(f"  {label:5s} " + " ".join(f"{s:.2f}" for s in row["local_slopes"]))
    results["energy_drift"] = energy_drift()
    print("\nEnergy drift over 1 s relative to max kinetic energy:")
    for label, rows in results["energy_drift"].items():
        print(
            f"  {label:5s} "
            + ", ".join(f"dt={r['dt']:.2e}: {r['drift_rel_max_kinetic']:.1e}" for r in rows)
        )
    results["elastic_frequencies"] = freq = elastic_frequencies()
    print(
        f"\nElastic mode (k=500): highest frequency {freq['omega_max']:.0f} rad/s, default_substep "
        f"uses {freq['omega_max_used_by_default_substep']:.0f} rad/s; omega_max*dt = {freq['omega_max_times_dt']:.2f}"
    )

    if not args.no_sweep:
        sweep = accuracy_sweep(args.quick)
        results["accuracy"] = sweep
        print(f"\nAccuracy sweep, {sweep['n_cases']} cases, RK4 at default_substep vs reference:")
        for k2, v in sweep["max_errors"].items():
            print(
                f"  max {k2}: {v:.3g} (target {sweep['targets'][k2]:g}) in {sweep['max_error_cases'].get(k2)}"
            )
        print(f"  outside targets: {sweep['n_outside_targets']}")
        for c in sweep["outside_targets"]:
            print(
                f"    {c['configuration']} {c['wing']} gamma={c['gamma']} wind={c['wind']}: {c['errors']}"
            )
        for c in sweep["reference_event_storms"]:
            print(
                f"  reference failed: {c['configuration']} {c['wing']} gamma={c['gamma']} wind={c['wind']}: {c['reference']}"
            )

    meta["load_average_end"] = list(os.getloadavg())
    meta["total_s"] = time.perf_counter() - t_start
    out = Path(args.out)
    if not out.is_absolute():
        out = ROOT / out
    atomic_write(out, json.dumps(results, indent=1, default=float))
    print(f"\nwrote {out} ({meta['total_s']:.0f} s)")


if __name__ == "__main__":
    raise SystemExit(cli.run(lambda argv: main(ARGS)))
