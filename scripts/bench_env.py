"""Throughput of the deployment environments, with Gymnasium's CartPole-v1 as a yardstick.

Measures, in one run (each after a warm-up that triggers the numba compilation):

* the single environment (``WingDeployEnv``), control steps/s, with the transmission always
  engaged and with a random policy (raw env, and through ``gymnasium.make`` with its wrappers);
* the native vector env (``WingDeployVectorEnv``), env-steps/s at N = 1, 16, 256, 1024 with
  random actions, on its default serial kernel and, for N >= 64, with ``parallel=True``
  (numba's prange over the sub-environments, both cores);
* the SB3 VecEnv (``WingDeploySB3VecEnv``) at N = 16 and 256;
* CartPole-v1 (raw and made) steps/s, and the ratios;
* a profile of the single-env step: time inside compiled (numba) code vs Python overhead, and
  the top functions by own time (cProfile);
* with ``--observations A B ...``: only the observation sets side by side (single env, random
  policy, and the vector env at the first of ``--sizes``), alternating A, B, ... over
  ``--rounds`` rounds so that a busy machine slows them alike; the median ratios to A.

* with ``--against REF`` (another checkout: a directory or a git revision): the cases that
  every checkout has through its public API (``gymnasium.make`` / ``make_vec`` of the default
  task, CartPole-v1 raw) in this checkout and in REF, one process per checkout and round,
  alternating over ``--rounds`` rounds; medians, the ratios now / REF and the targets on them
  (single env >= 1.0x REF and >= 0.30x CartPole-v1; N = 256 serial >= 1.5x REF;
  ``parallel=True`` >= 1.6x serial at N = 1024).

Episodes reset when they end (the time of resets is included).  Prints a table and writes JSON
(default ``results/bench_env.json``).  Targets on 2 cores: single env >= 15,000 steps/s,
vector env at N = 256 >= 50,000 env-steps/s.

    python scripts/bench_env.py [--seconds 3] [--out results/bench_env.json] [--quick]
    python scripts/bench_env.py --observations sensors avionics [--sizes 256] [--rounds 5]
    python scripts/bench_env.py --against b0f80f7 [--rounds 4] [--seconds 3]
"""

from __future__ import annotations

import cProfile
import io
import json
import os
import platform
import pstats
import sys
import time
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np

CHILD = sys.argv[1:2] == ["--child"]  # a side-by-side child: the public API only (any checkout)
if not CHILD:
    import deploy_env
    import deploy_env.envs.batch as task
    from deploy_env import cli
    from deploy_env.envs.observation import OBSERVATION_SETS
    from deploy_env.envs.vector import WingDeployVectorEnv
    from deploy_env.envs.wing_deploy import WingDeployEnv
    from deploy_env.files import atomic_write

ROOT = Path(__file__).resolve().parents[1]

TARGET_SINGLE = 15_000.0
TARGET_VECTOR_256 = 50_000.0


def timed(step, seconds: float, warmup: float, per_call: int = 1) -> dict:
    """Call ``step()`` for ``warmup`` s untimed, then for ``seconds`` s; steps/s of the latter."""
    t_end = time.perf_counter() + warmup
    while time.perf_counter() < t_end:
        step()
    calls = 0
    start = time.perf_counter()
    cpu0 = time.process_time()
    t_end = start + seconds
    now = start
    while now < t_end:
        for _ in range(16):
            step()
        calls += 16
        now = time.perf_counter()
    wall = now - start
    cpu = time.process_time() - cpu0
    return {
        "steps_per_s": calls * per_call / wall,
        "calls": calls,
        "wall_s": wall,
        "cpu_s": cpu,
        "us_per_call": 1e6 * wall / calls,
        # CPU time of this process: a machine shared with other jobs slows the wall clock
        "steps_per_cpu_s": calls * per_call / cpu if cpu > 0 else None,
    }


def cpu_per_call(step, calls: int, per_call: int = 1):
    """A closure that calls ``step()`` ``calls`` times and returns the CPU seconds per unit
    (``per_call`` units per call: e.g. the sub-environments of a vector step): a fixed chunk,
    for timing cases against each other in turn (``timed`` runs for a fixed time instead)."""

    def run():
        c0 = time.process_time()
        for _ in range(calls):
            step()
        return (time.process_time() - c0) / (calls * per_call)

    return run


def single_env_stepper(env, policy: str, seed: int = 0):
    """A closure stepping ``env`` once (resetting at episode end) under ``policy``."""
    rng = np.random.default_rng(seed)
    actions = rng.integers(0, 2, size=1 << 16).tolist()
    state = {"k": 0}
    env.reset(seed=seed)

    def step():
        if policy == "engaged":
            a = 1
        else:
            k = state["k"]
            a = actions[k & 0xFFFF]
            state["k"] = k + 1
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()

    return step


def batch_stepper(envs, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    actions = [rng.integers(0, 2, size=n) for _ in range(64)]
    state = {"k": 0}

    def step():
        k = state["k"]
        state["k"] = k + 1
        envs.step(actions[k & 63])

    return step


def bench_single(seconds: float, warmup: float) -> dict:
    out = {}
    for policy in ("engaged", "random"):
        env = WingDeployEnv()
        out[f"raw_{policy}"] = timed(single_env_stepper(env, policy), seconds, warmup)
        env.close()
    env = gym.make(deploy_env.ENV_ID)
    out["made_random"] = timed(single_env_stepper(env, "random"), seconds, warmup)
    env.close()
    return out


def bench_vector(sizes, seconds: float, warmup: float) -> dict:
    """Each size on the default (serial) kernel; from N = 64 on also with ``parallel=True``."""
    out = {}
    for n in sizes:
        for parallel in (False, True) if n >= 64 else (False,):
            envs = WingDeployVectorEnv(num_envs=n, parallel=parallel)
            envs.reset(seed=0)
            r = timed(batch_stepper(envs, n), seconds, warmup, per_call=n)
            r["parallel_kernel"] = parallel
            out[f"{n}_parallel" if parallel else str(n)] = r
            envs.close()
    return out


def bench_sb3(sizes, seconds: float, warmup: float) -> dict:
    from deploy_env.envs.sb3 import WingDeploySB3VecEnv

    out = {}
    for n in sizes:
        venv = WingDeploySB3VecEnv(num_envs=n)
        venv.seed(0)
        venv.reset()
        out[str(n)] = timed(batch_stepper(venv, n), seconds, warmup, per_call=n)
        venv.close()
    return out


def bench_cartpole(seconds: float, warmup: float) -> dict:
    from gymnasium.envs.classic_control.cartpole import CartPoleEnv

    out = {}
    for name, env in (("raw_random", CartPoleEnv()), ("made_random", gym.make("CartPole-v1"))):
        out[name] = timed(single_env_stepper(env, "random"), seconds, warmup)
        env.close()
    return out


def profile_single(seconds: float) -> dict:
    """Where the time of a single-env step goes: compiled code vs Python, and cProfile."""
    from numba.core.registry import CPUDispatcher

    spent = {}
    originals = {}
    for name, value in list(vars(task).items()):  # the batch module's compiled functions
        if isinstance(value, CPUDispatcher):
            originals[name] = value

            def timed_call(*args, _f=value, _n=name, **kwargs):
                t0 = time.perf_counter()
                try:
                    return _f(*args, **kwargs)
                finally:
                    dt = time.perf_counter() - t0
                    calls, total = spent.get(_n, (0, 0.0))
                    spent[_n] = (calls + 1, total + dt)

            setattr(task, name, timed_call)
    try:
        env = WingDeployEnv()
        step = single_env_stepper(env, "random", seed=1)
        for _ in range(500):
            step()
        spent.clear()
        n = 0
        start = time.perf_counter()
        while time.perf_counter() - start < seconds:
            for _ in range(64):
                step()
            n += 64
        wall = time.perf_counter() - start
    finally:
        for name, value in originals.items():
            setattr(task, name, value)
    compiled = sum(t for _, t in spent.values())
    # cProfile of the same loop (own time per function)
    env = WingDeployEnv()
    step = single_env_stepper(env, "random", seed=2)
    for _ in range(500):
        step()
    prof = cProfile.Profile()
    m = max(2000, int(n / 2))
    prof.enable()
    for _ in range(m):
        step()
    prof.disable()
    stats = pstats.Stats(prof)
    rows = []
    for (filename, line, func), (_, ncalls, tottime, cumtime, _) in stats.stats.items():
        rows.append(
            {
                "function": f"{Path(filename).name}:{line}({func})",
                "calls_per_step": ncalls / m,
                "own_us_per_step": 1e6 * tottime / m,
                "cum_us_per_step": 1e6 * cumtime / m,
            }
        )
    rows.sort(key=lambda r: -r["own_us_per_step"])
    text = io.StringIO()
    pstats.Stats(prof, stream=text).sort_stats("tottime").print_stats(12)
    return {
        "steps": n,
        "us_per_step": 1e6 * wall / n,
        "compiled_us_per_step": 1e6 * compiled / n,
        "python_us_per_step": 1e6 * (wall - compiled) / n,
        "compiled_fraction": compiled / wall,
        "compiled_calls_per_step": {k: c / n for k, (c, _) in spent.items()},
        "cprofile_top": rows[:15],
        "cprofile_text": text.getvalue(),
    }


def bench_observations(names, n: int, rounds: int, seconds: float, warmup: float) -> dict:
    """Each observation set's single-env (random policy) and N = n vector-env rates, the sets
    alternating within each round; medians (per wall-clock s and per CPU s of this process,
    which a busy machine disturbs less) and their ratios to the first set."""
    cases = ("single", "vector", "single_cpu", "vector_cpu")
    runs = {name: {k: [] for k in cases} for name in names}
    for _ in range(rounds):
        for name in names:
            env = WingDeployEnv(observation=name)
            r = timed(single_env_stepper(env, "random"), seconds, warmup)
            runs[name]["single"].append(r["steps_per_s"])
            runs[name]["single_cpu"].append(r["steps_per_cpu_s"])
            envs = WingDeployVectorEnv(num_envs=n, observation=name)
            envs.reset(seed=0)
            r = timed(batch_stepper(envs, n), seconds, warmup, per_call=n)
            runs[name]["vector"].append(r["steps_per_s"])
            runs[name]["vector_cpu"].append(r["steps_per_cpu_s"])
    out = {"vector_num_envs": n, "rounds": rounds, "sets": {}}
    for name in names:
        med = {k: float(np.median(v)) for k, v in runs[name].items()}
        out["sets"][name] = {"runs": runs[name], "median": med}
    ref = out["sets"][names[0]]["median"]
    for name in names:
        med = out["sets"][name]["median"]
        out["sets"][name]["ratio_to_" + names[0]] = {k: med[k] / ref[k] for k in med}
    return out


# ----------------------------------------------------------------------------- side by side
def default_env_id() -> str:
    """The default task's id in whichever checkout is imported (WingDeploy-v0 ... -v2)."""
    import deploy_env  # noqa: F401  (registers the ids)

    ids = [k for k in gym.registry if k.startswith("deploy_env/WingDeploy-v")]
    return max(ids, key=lambda k: int(k.rsplit("-v", 1)[1]))


def measure_public(seconds: float, warmup: float, sizes) -> dict:
    """The cases that every checkout has through its public API (gymnasium.make and make_vec
    of the default task, CartPole-v1 raw as the yardstick), env-steps/s, random actions unless
    named, resets included."""
    from gymnasium.envs.classic_control.cartpole import CartPoleEnv

    env_id = default_env_id()
    out = {"env_id": env_id}
    for n in sizes:  # compile first (untimed): serial and parallel kernels
        for parallel in (False, True):
            envs = gym.make_vec(
                env_id, num_envs=n, vectorization_mode="vector_entry_point", parallel=parallel
            )
            envs.reset(seed=0)
            envs.step(np.ones(n, dtype=np.int64))
            envs.close()
    for policy in ("random", "engaged"):
        env = gym.make(env_id).unwrapped
        out[f"single_raw_{policy}"] = timed(single_env_stepper(env, policy), seconds, warmup)
        env.close()
    out["cartpole_raw_random"] = timed(single_env_stepper(CartPoleEnv(), "random"), seconds, warmup)
    for n in sizes:
        for parallel in (False, True) if n >= 64 else (False,):
            envs = gym.make_vec(
                env_id, num_envs=n, vectorization_mode="vector_entry_point", parallel=parallel
            )
            envs.reset(seed=0)
            r = timed(batch_stepper(envs, n), seconds, warmup, per_call=n)
            out[f"vector_{n}_{'parallel' if parallel else 'serial'}"] = r
            envs.close()
    return out


def child_main(argv) -> int:
    import argparse  # a side-by-side child: the public API only (deploy_env.cli may be absent)

    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--seconds", type=float, required=True)
    ap.add_argument("--warmup", type=float, required=True)
    ap.add_argument("--sizes", type=int, nargs="+", required=True)
    a = ap.parse_args(argv)
    res = measure_public(a.seconds, a.warmup, a.sizes)
    Path(a.out).write_text(json.dumps(res, default=float))
    return 0


def against_main(args) -> dict:
    """``--against REF``: the public cases in this checkout and in REF, alternating rounds;
    medians, ratios now / REF and the targets stated on them."""
    import side_by_side as sbs

    sizes = sorted(set(args.sizes) | {256, 1024})
    child_args = ["--seconds", str(args.seconds), "--warmup", str(args.warmup), "--sizes"]
    child_args += [str(n) for n in sizes]
    load0 = sbs.loadavg()
    print(f"side by side with {args.against}: {args.rounds} rounds, {args.seconds:g} s per case")
    with sbs.checkout(args.against) as ref_tree:
        runs = sbs.alternate(
            Path(__file__), {"now": ROOT, "ref": ref_tree}, child_args, args.rounds
        )

    def median_of(field):  # {side: {case: median over rounds of that field}}
        return {
            side: sbs.medians(
                [{k: v[field] for k, v in r.items() if isinstance(v, dict)} for r in rs]
            )
            for side, rs in runs.items()
        }

    rate, cpu_rate = median_of("steps_per_s"), median_of("steps_per_cpu_s")
    now, ref = rate["now"], rate["ref"]
    ratio = {k: now[k] / ref[k] for k in now if k in ref}
    single = ratio["single_raw_random"]
    cart = now["single_raw_random"] / now["cartpole_raw_random"]
    cart_ref = ref["single_raw_random"] / ref["cartpole_raw_random"]
    par = now["vector_1024_parallel"] / now["vector_1024_serial"]
    targets = {
        "single_env_vs_ref": {"target": 1.0, "reached": single, "met": single >= 1.0},
        "single_env_vs_cartpole": {"target": 0.30, "reached": cart, "met": cart >= 0.30},
        "vector_256_serial_vs_ref": {
            "target": 1.5,
            "reached": ratio["vector_256_serial"],
            "met": ratio["vector_256_serial"] >= 1.5,
        },
        "vector_1024_parallel_vs_serial": {"target": 1.6, "reached": par, "met": par >= 1.6},
    }
    results = {
        "machine": machine(),
        "against": args.against,
        "env_ids": {side: rs[0]["env_id"] for side, rs in runs.items()},
        "rounds": args.rounds,
        "seconds_per_case": args.seconds,
        "loadavg_start": load0,
        "loadavg_end": sbs.loadavg(),
        "runs": runs,
        "median_steps_per_s": rate,
        "median_steps_per_cpu_s": cpu_rate,
        "ratio_now_over_ref": ratio,
        "single_over_cartpole": {"now": cart, "ref": cart_ref},
        "targets": targets,
    }
    print(f"{'case':28s} {'now':>12s} {'ref':>12s} {'now/ref':>8s}   (median env-steps/s)")
    for k in now:
        print(f"{k:28s} {fmt(now[k])} {fmt(ref[k])} {ratio[k]:8.2f}")
    print(f"single env / CartPole raw: now {cart:.3f}, ref {cart_ref:.3f}")
    for name, t in targets.items():
        verdict = "met" if t["met"] else "NOT met"
        print(f"target {name}: {t['reached']:.2f} (>= {t['target']:g}) -> {verdict}")
    print(f"load average at start / end: {load0} / {results['loadavg_end']}")
    atomic_write(args.out, json.dumps(results, indent=2, default=float) + "\n")
    print(f"wrote {args.out}")
    return results


def machine() -> dict:
    info = {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "numba": numba.__version__,
        "numpy": np.__version__,
        "gymnasium": gym.__version__,
        "deploy_env": deploy_env.__version__,
        "numba_num_threads": numba.config.NUMBA_NUM_THREADS,
    }
    try:
        info["loadavg_start"] = list(os.getloadavg())
    except OSError:  # pragma: no cover
        pass
    return info


def fmt(x: float) -> str:
    return f"{x:12,.0f}"


def parse_args(argv=None):
    """The command line, with the defaults that depend on ``--quick`` filled in."""
    parser = cli.Parser(description=__doc__.split("\n\n")[0])
    seconds = cli.float_in(0.0, 3600.0, "s", lo_open=True)
    parser.add_argument("--seconds", type=seconds, help="timed seconds per case (3; --quick 0.5)")
    parser.add_argument(
        "--warmup",
        type=cli.float_in(0.0, 3600.0, "s"),
        help="untimed s per case (0.5; --quick 0.2)",
    )
    parser.add_argument("--out", type=cli.output_file, default=ROOT / "results" / "bench_env.json")
    size = cli.int_in(1, 4096)
    parser.add_argument("--sizes", type=size, nargs="+", default=[1, 16, 256, 1024])
    parser.add_argument("--sb3-sizes", type=size, nargs="+", default=[16, 256])
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a smoke run: 0.5 s per case, 0.2 s warm-up (unless --seconds / --warmup are given)",
    )
    parser.add_argument("--no-profile", action="store_true")
    parser.add_argument(
        "--observations",
        nargs="+",
        choices=list(OBSERVATION_SETS),
        help="only compare these observation sets side by side (ratios to the first)",
    )
    parser.add_argument("--rounds", type=cli.int_in(1, 100), default=3)
    parser.add_argument(
        "--against",
        metavar="REF",
        help="another checkout (a directory or a git revision): the public cases side by side, "
        "alternating --rounds rounds (one process per checkout and round)",
    )
    args = parser.parse_args(argv)
    if args.seconds is None:
        args.seconds = 0.5 if args.quick else 3.0
    if args.warmup is None:
        args.warmup = 0.2 if args.quick else 0.5
    return args


def main(argv=None) -> dict:
    args = parse_args(argv)
    if args.against:
        return against_main(args)
    if args.observations:
        for name in args.observations:  # compile each set's kernels first, untimed
            WingDeployEnv(observation=name).reset(seed=0)
        cmp = bench_observations(
            args.observations, args.sizes[0], args.rounds, args.seconds, args.warmup
        )
        results = {"machine": machine(), "seconds_per_case": args.seconds, "observations": cmp}
        n = cmp["vector_num_envs"]
        head = f"{'observation':12s} {'per':5s} {'single env steps/s':>19s}"
        print(head + f" {f'N={n} env-steps/s':>19s}")
        for name, r in cmp["sets"].items():
            m, q = r["median"], r["ratio_to_" + args.observations[0]]
            for per, sfx in (("wall", ""), ("CPU", "_cpu")):
                print(
                    f"{name:12s} {per:5s} {m['single' + sfx]:19,.0f} {m['vector' + sfx]:19,.0f}"
                    f"   ratio {q['single' + sfx]:.3f} / {q['vector' + sfx]:.3f}"
                )
        atomic_write(args.out, json.dumps(results, indent=2, default=float) + "\n")
        print(f"wrote {args.out}")
        return results

    results = {"machine": machine(), "seconds_per_case": args.seconds}
    # compile everything first (numba caches, parallel kernel), untimed
    t0 = time.perf_counter()
    for parallel in (False, True):
        warm = WingDeployVectorEnv(num_envs=64, parallel=parallel)
        warm.reset(seed=0)
        for _ in range(3):
            warm.step(np.ones(64, dtype=np.int64))
    warm_single = WingDeployEnv()
    warm_single.reset(seed=0)
    warm_single.step(1)
    results["warmup_compile_s"] = time.perf_counter() - t0
    try:
        results["machine"]["threading_layer"] = numba.threading_layer()
    except ValueError:  # pragma: no cover
        results["machine"]["threading_layer"] = None

    print(f"deploy-env benchmark, {args.seconds:g} s per case, {os.cpu_count()} CPUs")
    results["single_env"] = bench_single(args.seconds, args.warmup)
    results["cartpole"] = bench_cartpole(args.seconds, args.warmup)
    results["vector_env"] = bench_vector(args.sizes, args.seconds, args.warmup)
    results["sb3_vec_env"] = bench_sb3(args.sb3_sizes, args.seconds, args.warmup)
    single = results["single_env"]["raw_random"]["steps_per_s"]
    cart = results["cartpole"]["raw_random"]["steps_per_s"]
    results["ratios"] = {
        "single_random_over_cartpole_raw": single / cart,
        "made_random_over_cartpole_made": results["single_env"]["made_random"]["steps_per_s"]
        / results["cartpole"]["made_random"]["steps_per_s"],
    }
    v256 = results["vector_env"].get("256", {}).get("steps_per_s")
    v256_prange = results["vector_env"].get("256_parallel", {}).get("steps_per_s")
    results["targets"] = {
        "single_env_steps_per_s": {
            "target": TARGET_SINGLE,
            "reached": single,
            "met": single >= TARGET_SINGLE,
        },
        "vector_env_256_env_steps_per_s": {
            "target": TARGET_VECTOR_256,
            "reached": v256,
            "met": v256 is not None and v256 >= TARGET_VECTOR_256,
            "kernel": "serial (the default)",
        },
        "vector_env_256_parallel_env_steps_per_s": {
            "target": TARGET_VECTOR_256,
            "reached": v256_prange,
            "met": v256_prange is not None and v256_prange >= TARGET_VECTOR_256,
            "kernel": "prange (parallel=True, both cores)",
        },
    }
    if not args.no_profile:
        results["profile_single_env"] = profile_single(min(args.seconds, 3.0))
    try:
        results["machine"]["loadavg_end"] = list(os.getloadavg())
    except OSError:  # pragma: no cover
        pass

    print(f"{'case':48s} {'steps/s':>12s} {'us/call':>10s} {'steps/cpu-s':>12s}")

    def row(name, r):
        per_cpu = r["steps_per_cpu_s"] or float("nan")
        print(f"{name:48s} {fmt(r['steps_per_s'])} {r['us_per_call']:10.1f} {fmt(per_cpu)}")

    for k, r in results["single_env"].items():
        row(f"single env, {k}", r)
    for k, r in results["cartpole"].items():
        row(f"CartPole-v1, {k}", r)
    for k, r in results["vector_env"].items():
        kernel = "prange" if r["parallel_kernel"] else "serial"
        row(f"WingDeployVectorEnv N={k.split('_')[0]} ({kernel} kernel)", r)
    for k, r in results["sb3_vec_env"].items():
        row(f"WingDeploySB3VecEnv N={k} (env-steps)", r)
    ratios = results["ratios"]
    print(f"ratio single env / CartPole (raw): {ratios['single_random_over_cartpole_raw']:.4f}")
    print(f"ratio single env / CartPole (made): {ratios['made_random_over_cartpole_made']:.4f}")
    for name, t in results["targets"].items():
        reached = t["reached"] if t["reached"] is not None else float("nan")
        verdict = "met" if t["met"] else "NOT met"
        print(f"target {name}: {reached:,.0f} of {t['target']:,.0f} -> {verdict}")
    if "profile_single_env" in results:
        p = results["profile_single_env"]
        print(
            f"single-env step: {p['us_per_step']:.1f} us = compiled {p['compiled_us_per_step']:.1f}"
            f" us ({100 * p['compiled_fraction']:.0f} %) + Python {p['python_us_per_step']:.1f} us"
        )
        print(p["cprofile_text"])
    load = results["machine"].get("loadavg_start"), results["machine"].get("loadavg_end")
    print(f"load average at start / end: {load[0]} / {load[1]}")

    atomic_write(args.out, json.dumps(results, indent=2, default=float) + "\n")
    print(f"wrote {args.out}")
    return results


if __name__ == "__main__":
    if CHILD:
        raise SystemExit(child_main(sys.argv[2:]))
    raise SystemExit(cli.run(main))
