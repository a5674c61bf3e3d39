"""Hyperparameter search for train.py's agents (Optuna TPE with median pruning).

    python scripts/tune.py [--algo ppo] [--trials 20] [--timesteps 150000]
                           [--out runs/tune_ppo] [--seed 0] [--storage sqlite:///runs/tune.db]

Each trial trains ``--timesteps`` steps with sampled hyperparameters (the others from
``agents/hyperparams/<algo>.yml``) through ``train.main`` and scores the best mean return on
the validation scenarios (the ``validation-random-v2`` seeds; never the held-out set); the
validation evaluations during training are Optuna's intermediate values, so hopeless trials
stop early.  Results go to ``--out``: ``trials.csv`` (one row per trial) and ``best.yml``
(the best trial's values in RL Zoo format, to merge into agents/hyperparams by hand).
Needs ``pip install -e .[tune]`` (optuna); without it a plain random search runs.  Bad
arguments are one line on stderr (exit status 2); SIGINT / SIGTERM stop after the current
trial's last checkpoint (exit status 130); ``--help`` writes nothing.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import random
import sys
import time
from pathlib import Path

from agents import training
from agents.cliutil import Parser, fail, sigterm_as_interrupt
from agents.policies.learned import ENV_ID, canonical_algo
from deploy_env.files import OutputPathError, atomic_write, check_output_path

PROG = "scripts/tune.py"

NETS = {"small": "dict(net_arch=[64, 64])", "medium": "dict(net_arch=[128, 128])"}


def sample(algo: str, suggest) -> dict:
    """Hyperparameters of one trial; ``suggest(name, kind, choices_or_range)``."""
    if algo in ("ppo", "ppo_lstm"):
        hp = {
            "n_steps": suggest("n_steps", "cat", [32, 64, 128]),
            "batch_size": suggest("batch_size", "cat", [128, 256, 512]),
            "n_epochs": suggest("n_epochs", "cat", [5, 10, 20]),
            "gamma": suggest("gamma", "cat", [0.98, 0.99, 0.995, 0.999]),
            "gae_lambda": suggest("gae_lambda", "cat", [0.9, 0.95, 0.98, 1.0]),
            "learning_rate": suggest("learning_rate", "log", (1e-4, 3e-3)),
            "ent_coef": suggest("ent_coef", "cat", [0.0, 1e-4, 1e-3, 1e-2]),
            "clip_range": suggest("clip_range", "cat", [0.1, 0.2, 0.3]),
            "policy_kwargs": NETS[suggest("net", "cat", list(NETS))],
        }
    elif algo == "a2c":
        hp = {
            "n_steps": suggest("n_steps", "cat", [5, 8, 16, 32]),
            "gamma": suggest("gamma", "cat", [0.98, 0.99, 0.995, 0.999]),
            "gae_lambda": suggest("gae_lambda", "cat", [0.9, 0.95, 1.0]),
            "learning_rate": suggest("learning_rate", "log", (1e-4, 3e-3)),
            "ent_coef": suggest("ent_coef", "log", (1e-6, 1e-2)),
            "policy_kwargs": NETS[suggest("net", "cat", list(NETS))],
        }
    else:  # dqn, qrdqn
        hp = {
            "learning_rate": suggest("learning_rate", "log", (1e-4, 3e-3)),
            "batch_size": suggest("batch_size", "cat", [64, 128, 256]),
            "gamma": suggest("gamma", "cat", [0.98, 0.99, 0.995]),
            "train_freq": suggest("train_freq", "cat", [1, 4, 8]),
            "target_update_interval": suggest("target_update_interval", "cat", [500, 1000, 5000]),
            "exploration_fraction": suggest("exploration_fraction", "cat", [0.05, 0.1, 0.2]),
            "exploration_final_eps": suggest("exploration_final_eps", "cat", [0.0, 0.01, 0.02]),
            "policy_kwargs": NETS[suggest("net", "cat", list(NETS))],
        }
    if "learning_rate" in hp and suggest("lr_schedule", "cat", ["constant", "linear"]) == "linear":
        hp["learning_rate"] = f"lin_{hp['learning_rate']:.3g}"
    return hp


def hp_flags(hp: dict) -> list[str]:
    return [f"{k}:{json.dumps(v)}" for k, v in hp.items()]


def run_trial(args, number: int, hp: dict, report=None) -> float:
    out = args.out / f"trial_{number:03d}"
    argv = [
        "--algo",
        args.algo,
        "--timesteps",
        str(args.timesteps),
        "--seed",
        str(args.seed),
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
    result = training.main(argv, on_validate=report)
    return float(result["best_val_return"])


def main(argv=None) -> None:
    with sigterm_as_interrupt():
        try:
            _main(argv)
        except KeyboardInterrupt:
            print(f"{PROG}: interrupted", file=sys.stderr)
            raise SystemExit(130) from None


def _main(argv=None) -> None:
    p = Parser(prog=PROG, description=__doc__.split("\n")[0])
    p.add_argument("--algo", default="ppo")
    p.add_argument("--trials", type=int, default=20)
    p.add_argument("--timesteps", type=int, default=150_000)
    p.add_argument("--reports", type=int, default=6, help="validations per trial")
    p.add_argument("--val-episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--storage",
        default=None,
        help="optuna storage (e.g. sqlite:///runs/tune.db): run several tune.py processes "
        "on one study to search in parallel",
    )
    p.add_argument("--study-name", default=None, help="optuna study name (tune_<algo>)")
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    try:
        args.algo = canonical_algo(args.algo)
    except ValueError as e:
        raise fail(PROG, f"--algo: {e}") from None
    for name in ("trials", "timesteps", "reports", "val_episodes"):
        if getattr(args, name) < 1:
            raise fail(PROG, f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    if not 0 <= args.seed <= 10**8:
        raise fail(PROG, f"--seed must be in [0, 100000000], got {args.seed}")
    args.out = args.out or Path("runs") / f"tune_{args.algo}"
    try:
        if args.out.exists() and not args.out.is_dir():
            raise OutputPathError(f"--out {args.out}: is not a directory")
        check_output_path(args.out / "best.yml", "--out")
    except OutputPathError as e:
        raise fail(PROG, str(e)) from None
    args.out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []

    def record(number, hp, value, seconds, state):
        rows.append({"trial": number, "value": value, "seconds": seconds, "state": state, **hp})
        keys = sorted({k for r in rows for k in r}, key=lambda k: (k not in ("trial", "value"), k))
        name = "trials.csv" if args.storage is None else f"trials_{os.getpid()}.csv"
        buf = io.StringIO()
        w = csv.DictWriter(buf, keys)
        w.writeheader()
        w.writerows(rows)
        atomic_write(args.out / name, buf.getvalue(), name)
        print(f"trial {number}: {state} value {value:.4f} in {seconds:.0f} s  {hp}", flush=True)

    try:
        import optuna
    except ImportError:
        optuna = None
    best_hp, best_value = None, -math.inf
    if optuna is not None:

        def objective(trial):
            def suggest(name, kind, space):
                if kind == "cat":
                    return trial.suggest_categorical(name, space)
                return trial.suggest_float(name, *space, log=True)

            hp = sample(args.algo, suggest)
            t0 = time.perf_counter()

            def report(entry):
                trial.report(entry["mean_return"], entry["step"])
                if trial.should_prune():
                    raise optuna.TrialPruned()

            try:
                value = run_trial(args, trial.number, hp, report)
            except optuna.TrialPruned:
                record(trial.number, hp, math.nan, time.perf_counter() - t0, "pruned")
                raise
            record(trial.number, hp, value, time.perf_counter() - t0, "complete")
            return value

        study = optuna.create_study(
            study_name=args.study_name or f"tune_{args.algo}",
            storage=args.storage,
            load_if_exists=args.storage is not None,
            direction="maximize",
            # processes sharing a storage must not draw the same trials
            sampler=optuna.samplers.TPESampler(
                seed=args.seed if args.storage is None else None, n_startup_trials=5
            ),
            pruner=optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=1),
        )
        study.optimize(objective, n_trials=args.trials)
        best_value = study.best_value
        best_hp = sample(args.algo, lambda name, kind, space: study.best_params[name])
    else:
        rng = random.Random(args.seed)
        for number in range(args.trials):

            def suggest(name, kind, space):
                if kind == "cat":
                    return rng.choice(space)
                lo, hi = space
                return math.exp(rng.uniform(math.log(lo), math.log(hi)))

            hp = sample(args.algo, suggest)
            t0 = time.perf_counter()
            value = run_trial(args, number, hp)
            record(number, hp, value, time.perf_counter() - t0, "complete")
            if value > best_value:
                best_hp, best_value = hp, value
    import yaml

    text = f"# best validation mean return {best_value:.4f} after {args.timesteps} steps\n"
    text += yaml.safe_dump({ENV_ID: best_hp}, sort_keys=False)
    atomic_write(args.out / "best.yml", text, "best.yml")
    print(f"best value {best_value:.4f}: {best_hp}\nwritten to {args.out / 'best.yml'}")


if __name__ == "__main__":
    main()
