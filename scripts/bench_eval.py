"""Fixed-gamma evaluation throughput (episodes/s) on a 1000-scenario set, side by side.

Modes, run interleaved ``--repeats`` times (the machine may be shared: compare the ratios
measured in one run, not absolute numbers across runs):

* ``serial``: :func:`agents.evaluation.evaluate` in this process, one numba thread;
* ``threads``: the same with ``--cores`` numba threads and the batch's parallel kernel
  (``evaluate(..., parallel=True)``);
* ``pool``: the benchmark's unit of work (:func:`agents.benchmark.run_unit`) on a process pool
  of ``--cores`` spawned workers (one thread each), shards of ``--shard-episodes``; the pool is
  started and warmed before the clock starts (its start-up is reported separately).

Prints a table and writes JSON (``--json``, default ``results/bench_eval.json``)::

    python scripts/bench_eval.py [--scenarios random-v2] [--gamma 45] [--cores 2] [--repeats 3]

Bad arguments are one line on stderr (exit status 2); SIGINT / SIGTERM stop the pool's workers
and write nothing (exit status 130).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import platform
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numba

from agents.benchmark.executors import limit_threads, make_units, run_unit, stop_pool
from agents.benchmark.specs import PolicySpec
from agents.evaluation import evaluate
from agents.policies.fixed_gamma import FixedGamma, check_gamma
from agents.scenarios import load_scenarios
from deploy_env.cli import Parser, fail, sigterm_as_interrupt
from deploy_env.files import OutputPathError, atomic_write, check_output_path

PROG = "scripts/bench_eval.py"


def time_serial(gamma, scenarios, slots, threads):
    numba.set_num_threads(threads)
    t = time.perf_counter()
    recs = evaluate(FixedGamma(gamma), scenarios, slots=slots, parallel=threads > 1)
    dt = time.perf_counter() - t
    return dt, sum(r["success"] for r in recs)


def time_pool(pool, units):
    t = time.perf_counter()
    out = list(pool.map(run_unit, units))
    dt = time.perf_counter() - t
    return dt, sum(r["success"] for o in out for r in o["records"])


def main(argv=None) -> int:
    with sigterm_as_interrupt():
        try:
            return _main(argv)
        except KeyboardInterrupt:
            print(f"{PROG}: interrupted; workers stopped, nothing written", file=sys.stderr)
            return 130


def _check(args) -> list:
    for name in ("cores", "repeats", "slots", "shard_episodes"):
        if getattr(args, name) < 1:
            raise fail(PROG, f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    try:
        check_gamma(args.gamma)
        check_output_path(args.json, "--json")
        return load_scenarios(args.scenarios)
    except (OSError, ValueError, OutputPathError) as e:
        raise fail(PROG, str(e)) from None


def _main(argv=None) -> int:
    ap = Parser(prog=PROG, description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", default="random-v2")
    ap.add_argument("--gamma", type=float, default=45.0)
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--slots", type=int, default=64)
    ap.add_argument("--shard-episodes", type=int, default=256)
    ap.add_argument("--json", default="results/bench_eval.json")
    args = ap.parse_args(argv)
    scenarios = _check(args)
    n = len(scenarios)
    cores = max(1, min(args.cores, numba.config.NUMBA_NUM_THREADS))

    # warm up (numba cache load / compile) the serial and the parallel kernels
    time_serial(args.gamma, scenarios[:4], 4, 1)
    time_serial(args.gamma, scenarios[: args.slots], args.slots, cores)

    spec = PolicySpec(f"fixed:{args.gamma:g}", "fixed", {"gamma": args.gamma})
    units = make_units([spec], scenarios, {}, shard_episodes=args.shard_episodes, slots=args.slots)
    t0 = time.perf_counter()
    pool = ProcessPoolExecutor(cores, mp_context=mp.get_context("spawn"), initializer=limit_threads)
    times: dict[str, list[float]] = {"serial": [], "threads": [], "pool": []}
    successes = {}
    try:
        warm = make_units([spec], scenarios[:cores], {}, shard_episodes=1, slots=1)
        list(pool.map(run_unit, warm))
        startup = time.perf_counter() - t0
        for _ in range(args.repeats):
            dt, successes["serial"] = time_serial(args.gamma, scenarios, args.slots, 1)
            times["serial"].append(dt)
            dt, successes["threads"] = time_serial(args.gamma, scenarios, args.slots, cores)
            times["threads"].append(dt)
            dt, successes["pool"] = time_pool(pool, units)
            times["pool"].append(dt)
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown()
    if len(set(successes.values())) != 1:
        raise SystemExit(f"modes disagree on the number of successes: {successes}")
    med = {k: statistics.median(v) for k, v in times.items()}
    result = {
        "scenarios": args.scenarios,
        "episodes": n,
        "policy": spec.label,
        "cores": cores,
        "slots": args.slots,
        "shard_episodes": args.shard_episodes,
        "repeats": args.repeats,
        "seconds": times,
        "median_seconds": med,
        "episodes_per_s": {k: n / v for k, v in med.items()},
        "speedup_vs_serial": {k: med["serial"] / v for k, v in med.items()},
        "pool_startup_s": startup,
        "successes": successes["serial"],
        "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None,
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numba": numba.__version__,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    print(
        f"{spec.label} on {args.scenarios} ({n} episodes), {cores} cores, medians of {args.repeats}:"
    )
    for k in times:
        print(
            f"  {k:8s} {med[k]:7.2f} s  {n / med[k]:8.1f} episodes/s  "
            f"x{med['serial'] / med[k]:.2f} vs serial"
        )
    print(f"  pool start-up (spawn + warm-up, not in the times above): {startup:.1f} s")
    print(f"  load average: {result['load_average']}")
    atomic_write(args.json, json.dumps(result, indent=1) + "\n", "--json")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
