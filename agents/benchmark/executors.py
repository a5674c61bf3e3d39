"""Units of work and the executors that run them.

The unit (policy x scenario shard x training seed) is :func:`run_unit`, a pure function of its
(picklable) description; units run serially, on a local process pool (spawned workers with one
numba/torch thread each) or on Ray, and the records are put back in order, so the results do
not depend on the executor, the number of workers or the shard size.

Interruption (SIGINT, or SIGTERM which the command line turns into the same
``KeyboardInterrupt``): the pool's pending units are cancelled, its worker processes are
terminated and joined, so no worker and no resource tracker outlives the run.
"""

from __future__ import annotations

import contextlib
import os
import time

from agents.benchmark.specs import KINDS, THREADS, BenchmarkError, PolicySpec


def limit_threads() -> None:
    """One numba / torch thread per worker process (the pool supplies the parallelism)."""
    import signal

    # a worker ignores SIGINT: the parent stops it (a Ctrl-C reaches the whole group)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    import numba

    numba.set_num_threads(1)
    THREADS["limited"] = True


def run_unit(unit: dict) -> dict:
    """Evaluate one unit ``{"key", "policy", "scenarios", "env_kwargs", "slots"}``: a pure
    function (same unit, same records) whatever process runs it."""
    t0 = time.perf_counter()
    worker = unit["policy"]
    kind = KINDS.get(worker["kind"])
    if kind is None:
        raise ValueError(f"unknown policy kind {worker['kind']!r}")
    records = kind.run(worker, unit["scenarios"], unit["env_kwargs"], int(unit.get("slots", 64)))
    return {
        "key": unit["key"],
        "records": records,
        "seconds": time.perf_counter() - t0,
        "episodes": unit["episodes"],
    }


def _ray_unit(unit: dict) -> dict:
    limit_threads()
    return run_unit(unit)


def make_units(
    policies: list[PolicySpec],
    scenarios: list[dict],
    env_kwargs: dict,
    *,
    shard_episodes: int = 256,
    slots: int = 64,
) -> list[dict]:
    """Split the work: every (policy, training seed) over shards of about ``shard_episodes``
    episodes (the oracle runs one episode per candidate gamma)."""
    units = []
    for p in policies:
        per = p.episodes_per_scenario()
        shard = max(1, int(shard_episodes) // per)
        kwargs = p.impl.env_kwargs(p, env_kwargs)
        for r, spec in enumerate(p.worker_specs()):
            for start in range(0, len(scenarios), shard):
                part = scenarios[start : start + shard]
                units.append(
                    {
                        "key": (p.label, r, start),
                        "policy": spec,
                        "scenarios": part,
                        "env_kwargs": kwargs,
                        "slots": max(1, min(int(slots), len(part) * per)),
                        "episodes": len(part) * per,
                    }
                )
    return units


def _progress(total: int, enabled: bool, desc: str):
    from agents.progress import progress_bar

    return progress_bar(total, desc=desc, unit="ep", enabled=enabled, smoothing=0.1)


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def stop_pool(pool) -> None:
    """Cancel what has not started, terminate and join the workers (no orphans)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    for proc in procs:
        proc.join(timeout=10)
        if proc.is_alive():
            proc.kill()
            proc.join(timeout=5)


@contextlib.contextmanager
def process_pool(workers: int):
    """A pool of ``workers`` spawned processes (:func:`limit_threads`: one thread each, SIGINT
    ignored); if the block ends by an exception (SIGINT, SIGTERM turned into one by
    :func:`deploy_env.cli.sigterm_as_interrupt`, an error) the pool is stopped
    (:func:`stop_pool`: no worker outlives the command), else shut down after its work."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(
        int(workers), mp_context=mp.get_context("spawn"), initializer=limit_threads
    )
    try:
        yield pool
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown(wait=True)


def _execute_pool(units, workers, bar, results):
    from concurrent.futures import as_completed

    n = max(1, min(int(workers or default_workers()), len(units)))
    with process_pool(n) as pool:
        futures = {pool.submit(run_unit, u): i for i, u in enumerate(units)}
        for fut in as_completed(futures):
            i = futures[fut]
            results[i] = fut.result()
            bar.update(units[i]["episodes"])


def execute(
    units: list[dict],
    executor: str = "process",
    *,
    workers: int | None = None,
    ray_address: str | None = None,
    progress: bool = True,
    desc: str = "benchmark",
) -> list[dict]:
    """Run the units; results in the order of ``units`` whatever the executor."""
    total = sum(u["episodes"] for u in units)
    results: list[dict | None] = [None] * len(units)
    if not units:
        return []
    with _progress(total, progress, desc) as bar:
        if executor == "serial":
            for i, u in enumerate(units):
                results[i] = run_unit(u)
                bar.update(u["episodes"])
        elif executor == "process":
            _execute_pool(units, workers, bar, results)
        elif executor == "ray":
            results = _execute_ray(units, ray_address or "local", workers, bar)
        else:
            raise ValueError(f"executor must be 'serial', 'process' or 'ray', got {executor!r}")
    return results  # type: ignore[return-value]


def connect_ray(address: str, num_cpus: int) -> None:
    """Start a Ray on this machine with ``num_cpus`` CPUs (``address`` "local") or join the
    cluster at ``address`` ("auto" or host:port); a BenchmarkError (a ValueError) naming
    ``--ray`` if neither works."""
    import ray

    try:
        if address == "local":
            ray.init(
                num_cpus=num_cpus,
                include_dashboard=False,
                log_to_driver=False,
                logging_level="ERROR",
            )
        else:
            ray.init(address=address, log_to_driver=False, logging_level="ERROR")
    except Exception as e:  # ConnectionError, ValueError, RuntimeError, ...
        raise BenchmarkError(f"--ray {address}: cannot start or reach Ray: {e}") from None


def _execute_ray(units, address, workers, bar):
    import ray

    started = False
    if not ray.is_initialized():
        connect_ray(address, int(workers or default_workers()))
        started = True
    try:
        remote = ray.remote(num_cpus=1, max_retries=2)(_ray_unit)
        refs = [remote.remote(u) for u in units]
        index = {ref: i for i, ref in enumerate(refs)}
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    bar.update(units[index[ref]]["episodes"])
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
        return ray.get(refs)
    finally:
        if started:
            ray.shutdown()


def collect(policies: list[PolicySpec], units: list[dict], results: list[dict]) -> dict:
    """``{label: [records of run 0 (per scenario), records of run 1, ...]}``."""
    by_key = {tuple(r["key"]): r["records"] for r in results}
    out: dict = {}
    for p in policies:
        runs = []
        for r in range(len(p.worker_specs())):
            parts = sorted(
                (u["key"][2], by_key[tuple(u["key"])])
                for u in units
                if u["key"][:2] == (p.label, r)
            )
            runs.append([rec for _, recs in parts for rec in recs])
        out[p.label] = runs
    return out
