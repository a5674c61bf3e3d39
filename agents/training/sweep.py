"""A set of training runs, every (variant, algorithm, seed) one train.py run directory.

``python -m agents.training.sweep --algos ppo,a2c --seeds 0-9 --variants random --out runs/sweep``

Layout: ``OUT/<variant>/<algo>/seed<k>/`` is exactly what ``python train.py --variant V --algo A
--seed K --out OUT/V/A/seedK`` writes (the benchmark reads it as ``"A:OUT/V/A/seed*/best"``);
each run's log goes to ``OUT/logs/<variant>-<algo>-seed<k>.log``. ``OUT/sweep.json`` records
the arguments every run is given beyond its own four, so that a later sweep into the same
``OUT`` trains the same task (adding algorithms, seeds or variants is allowed; other arguments
are refused).

What happens to each run, decided from its files before anything starts:

======== ============================================ ===========================================
status   files                                        action
======== ============================================ ===========================================
complete ``results.json``                             skipped: nothing is trained twice
resume   a checkpoint (``checkpoints/latest.json``) ``train.py --resume`` (the same steps)
restart  ``config.json`` only (stopped before its     ``train.py --overwrite`` (nothing trained is
         first checkpoint)                            lost: there is none)
new      nothing                                      ``train.py``
======== ============================================ ===========================================

Executors: by default a local pool of ``--workers`` runs at a time (the cores divided by
``--cpus-per-run``), each a ``train.py`` subprocess. ``--ray auto|ADDRESS`` sends one Ray task
per run instead (``ray.init(address=...)``; ``--ray local`` starts a Ray on this machine),
each declaring ``--cpus-per-run`` CPUs; the task writes the run directory at the path the
driver gives, so on a cluster ``OUT`` must be on storage that every node mounts at the same
path. ``--dry-run`` prints the plan (status and command of every run) and writes nothing.

Interruption (Ctrl-C, SIGTERM): every running train.py is sent SIGTERM, which keeps its last
checkpoint; the sweep exits 130 (143 for SIGTERM) and the same command resumes it. A run that
fails is reported with its log's path; the others go on, and the exit status is 1.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import json
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from agents.policies.learned import ALGOS, canonical_algo
from agents.scenarios.seeds import check_training_seed
from agents.scenarios.sets import FAMILIES
from deploy_env.cli import Parser, fail, interrupted, sigterm_as_interrupt
from deploy_env.files import OutputPathError, atomic_write, check_output_dir

MANIFEST = "sweep.json"
OWNED_FLAGS = ("--out", "--seed", "--algo", "--variant", "--resume", "--overwrite")
"""train.py's flags that the sweep sets for each run (refused in ``--train-args``)."""
MAX_SEEDS = 1000


@dataclasses.dataclass(frozen=True)
class Run:
    variant: str
    algo: str
    seed: int
    out: Path
    log: Path
    status: str  # complete | resume | restart | new

    @property
    def name(self) -> str:
        return f"{self.variant}/{self.algo}/seed{self.seed}"

    def argv(self, train_args: list[str]) -> list[str]:
        """train.py's arguments for this run."""
        mode = {"resume": ["--resume"], "restart": ["--overwrite"]}.get(self.status, [])
        return [
            "--variant",
            self.variant,
            "--algo",
            self.algo,
            "--seed",
            str(self.seed),
            "--out",
            str(self.out),
            *mode,
            "--quiet",  # the log keeps the progress lines; progress.csv has the table
            *train_args,
        ]


# ------------------------------------------------------------------------------ arguments
def parse_seeds(text: str) -> list[int]:
    """``"0-9"``, ``"0,3,5"`` or ``"0-4,10"``: the training seeds, sorted, without repeats."""
    too_many = argparse.ArgumentTypeError(f"give 1 to {MAX_SEEDS} non-negative seeds, got {text!r}")
    seeds: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        try:
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if hi < lo:
                    raise ValueError
            else:
                lo = hi = int(part)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{part!r} is not a seed or a range LO-HI (LO <= HI) in {text!r}"
            ) from None
        if hi - lo + 1 > MAX_SEEDS:  # the size before the range is expanded
            raise too_many
        seeds.update(range(lo, hi + 1))
        if len(seeds) > MAX_SEEDS:
            raise too_many
    if not seeds or min(seeds) < 0:
        raise too_many
    return sorted(seeds)


def parse_algos(text: str) -> list[str]:
    out = []
    for a in text.split(","):
        try:
            name = canonical_algo(a.strip())
        except (KeyError, ValueError):
            raise argparse.ArgumentTypeError(f"{a.strip()!r} is not one of {list(ALGOS)}") from None
        if name not in out:
            out.append(name)
    return out


def parse_variants(text: str) -> list[str]:
    out = []
    for v in text.split(","):
        v = v.strip()
        if v not in FAMILIES:
            raise argparse.ArgumentTypeError(f"{v!r} is not one of {list(FAMILIES)}")
        if v not in out:
            out.append(v)
    return out


def build_parser() -> Parser:
    p = Parser(
        prog="python -m agents.training.sweep",
        description="Train every (variant, algorithm, seed) as a train.py run directory under "
        "--out; complete runs are skipped, interrupted ones resumed.",
    )
    p.add_argument("--algos", type=parse_algos, default=["ppo"], help="e.g. ppo,a2c (ppo)")
    p.add_argument("--seeds", type=parse_seeds, default=list(range(10)), help="e.g. 0-9 (0-9)")
    p.add_argument(
        "--variants", type=parse_variants, default=["random"], help="e.g. random,note (random)"
    )
    p.add_argument("--out", type=Path, default=Path("runs/sweep"), help="(runs/sweep)")
    p.add_argument(
        "--train-args",
        default="",
        help="more train.py arguments for every run, one string, e.g. "
        "'--timesteps 200000 --eval-episodes 1000' (not " + ", ".join(OWNED_FLAGS) + ")",
    )
    p.add_argument(
        "--workers", type=int, default=None, help="runs at a time (the cores / --cpus-per-run)"
    )
    p.add_argument(
        "--cpus-per-run", type=int, default=1, help="CPUs each run is given (1; Ray: declared)"
    )
    p.add_argument(
        "--ray",
        default=None,
        metavar="auto|local|ADDRESS",
        help="run each run as a Ray task (auto: the running cluster; local: a Ray on this machine)",
    )
    p.add_argument("--dry-run", action="store_true", help="print the plan, write nothing")
    return p


def _train_option(parser, token: str) -> str | None:
    """The train.py flag that ``token`` (an argument of ``--train-args``) names as train.py's
    argparse reads it: an exact flag, ``--flag=value``, or an abbreviation (``--see``: ``--seed``);
    None for a value or an unknown flag (train.py's parser refuses the latter).  A ValueError
    for an abbreviation of several flags."""
    if not token.startswith("--") or len(token) < 3:
        return "-h" if token == "-h" else None
    name = token.split("=", 1)[0]
    flags = [o for action in parser._actions for o in action.option_strings]
    if name in flags:
        return name
    matches = [o for o in flags if o.startswith(name)]
    if len(matches) > 1:
        raise ValueError(
            f"--train-args: {name} is ambiguous for train.py (it could be {', '.join(matches)}); "
            "give the whole flag"
        )
    return matches[0] if matches else None


def check_train_args(text: str) -> list[str]:
    """``--train-args`` split as a shell would, checked by train.py's own parser."""
    from agents.training.cli import build_parser as train_parser

    try:
        args = shlex.split(text)
    except ValueError as e:
        raise ValueError(f"--train-args {text!r}: {e}") from None
    parser = train_parser()
    for a in args:
        if a == "--":  # the end of the options: train.py refuses what follows
            break
        flag = _train_option(parser, a)
        if flag in OWNED_FLAGS:
            given = a.split("=", 1)[0]
            what = flag if given == flag else f"{given} (train.py's {flag})"
            raise ValueError(f"--train-args: {what} is set by the sweep for each run")
        if flag in ("-h", "--help"):
            raise ValueError(f"--train-args: {a} is not a training argument")

    def refuse(message):  # train.py's own check, reported as the sweep's one line
        raise ValueError(f"--train-args {text!r}: train.py refuses it: {message}")

    parser.error = refuse
    parser.parse_args(args)
    return args


# ------------------------------------------------------------------------------ the plan
def run_status(out: Path) -> str:
    if (out / "results.json").is_file():
        return "complete"
    if (out / "checkpoints" / "latest.json").is_file():
        return "resume"
    if (out / "config.json").exists():
        return "restart"
    return "new"


def check_sweep_dir(out: Path, train_args: list[str]) -> bool:
    """``out`` as a sweep directory: new, empty, or a sweep of the same ``train_args``;
    whether its manifest must be written.  ValueError naming the path otherwise."""
    check_output_dir(out, "--out")
    manifest = out / MANIFEST
    if manifest.is_file():
        try:
            old = json.loads(manifest.read_text())["train_args"]
        except (ValueError, KeyError, TypeError):
            raise ValueError(f"--out {out}: {manifest} is not a sweep manifest") from None
        if old != train_args:
            raise ValueError(
                f"--out {out}: its runs were trained with --train-args {shlex.join(old)!r}, not "
                f"{shlex.join(train_args)!r}; give another --out"
            )
        return False
    if out.exists() and any(p.name != LOCK_FILE for p in out.iterdir()):
        raise ValueError(
            f"--out {out}: holds files but no {MANIFEST}, so it is not a sweep's; its files are "
            "not touched: give a new or empty directory"
        )
    return True


def plan(args) -> list[Run]:
    runs = []
    for v in args.variants:
        for a in args.algos:
            for s in args.seeds:
                out = args.out / v / a / f"seed{s}"
                log = args.out / "logs" / f"{v}-{a}-seed{s}.log"
                runs.append(Run(v, a, s, out, log, run_status(out)))
    return runs


def command(run: Run, train_args: list[str]) -> list[str]:
    return [sys.executable, "-m", "agents.training", *run.argv(train_args)]


def child_env(cpus: int) -> dict:
    env = dict(os.environ)
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS"):
        env[var] = str(cpus)
    return env


# ------------------------------------------------------------------------------ one run
RUNNING: set = set()
"""The train.py processes this process has started and not yet seen end."""
_LOCK = threading.Lock()


def interrupt_running(timeout: float = 150.0) -> None:
    """Send SIGTERM to every running train.py (it stops as on Ctrl-C and keeps its last
    checkpoint) and wait.  SIGTERM, not SIGINT: a sweep started in the background of a script
    (``nohup ... &``) passes SIGINT on ignored to its children, SIGTERM never."""
    with _LOCK:
        procs = list(RUNNING)
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
    for proc in procs:
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def execute(cmd: list[str], log: str, cwd: str | None, cpus: int) -> dict:
    """Run ``cmd`` (one train.py, in a session of its own) with its output appended to
    ``log``.  On KeyboardInterrupt (a Ray task cancelled) the child gets SIGTERM and is waited
    for; the local pool's driver does the same through :func:`interrupt_running`."""
    Path(log).parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with open(log, "a") as fh:
        fh.write(f"\n$ {shlex.join(cmd)}\n")
        fh.flush()
        proc = subprocess.Popen(
            cmd, cwd=cwd, env=child_env(cpus), stdout=fh, stderr=subprocess.STDOUT,
            start_new_session=True,
        )  # fmt: skip
        with _LOCK:
            RUNNING.add(proc)
        try:
            rc = proc.wait()
        except BaseException:
            interrupt_running()
            raise
        finally:
            with _LOCK:
                RUNNING.discard(proc)
    return {"returncode": rc, "seconds": time.perf_counter() - t0}


def _ray_execute(cmd, log, cwd, cpus):
    """:func:`execute` in a Ray worker: its own Python (the package installed there), and the
    driver's directory where this node has it (the paths of the run are absolute)."""
    return execute([sys.executable, *cmd[1:]], log, cwd if os.path.isdir(cwd) else None, cpus)


# ------------------------------------------------------------------------------ executors
def run_local(todo: list[Run], train_args, workers: int, cpus: int, report) -> None:
    """``workers`` runs at a time, each a train.py subprocess watched by a thread."""
    cwd = str(Path.cwd())
    stop = threading.Event()

    def one(run: Run):
        if stop.is_set():
            return None
        return execute(command(run, train_args), str(run.log), cwd, cpus)

    pool = concurrent.futures.ThreadPoolExecutor(max_workers=workers)
    futures = {pool.submit(one, r): r for r in todo}
    try:
        for fut in concurrent.futures.as_completed(futures):
            res = fut.result()
            if res is not None:
                report(futures[fut], res)
    except BaseException:
        stop.set()
        for f in futures:
            f.cancel()
        interrupt_running()
        raise
    finally:
        pool.shutdown(wait=True)


def run_ray(todo: list[Run], train_args, cpus: int, report) -> None:
    """One Ray task per run (Ray connected by the benchmark's
    :func:`~agents.benchmark.executors.connect_ray`), each declaring ``cpus`` CPUs; Ray is shut
    down at the end."""
    import ray

    try:
        task = ray.remote(num_cpus=cpus, max_retries=0)(_ray_execute)
        cwd = str(Path.cwd())
        refs = {}
        for r in todo:
            where = dataclasses.replace(r, out=r.out.resolve(), log=r.log.resolve())
            refs[task.remote(command(where, train_args), str(where.log), cwd, cpus)] = r
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                report(refs[done[0]], ray.get(done[0]))
        except BaseException:
            for ref in pending:
                ray.cancel(ref)  # KeyboardInterrupt in the task: its train.py gets SIGTERM
            for ref in pending:
                try:
                    ray.get(ref, timeout=150)
                except Exception:
                    pass
            raise
    finally:
        ray.shutdown()


# ------------------------------------------------------------------------------ main
LOCK_FILE = ".sweep.lock"


def take_lock(out: Path, prog: str):
    """An exclusive lock on ``out`` for the sweep's life (the open file; the OS drops it when
    the process ends): two sweeps never train one run at once."""
    import fcntl

    out.mkdir(parents=True, exist_ok=True)
    fh = open(out / LOCK_FILE, "a")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.close()
        raise fail(
            prog, f"--out {out}: another sweep is running there ({out / LOCK_FILE})"
        ) from None
    return fh


def results_row(run: Run) -> dict:
    """What a finished run's results.json says (CPU seconds included)."""
    try:
        r = json.loads((run.out / "results.json").read_text())
    except (OSError, ValueError):
        return {}
    return {
        "num_timesteps": r.get("num_timesteps"),
        "train_cpu_seconds": r.get("train_cpu_seconds"),
        "total_cpu_seconds": r.get("total_cpu_seconds"),
    }


def resolve(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    prog = parser.prog
    if args.cpus_per_run < 1:
        raise fail(prog, f"--cpus-per-run must be >= 1, got {args.cpus_per_run}")
    if args.workers is None:
        args.workers = max(1, (os.cpu_count() or 1) // args.cpus_per_run)
    if args.workers < 1:
        raise fail(prog, f"--workers must be >= 1, got {args.workers}")
    for s in args.seeds:
        try:
            check_training_seed(s)
        except ValueError as e:
            raise fail(prog, f"--seeds: {e}") from None
    try:
        args.train_args = check_train_args(args.train_args)
        write_manifest = check_sweep_dir(args.out, args.train_args)
    except (ValueError, OutputPathError) as e:
        raise fail(prog, str(e)) from None
    return args, write_manifest


def print_plan(runs: list[Run], args, dry_run: bool) -> None:
    counts = {s: sum(r.status == s for r in runs) for s in ("complete", "resume", "restart", "new")}
    todo = sum(r.status != "complete" for r in runs)
    executor = f"Ray ({args.ray})" if args.ray else f"local pool of {args.workers}"
    print(
        f"{len(runs)} runs under {args.out}: "
        + ", ".join(f"{n} {s}" for s, n in counts.items() if n)
        + ("" if dry_run else f"; {todo} to run on a {executor}"),
        flush=True,
    )
    if dry_run:
        for r in runs:
            line = (
                "(skipped)" if r.status == "complete" else shlex.join(command(r, args.train_args))
            )
            print(f"  {r.status:8s} {r.name:28s} {line}")


def train_runs(args, prog: str) -> int:
    """Every run of the plan not complete (the plan made under the lock); 0 if all end
    complete, 1 if one failed."""
    runs = plan(args)
    print_plan(runs, args, dry_run=False)
    todo = [r for r in runs if r.status != "complete"]
    failed = []

    def report(run: Run, res: dict) -> None:
        ok = res["returncode"] == 0 and run_status(run.out) == "complete"
        if not ok:
            failed.append(run)
        cpu = results_row(run).get("total_cpu_seconds")
        cpu_text = f", {cpu:.0f} s CPU" if cpu is not None else ""
        print(
            f"{'done' if ok else 'FAILED'} {run.name}: exit {res['returncode']}, "
            f"{res['seconds']:.0f} s{cpu_text}; log {run.log}",
            flush=True,
        )

    with sigterm_as_interrupt():
        try:
            if args.ray:
                run_ray(todo, args.train_args, args.cpus_per_run, report)
            else:
                run_local(todo, args.train_args, args.workers, args.cpus_per_run, report)
        except KeyboardInterrupt as e:
            what = "every run keeps its last checkpoint: run the same command again to resume"
            raise SystemExit(interrupted(prog, e, what)) from None
    if failed:
        print(f"{len(failed)} of {len(todo)} runs failed: " + ", ".join(r.name for r in failed))
        return 1
    print(f"all {len(runs)} runs complete under {args.out}")
    return 0


def main(argv=None) -> int:
    args, write_manifest = resolve(argv)
    prog = "python -m agents.training.sweep"
    if args.dry_run:
        print_plan(plan(args), args, dry_run=True)
        return 0
    if args.ray:
        from agents.benchmark.executors import connect_ray

        try:  # before anything is written: an unreachable cluster changes nothing
            connect_ray(args.ray, args.workers * args.cpus_per_run)
        except ValueError as e:
            raise fail(prog, str(e)) from None
    try:
        lock = take_lock(args.out, prog)
    except SystemExit:
        if args.ray:
            import ray

            ray.shutdown()
        raise
    try:
        if write_manifest:
            manifest = json.dumps({"train_args": args.train_args}, indent=1) + "\n"
            atomic_write(args.out / MANIFEST, manifest, MANIFEST)
        return train_runs(args, prog)
    finally:
        lock.close()  # the lock ends with the sweep


if __name__ == "__main__":
    # run the importable module, not this __main__ copy: Ray pickles its task by reference
    from agents.training.sweep import main as _main

    raise SystemExit(_main())
