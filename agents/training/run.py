"""One training run and its final comparison (``train.py`` is a few lines over this).

Training runs on :class:`~deploy_env.envs.sb3.WingDeploySB3VecEnv` (the default task: LD,
rigid wings; the YAML's ``env_kwargs``, RL Zoo's key, apply to the training environments,
and of them ``observation`` (the observation set, which fixes the model's input) also to the
validation and the final comparison: :func:`eval_env_kwargs`; the wind, the reward weights and
the rest shape the training only, and the task scored stays the variant's) wrapped in
``VecMonitor`` and ``VecNormalize``.
Sub-environment i is seeded ``seed + i``; its episodes continue that random stream, so every
training episode draws from the ``training`` seed range (:mod:`agents.scenarios.seeds`).

Scenario sets, each from its own seed range, disjoint from training and from each other:

* validation (``--val-episodes``, default 200): the first scenarios of the default wind
  distribution on the ``validation-random-v2`` seeds (the shipped ``validation-random-v2``):
  model selection (``best/``) and the choice of the best constant gamma;
* held-out evaluation (``--eval-episodes``, default 200): the ``evaluation`` seeds.

The final comparison: the learned policy (final and ``best/``), the **best constant gamma**
(the best mean return of the 1-deg grid 0..120 on the validation scenarios; ties: the smaller
gamma), the oracle, and optional extra fixed gammas (``--extra-gammas``); for each learned row
the paired return difference against the best constant (bootstrap CI over scenarios) and
P(improvement).  A learned policy *wins* only where that interval lies above 0.
"""

from __future__ import annotations

import os
import platform
import shutil
import time
from pathlib import Path

import numpy as np

from agents import stats
from agents.evaluation import comparison_row, evaluate, summarize
from agents.policies.fixed_gamma import FixedGamma
from agents.policies.learned import (
    MODEL_FILE,
    OFF_POLICY,
    VECNORM_FILE,
    load_model,
    load_policy,
)
from agents.policies.search.oracle import best_constant, evaluate_oracle
from agents.scenarios.seeds import SEED_RANGES, check_training_seed
from agents.scenarios.sets import FAMILIES, family_set_name, sampled_scenarios
from agents.training.callbacks import Run, csv_rows_until, make_callback, make_logger
from agents.training.checkpoint import (
    check_vecnormalize,
    latest_checkpoint,
    load_state,
    restore_rng_states,
    save_model_files,
    write_json,
)
from agents.training.hyperparams import make_model, mirror_normalization, normalize_kwargs

VALIDATION_RANGE = family_set_name("random", True)  # the default variant's validation seeds
EVALUATION_RANGE = "evaluation"
RUN_FILES = ("results.json", "checkpoints", "best", "progress.csv", "tb", MODEL_FILE, VECNORM_FILE)
TRAINED_FILES = ("results.json", "best", MODEL_FILE)
"""What a run holds once it has trained something worth keeping, beside its checkpoints."""


def has_checkpoint(out: Path) -> bool:
    """Whether the run in ``out`` has a checkpoint (``checkpoints/latest.json`` points to it)."""
    return os.path.lexists(out / "checkpoints" / "latest.json")


def trained_kept(out: Path) -> list[str]:
    """The names of ``TRAINED_FILES`` that the run in ``out`` holds."""
    return [name for name in TRAINED_FILES if os.path.lexists(out / name)]


def restartable(out: Path) -> bool:
    """A run stopped before its first checkpoint with nothing trained kept (no checkpoint,
    none of ``TRAINED_FILES``): ``--resume`` starts it again."""
    return not has_checkpoint(out) and not trained_kept(out)


# ------------------------------------------------------------------------------ scenarios
def validation_scenarios(n: int, family: str = "random") -> list[dict]:
    """The first n scenarios of the variant's validation set (``validation-random-v2`` by
    default): model selection and the best constant's choice."""
    return sampled_scenarios(FAMILIES[family].distribution(), family_set_name(family, True), n)


def evaluation_scenarios(n: int, family: str = "random") -> list[dict]:
    """The first n held-out scenarios: the variant's winds on the ``evaluation`` seeds."""
    return sampled_scenarios(FAMILIES[family].distribution(), EVALUATION_RANGE, n)


def train_env_kwargs(hp: dict, family: str = "random") -> dict:
    """The training environments' kwargs: the variant's parameter changes
    (``FAMILIES[family].env_kwargs``, e.g. ``{"variant": "WingDeployNote"}``), then the YAML's
    ``env_kwargs``; a variant other than the default also trains on its own winds unless the
    YAML sets ``wind``."""
    import dataclasses

    kw = {**FAMILIES[family].env_kwargs, **(hp.get("env_kwargs") or {})}
    if family != "random" and "wind" not in kw:
        kw["wind"] = dataclasses.asdict(FAMILIES[family].distribution())
    return kw


EVALUATED_KEYS = ("observation",)  # env_kwargs that define the policy's input, not the training


def eval_env_kwargs(hp: dict, family: str = "random") -> dict:
    """The kwargs of the task a run is validated and compared on: the variant's parameter
    changes (``FAMILIES[family].env_kwargs``: none but for the note's variant) and, of the
    YAML's ``env_kwargs``, only those in ``EVALUATED_KEYS`` (a model trained on the
    ``avionics`` set is scored on it); the winds come from the scenarios, the reward and the
    rest are the task's own."""
    kw = hp.get("env_kwargs") or {}
    return {**FAMILIES[family].env_kwargs, **{k: kw[k] for k in EVALUATED_KEYS if k in kw}}


def seed_record(args) -> dict:
    def span(name, n):
        lo = SEED_RANGES[name][0]
        return [lo, lo + n - 1]

    return {
        "training_envs": [args.seed, args.seed + args.n_envs - 1],
        "validation_scenarios": span(family_set_name(args.variant, True), args.val_episodes),
        "evaluation_scenarios": span(EVALUATION_RANGE, args.eval_episodes),
        "ranges": {k: list(v) for k, v in SEED_RANGES.items()},
    }


# ------------------------------------------------------------------------------ environments
def make_train_env(
    n_envs: int, hp: dict, env_kwargs: dict, vecnorm_path: Path | None = None, source=None
):
    """The training environments: (the SB3 VecEnv, it wrapped in VecMonitor and VecNormalize).
    ``source``: where each training episode's scenario comes from (:mod:`agents.training.sources`;
    None: the environment's wind distribution)."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from deploy_env.envs.sb3 import WingDeploySB3VecEnv

    base = WingDeploySB3VecEnv(num_envs=n_envs, source=source, **env_kwargs)
    venv = VecMonitor(base)
    nk = normalize_kwargs(hp)
    if vecnorm_path is not None:  # its class (VecNormalize or MirrorVecNormalize) is saved
        venv = VecNormalize.load(str(vecnorm_path), venv)
        venv.training = True
    elif nk is not None:
        from agents.policies.mirror import MirrorVecNormalize

        cls = MirrorVecNormalize if mirror_normalization(hp) else VecNormalize
        venv = cls(venv, **nk)
    return base, venv


def versions() -> dict:
    import gymnasium
    import numba
    import sb3_contrib
    import stable_baselines3
    import torch

    import deploy_env

    return {
        "git": _git_state(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpus": os.cpu_count(),
        "deploy_env": deploy_env.__version__,
        "numpy": np.__version__,
        "numba": numba.__version__,
        "torch": torch.__version__,
        "gymnasium": gymnasium.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "sb3_contrib": sb3_contrib.__version__,
    }


def _git_state() -> dict | None:
    """Commit of the working tree and whether deploy_env/ or agents/ differ from it."""
    import subprocess

    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "deploy_env", "agents", "train.py"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.split("\n")
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": commit or None, "modified": [d[3:] for d in dirty if d.strip()]}


# ------------------------------------------------------------------------------ training
def load_resume(out: Path, hp: dict, timesteps: int):
    """The latest checkpoint of ``out``, every file of it checked before anything is written:
    (dir, state).  A ValueError naming the file if one is corrupt, if the run normalizes its
    observations and the checkpoint has no vecnormalize.pkl, if progress.csv is not one, or if
    ``timesteps`` is below the steps the checkpoint has done."""
    d = latest_checkpoint(out)
    state = load_state(d)
    if (d / VECNORM_FILE).exists():
        check_vecnormalize(d / VECNORM_FILE)
    elif normalize_kwargs(hp) is not None:
        raise ValueError(
            f"--resume: {d / VECNORM_FILE} is missing: the run normalizes its observations, and "
            "fresh statistics would not be the model's"
        )
    if timesteps < int(state["num_timesteps"]):
        raise ValueError(
            f"--resume: --timesteps {timesteps} is below the {state['num_timesteps']} steps the "
            f"run has done ({d / 'state.pkl'}); give at least {state['num_timesteps']}"
        )
    csv_rows_until(out / "progress.csv")
    return d, state


def clear_run(out: Path, keep: tuple[str, ...] = ()) -> None:
    """--overwrite: remove the old run's results and model files (results first, the old
    config last), so that no old result is left beside the new config; ``keep``: names kept
    (a restarted run's config.json)."""
    for name in (*RUN_FILES, "config.json"):
        if name in keep:
            continue
        p = out / name
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        elif p.exists() or p.is_symlink():
            p.unlink()


def train(args, hp, config: dict, on_validate=None, source=None) -> dict:
    """Train (or resume) into ``args.out``; ``config`` is written once every input is
    checked (a failed --resume changes no file).  ``source``: the training environment's
    scenario source (:func:`make_train_env`)."""
    import torch

    torch.set_num_threads(args.threads)
    env_kwargs = eval_env_kwargs(hp, args.variant)  # the task evaluated (scenarios: the winds)
    train_kwargs = train_env_kwargs(hp, args.variant)
    for s in (args.seed, args.seed + args.n_envs - 1):
        check_training_seed(s)
    out: Path = args.out
    # --resume of a run stopped before its first checkpoint (its config.json only): nothing
    # trained to continue, so it starts from the beginning
    restart = args.resume and restartable(out)
    target = getattr(args, "requested_timesteps", args.timesteps)  # before the rounding
    resume = load_resume(out, hp, target) if args.resume and not restart else None
    if resume is not None:
        resume_dir, state = resume
        vn_path = resume_dir / VECNORM_FILE
        base_env, venv = make_train_env(
            args.n_envs, hp, train_kwargs, vn_path if vn_path.is_file() else None, source
        )
        model = load_model(resume_dir / MODEL_FILE, args.algo, env=venv)
        if args.algo in OFF_POLICY and (resume_dir / "replay_buffer.pkl").is_file():
            model.load_replay_buffer(resume_dir / "replay_buffer.pkl")
    if args.overwrite and out.exists():
        clear_run(out)
    if restart:
        print(f"{out}: no checkpoint yet: the run starts from the beginning (its config.json kept)")
        clear_run(out, keep=("config.json",))  # what the stopped attempt wrote before it
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "config.json", config)

    t_start = time.perf_counter()
    if resume is not None:
        restore_rng_states(base_env, state["rng"])
        resume_step = int(state["num_timesteps"])
        print(f"resuming {out} from {resume_dir.name} (num_timesteps {model.num_timesteps})")
    else:
        state = None
        base_env, venv = make_train_env(args.n_envs, hp, train_kwargs, source=source)
        model = make_model(args.algo, venv, hp, seed=args.seed)
        resume_step = None
    val = validation_scenarios(args.val_episodes, args.variant)
    run = Run(args, hp, base_env, venv, env_kwargs, val, state, on_validate)
    model.set_logger(
        make_logger(out, max(1, args.timesteps // 20), resume_step, args.quiet or False)
    )
    remaining = args.timesteps - int(model.num_timesteps)
    log_interval = 1 if args.algo not in OFF_POLICY else 10
    if remaining > 0:
        model.learn(
            total_timesteps=remaining,
            callback=make_callback(run),
            log_interval=log_interval,
            reset_num_timesteps=False,
        )
    else:
        print(f"{out}: already at {model.num_timesteps} >= --timesteps {args.timesteps} steps")
    if args.eval_freq > 0 and run.last_eval != model.num_timesteps:
        run.validate(model)
        model.logger.record("time/total_timesteps", model.num_timesteps)
        model.logger.dump(model.num_timesteps)
    if run.last_ckpt != model.num_timesteps:
        run.checkpoint(model)
    save_model_files(model, venv, out)
    return {
        "model": model,
        "num_timesteps": int(model.num_timesteps),
        "train_seconds": time.perf_counter() - t_start,
        "train_cpu_seconds": run.train_cpu_seconds(),
        "resumed_cpu_seconds": run.cpu_before,
        "best_step": run.best_step,
        "best_val_return": run.best_return,
        "validation_history": run.history,
    }


# ------------------------------------------------------------------------------ comparison
def summary_row(name: str, records: list[dict], seconds: float, kind: str) -> dict:
    s = summarize(records)
    lo, hi = stats.wilson_interval(s["successes"], s["episodes"])
    return {"policy": name, "kind": kind, **s, "success_ci95": [lo, hi], "eval_seconds": seconds}


def final_comparison(args, env_kwargs: dict) -> tuple[list[dict], dict]:
    """The rows of the final table and the best constant's choice (on the validation set)."""
    scenarios = evaluation_scenarios(args.eval_episodes, args.variant)
    rows, recs_by = [], {}
    t0 = time.perf_counter()
    choice = best_constant(validation_scenarios(args.val_episodes, args.variant), env_kwargs)
    choice_seconds = time.perf_counter() - t0
    learned = [(args.algo, args.out)]
    if (args.out / "best" / MODEL_FILE).is_file():  # and the best on the validation set
        learned = [(f"{args.algo} (final)", args.out), (f"{args.algo} (best)", args.out / "best")]
    for name, d in learned:
        t0 = time.perf_counter()
        recs = evaluate(load_policy(d, args.algo, env_kwargs), scenarios, env_kwargs)
        rows.append(summary_row(name, recs, time.perf_counter() - t0, "learned"))
        recs_by[name] = recs
    g = choice["gamma_deg"]
    t0 = time.perf_counter()
    ref = evaluate(FixedGamma(g), scenarios, env_kwargs)
    rows.append(summary_row(f"best constant {g:g}", ref, time.perf_counter() - t0, "reference"))
    rows[-1]["validation_seconds"] = choice_seconds
    for gamma in args.extra_gammas or ():
        t0 = time.perf_counter()
        recs = evaluate(FixedGamma(gamma), scenarios, env_kwargs)
        rows.append(summary_row(f"fixed:{gamma:g}", recs, time.perf_counter() - t0, "fixed"))
    t0 = time.perf_counter()
    recs = evaluate_oracle(scenarios, env_kwargs, step_deg=args.oracle_step)
    rows.append(
        summary_row(f"oracle:{args.oracle_step:g}deg", recs, time.perf_counter() - t0, "oracle")
    )
    rows[-1]["mean_gamma_deg"] = float(np.mean([r["gamma"] for r in recs]))
    for row in rows:
        if row["kind"] != "learned":
            continue
        c = comparison_row(row["policy"], recs_by[row["policy"]], ref)
        row["paired"] = {
            "over": f"best constant {g:g}",
            "return_difference": c["delta_return"],
            "ci95": c["delta_ci"],
            "probability_of_improvement": c["p_improvement"],
            "verdict": c["verdict"],
            "success_difference": c["delta_success"],
            "success_ci95": c["delta_success_ci"],
        }
    return rows, {k: v for k, v in choice.items() if k not in ("grid", "returns")}


def format_table(rows: list[dict]) -> str:
    head = (
        f"{'policy':<18} {'success [95% CI]':>24} {'return':>8} {'t_done s':>9} "
        f"{'|I_lock|':>9} {'J_trans':>8} {'roll deg':>9}  "
        f"{'Δ return vs best constant [95% CI]':>36} {'P(impr.)':>8}  verdict"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        lo, hi = r["success_ci95"]
        succ = f"{r['success_rate']:.3f} [{lo:.3f}, {hi:.3f}]"
        pa = r.get("paired")
        if pa:
            d = f"{pa['return_difference']:+.4f} [{pa['ci95'][0]:+.4f}, {pa['ci95'][1]:+.4f}]"
            poi, verdict = f"{pa['probability_of_improvement']:.2f}", pa["verdict"]
        else:
            d, poi, verdict = "-", "-", "reference" if r["kind"] == "reference" else "-"
        lines.append(
            f"{r['policy']:<18} {succ:>24} {r['return']:>8.4f} {r['completion_time']:>9.4f} "
            f"{r['lock_impulse']:>9.4f} {r['transmission_impulse']:>8.4f} "
            f"{r['peak_roll_deg']:>9.3f}  {d:>36} {poi:>8}  {verdict}"
        )
    return "\n".join(lines)
