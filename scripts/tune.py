"""Hyperparameter search for train.py's agents (Optuna TPE with median pruning).

    python scripts/tune.py [--algo ppo] [--trials 20] [--total-trials N] [--timesteps 150000]
                           [--reports 6] [--val-episodes 100] [--seed 0] [--out runs/tune_ppo]
                           [--storage runs/tune_ppo.journal | sqlite:///runs/tune.db]
                           [--study-name tune_ppo] [--prune-startup 5] [--prune-warmup 1]

Each trial trains ``--timesteps`` steps with sampled hyperparameters (the others from
``agents/hyperparams/<algo>.yml``) through ``train.main`` and scores the best mean return on
the validation scenarios (the ``validation-random`` seeds of train.py; never the held-out
set).  The first trial of a study is the YAML's own values (enqueued), so that the defaults
are scored by the same protocol inside the study.  The validation evaluations during training
are Optuna's intermediate values (step k = the k-th validation): Optuna's MedianPruner stops a
trial whose best value so far is below the median of the completed trials at the same
validation (not before ``--prune-startup`` trials have completed, nor before validation
``--prune-warmup``; never the defaults' trial, never at a trial's last validation).

Several workers: give each process (on one machine or several) the same ``--storage`` and
``--study-name``; a worker joins the study if it exists (its protocol, the flags that define a
trial's score, must match) and runs ``--trials`` trials or until the study has
``--total-trials`` complete or pruned trials.  ``--storage`` is an RDB URL
(``sqlite:///runs/tune.db``, ``postgresql://user@host/db``) or the path of a journal file
(Optuna's JournalStorage: an append-only file with a lock, fit for a shared filesystem).  An
interrupted study continues where it stopped when the same command is run again.

Results go to ``--out``: ``trials.csv`` (one row per trial of the whole study), ``best.yml``
(the best trial's values in RL Zoo format with the study's numbers in a comment, to merge into
agents/hyperparams by hand) and ``trial_<n>/`` (each trial's run).  Needs
``pip install -e .[tune]`` (optuna); without it a plain random search runs (no ``--storage``).
Bad arguments are one line on stderr (exit status 2); SIGINT / SIGTERM stop the current trial
(it is marked failed in the study; exit status 130); ``--help`` writes nothing.
"""

from __future__ import annotations

import math
import random
import shlex
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

from agents import training
from agents.policies.learned import ENV_ID, canonical_algo
from agents.training.cli import LIMITS as TRAIN_LIMITS
from agents.training.hyperparams import load_hyperparams
from agents.training.run import VALIDATION_RANGE
from agents.training.tuning import (
    best_yaml,
    csv_text,
    hp_flags,
    make_storage,
    params_hyperparams,
    sample,
    summary,
    trial_rows,
    yaml_params,
)
from deploy_env.cli import (
    Parser,
    Terminated,
    fail,
    interrupted,
    named_int_in,
    sigterm_as_interrupt,
)
from deploy_env.files import OutputPathError, atomic_write, check_outputs

PROG = "scripts/tune.py"
# the flags that define a trial's score: every worker of a study must share them
PROTOCOL = ("algo", "timesteps", "reports", "val_episodes", "seed", "n_envs")
PROTOCOL += ("prune_startup", "prune_warmup")


def run_trial(args, number: int, hp: dict, report=None) -> dict:
    """train.py's run of one trial (its result dict)."""
    out = args.out / f"trial_{number:03d}"
    argv = [
        "--algo",
        args.algo,
        "--timesteps",
        str(args.timesteps),
        "--seed",
        str(args.seed),
        *(["--n-envs", str(args.n_envs)] if args.n_envs is not None else []),
        "--out",
        str(out),
        "--overwrite",
        "--no-final-eval",
        "--no-progress-bar",
        "--quiet",
        "--eval-freq",
        str(max(1, args.timesteps // args.reports)),
        "--checkpoint-freq",
        "0",
        "--val-episodes",
        str(args.val_episodes),
        "--hyperparams",
        *hp_flags(hp),
    ]
    try:
        return training.main(argv, on_validate=report)
    except SystemExit as e:  # train.py's own exits: 130 / 143 interrupted, 2 refused
        if e.code in (130, 143):
            raise (Terminated() if e.code == 143 else KeyboardInterrupt()) from None
        raise RuntimeError(f"train.py refused trial {number} (exit status {e.code})") from None


def main(argv=None) -> None:
    with sigterm_as_interrupt():
        try:
            _main(argv)
        except KeyboardInterrupt as e:
            what = "the study keeps its finished trials (run the same command with a --storage "
            raise SystemExit(interrupted(PROG, e, what + "to continue it)")) from None
        except RuntimeError as e:
            print(f"{PROG}: error: {e}", file=sys.stderr)
            raise SystemExit(1) from None


def build_parser() -> Parser:
    p = Parser(prog=PROG, description=__doc__.split("\n")[0])
    p.add_argument("--algo", default="ppo")
    p.add_argument(
        "--trials",
        type=named_int_in("--trials", 1, 100_000),
        default=20,
        help="trials of this worker",
    )
    p.add_argument(
        "--total-trials",
        type=int,
        default=None,
        help="stop when the study has this many complete or pruned trials (all workers)",
    )
    p.add_argument(
        "--timesteps",
        type=named_int_in("--timesteps", *TRAIN_LIMITS["timesteps"]),
        default=150_000,
        help="training steps per trial (train.py's range)",
    )
    p.add_argument(
        "--reports",
        type=named_int_in("--reports", 1, 1000),
        default=6,
        help="validations per trial, at most --timesteps (a validation falls at the end of a "
        "rollout, so a trial of few rollouts validates fewer times)",
    )
    p.add_argument(
        "--val-episodes",
        type=named_int_in("--val-episodes", *TRAIN_LIMITS["val_episodes"]),
        default=100,
        help="validation scenarios per report (train.py's range)",
    )
    p.add_argument(
        "--seed",
        type=named_int_in("--seed", *TRAIN_LIMITS["seed"]),
        default=0,
        help="training seed of every trial (train.py's range)",
    )
    p.add_argument(
        "--n-envs",
        type=named_int_in("--n-envs", *TRAIN_LIMITS["n_envs"]),
        default=None,
        help="training envs (the YAML's n_envs; train.py's range)",
    )
    p.add_argument(
        "--storage",
        default=None,
        help="study storage shared by workers: an RDB URL (sqlite:///runs/tune.db, "
        "postgresql://...) or a journal file path (runs/tune.journal); default in memory",
    )
    p.add_argument("--study-name", default=None, help="optuna study name (tune_<algo>)")
    p.add_argument("--prune-startup", type=int, default=5, help="completed trials before pruning")
    p.add_argument("--prune-warmup", type=int, default=1, help="validations before pruning")
    p.add_argument(
        "--no-default-trial", action="store_true", help="do not enqueue the YAML's values"
    )
    p.add_argument("--out", type=Path, default=None)
    return p


def check_args(args) -> None:
    try:
        args.algo = canonical_algo(args.algo)
    except ValueError as e:
        raise fail(PROG, f"--algo: {e}") from None
    if args.reports > args.timesteps:
        raise fail(PROG, f"--reports must be <= --timesteps ({args.timesteps}), got {args.reports}")
    if args.total_trials is not None and args.total_trials < 1:
        raise fail(PROG, f"--total-trials must be >= 1, got {args.total_trials}")
    for name in ("prune_startup", "prune_warmup"):
        if getattr(args, name) < 0:
            raise fail(PROG, f"--{name.replace('_', '-')} must be >= 0, got {getattr(args, name)}")
    if args.study_name is not None and not args.study_name.strip():
        raise fail(PROG, "--study-name must not be empty")
    args.out = args.out or Path("runs") / f"tune_{args.algo}"
    journal = args.storage if args.storage and "://" not in args.storage else None
    journal = None if journal is not None and Path(journal).is_dir() else journal  # refused later
    try:
        check_outputs(
            [("--out", args.out / "best.yml"), ("--out", args.out / "trials.csv")],
            [("--storage", journal)],
            dirs=[("--out", args.out)],
        )
    except OutputPathError as e:
        raise fail(PROG, str(e)) from None


def _main(argv=None) -> None:
    args = build_parser().parse_args(argv)
    check_args(args)
    command = shlex.join(["python", PROG, *(sys.argv[1:] if argv is None else argv)])
    try:
        import optuna
    except ImportError:
        optuna = None
    if optuna is None and args.storage is not None:
        raise fail(PROG, "--storage needs optuna: pip install -e .[tune]")
    try:
        storage = make_storage(args.storage)
    except Exception as e:  # a bad path, an unknown scheme, a database that cannot be reached
        raise fail(PROG, f"--storage {args.storage}: {_one_line(e)}") from None
    defaults = None
    if not args.no_default_trial:
        defaults = load_hyperparams(args.algo)
        try:
            yaml_params(args.algo, defaults)
        except ValueError as e:
            print(f"{PROG}: the YAML's values are not enqueued: {e}", file=sys.stderr)
            defaults = None
    if optuna is not None:
        rows, best_hp = optuna_search(args, optuna, storage, defaults)
    else:
        rows, best_hp = random_search(args, defaults)
    write_outputs(args, rows, best_hp, command)


def _one_line(e: Exception) -> str:
    text = str(e).strip().splitlines()
    return f"{type(e).__name__}: {text[0] if text else ''}"


def _print_trial(row: dict) -> None:
    print(
        f"trial {row['trial']}: {row['state']} value {row['value']:.4f} "
        f"({row['reports']} validations, {row['seconds']:.0f} s, {row['source']})",
        flush=True,
    )


def optuna_search(args, optuna, storage, defaults):
    from optuna.study import MaxTrialsCallback
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.ERROR)  # one line per trial is ours
    name = args.study_name or f"tune_{args.algo}"
    protocol = {k: getattr(args, k) for k in PROTOCOL} | {"env_id": ENV_ID}
    try:
        study = optuna.create_study(
            study_name=name,
            storage=storage,
            load_if_exists=True,
            direction="maximize",
            pruner=optuna.pruners.MedianPruner(
                n_startup_trials=args.prune_startup, n_warmup_steps=args.prune_warmup
            ),
        )
        saved = study.user_attrs.get("protocol")
        if saved is None:
            study.set_user_attr("protocol", protocol)
        elif saved != protocol:
            diff = ", ".join(
                f"{k} {saved.get(k)!r} (this worker: {protocol.get(k)!r})"
                for k in sorted(set(saved) | set(protocol))
                if saved.get(k) != protocol.get(k)
            )
            raise fail(PROG, f"--study-name {name}: the study in --storage has {diff}")
    except SystemExit:
        raise
    except Exception as e:
        raise fail(PROG, f"--storage {args.storage}: {_one_line(e)}") from None
    trials = study.get_trials(deepcopy=False)
    # the first worker draws reproducibly from --seed; a joining worker must draw other trials
    study.sampler = optuna.samplers.TPESampler(
        seed=args.seed if not trials else None, n_startup_trials=5, constant_liar=True
    )
    if defaults is not None and not any(
        t.user_attrs.get("source") == "defaults" and t.state != TrialState.FAIL for t in trials
    ):
        study.enqueue_trial(yaml_params(args.algo, defaults), user_attrs={"source": "defaults"})

    def objective(trial):
        def suggest(pname, kind, space):
            if kind == "cat":
                return trial.suggest_categorical(pname, space)
            return trial.suggest_float(pname, *space, log=True)

        hp = sample(args.algo, suggest)
        trial.set_user_attr("hyperparams", hp)
        prunable = trial.user_attrs.get("source") != "defaults"
        k = [0]

        def report(entry):
            trial.report(entry["mean_return"], k[0])
            k[0] += 1
            if prunable and entry["step"] < args.timesteps and trial.should_prune():
                trial.set_user_attr("num_timesteps", entry["step"])
                raise optuna.TrialPruned(
                    f"validation {k[0] - 1} at {entry['step']} steps: {entry['mean_return']:.4f}"
                )

        result = run_trial(args, trial.number, hp, report)
        trial.set_user_attr("num_timesteps", result["num_timesteps"])
        trial.set_user_attr("best_step", result["best_step"])
        return float(result["best_val_return"])

    def after_trial(study, frozen):
        rows = trial_rows(study.get_trials(deepcopy=False))
        atomic_write(args.out / "trials.csv", csv_text(rows), "trials.csv")
        _print_trial(next(r for r in rows if r["trial"] == frozen.number))

    finished = (TrialState.COMPLETE, TrialState.PRUNED)
    n_finished = len(study.get_trials(deepcopy=False, states=finished))
    args.out.mkdir(parents=True, exist_ok=True)
    if args.total_trials is not None and n_finished >= args.total_trials:
        print(f"study {name} already has {n_finished} >= --total-trials finished trials")
    else:
        callbacks = [after_trial]
        if args.total_trials is not None:
            # other workers' running trials count: the study stops at --total-trials, not one
            # more per worker (a trial of a killed worker counts until it is marked failed:
            # at once with an RDB storage's heartbeat, never in a journal file)
            running = (*finished, TrialState.RUNNING)
            callbacks.append(MaxTrialsCallback(args.total_trials, states=running))
        study.optimize(objective, n_trials=args.trials, callbacks=callbacks)
    rows = trial_rows(study.get_trials(deepcopy=False))
    done = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))]
    best_hp = None
    if done:
        best = max(done, key=lambda t: t.value)
        best_hp = best.user_attrs.get("hyperparams") or params_hyperparams(args.algo, best.params)
    return rows, best_hp


def random_search(args, defaults):
    """The fallback without optuna: random draws from the same space, no pruning."""
    rng = random.Random(args.seed)
    rows: list[dict] = []
    best_hp, best_value = None, -math.inf
    args.out.mkdir(parents=True, exist_ok=True)
    n = args.trials if args.total_trials is None else min(args.trials, args.total_trials)
    for number in range(n):

        def suggest(name, kind, space):
            if kind == "cat":
                return rng.choice(space)
            lo, hi = space
            return math.exp(rng.uniform(math.log(lo), math.log(hi)))

        if number == 0 and defaults is not None:
            params = yaml_params(args.algo, defaults)
            hp, source = params_hyperparams(args.algo, params), "defaults"
        else:
            hp, source = sample(args.algo, suggest), "sampler"
        t0 = time.perf_counter()
        reports: list[float] = []
        result = run_trial(args, number, hp, lambda e, r=reports: r.append(e["mean_return"]))
        value = float(result["best_val_return"])
        rows.append(
            {
                "trial": number,
                "state": "complete",
                "value": value,
                "seconds": round(time.perf_counter() - t0, 1),
                "source": source,
                "reports": len(reports),
                "last_report": reports[-1] if reports else math.nan,
                "timesteps": result["num_timesteps"],
                **hp,
            }
        )
        atomic_write(args.out / "trials.csv", csv_text(rows), "trials.csv")
        _print_trial(rows[-1])
        if value > best_value:
            best_hp, best_value = hp, value
    return rows, best_hp


def write_outputs(args, rows: list[dict], best_hp: dict | None, command: str) -> None:
    atomic_write(args.out / "trials.csv", csv_text(rows), "trials.csv")
    s = summary(rows)
    if best_hp is None or s["best"] is None:
        print(f"no completed trial; {args.out / 'trials.csv'} lists the {len(rows)} trials")
        return
    best, default = s["best"], s["default"]
    when = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    header = [
        f"{PROG} study {args.study_name or 'tune_' + args.algo} on {ENV_ID}, {when}",
        f"command: {command}",
        f"protocol: {args.timesteps} training steps per trial (seed {args.seed}), "
        f"{args.reports} validations on the first {args.val_episodes} {VALIDATION_RANGE} "
        "scenarios; value = the best validation mean return",
        f"trials: {s['trials']} ({s['complete']} complete, {s['pruned']} pruned, "
        f"{s['failed']} failed" + (f", {s['running']} running)" if s["running"] else ")"),
        f"best: trial {best['trial']}, value {best['value']:.4f}",
    ]
    if default is not None and default["state"] == "complete":
        delta = best["value"] - default["value"]
        header.append(
            f"defaults (agents/hyperparams/{args.algo}.yml): trial {default['trial']}, value "
            f"{default['value']:.4f}; best - defaults = {delta:+.4f}"
        )
    text = best_yaml(ENV_ID, best_hp, header)
    atomic_write(args.out / "best.yml", text, "best.yml")
    print("\n".join(header))
    print(f"written to {args.out / 'best.yml'} and {args.out / 'trials.csv'}")


if __name__ == "__main__":
    main()
