"""``train.py``'s command line: flags, their checks, ``--resume`` / ``--overwrite``, and main.

    python train.py [--algo ppo] [--variant random|strong|gusty|note] [--timesteps N] [--seed S]
                    [--n-envs N] [--eval-episodes N] [--val-episodes N] [--out DIR]
                    [--resume | --overwrite]
                    [--hyperparams KEY:VALUE ...] [--extra-gammas 0,30,45,60,70,90,120]

With no arguments: PPO with ``agents/hyperparams/ppo.yml`` (its ``n_timesteps`` and
``n_envs``), seed 0, into ``runs/ppo``; then the final comparison on 200 held-out scenarios
against the best constant gamma chosen on the 200 validation scenarios
(:mod:`agents.training.run`).  ``--variant`` trains on another registered variant's winds
(unless the YAML's ``env_kwargs`` set ``wind``; the same hyperparameters) and validates and
evaluates on its winds: ``validation-<variant>-v2``'s seeds, and the ``evaluation`` seeds;
``--variant note`` also trains, validates and evaluates on that variant's aircraft (its
parameter changes are environment arguments of all three: ``Family.env_kwargs``).
The YAML's ``env_kwargs`` shape the training environments; their ``observation`` (the set the
model reads) is also the validation's and the final comparison's, nothing else of them is.

Outputs in ``--out``: ``model.zip`` + ``vecnormalize.pkl`` (final), ``best/`` (best
validation mean return), ``checkpoints/`` (periodic, atomic), ``progress.csv``, ``config.json``
(arguments, hyperparameters, versions, seed ranges) and ``results.json`` (the final table).
``--timesteps`` is rounded up to whole rollouts (SB3 trains them; the rounding is printed and
config.json records the steps trained).
``--resume`` continues from the latest checkpoint to the same total timestep target (or a new
``--timesteps``): model, optimizer, normalization statistics, replay buffer, random streams,
best validation score and ``progress.csv`` up to the checkpoint.

Errors: a bad flag, hyperparameter, configuration or checkpoint file is one line on stderr
(``train.py: error: ...``) and exit status 2, before any file is changed; SIGINT and SIGTERM
keep the last checkpoint (exit status 130 / 143; a run stopped before its first checkpoint keeps
only its config.json, and ``--resume`` starts it from the beginning); ``--help`` writes nothing.  No output is
written through a symbolic link, into another run's directory (without ``--resume`` or
``--overwrite``) or over the ``--conf-file``; a refused ``--resume`` (a corrupt file of the run,
a ``--timesteps`` below its steps, a checkpoint without the ``vecnormalize.pkl`` its
normalization needs) leaves the run directory as it was.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from agents.cliutil import check_env_kwargs, check_new_run_dir
from agents.policies.fixed_gamma import check_gamma
from agents.policies.learned import ALGOS, ALIASES, OFF_POLICY, canonical_algo
from agents.scenarios.seeds import MAX_TRAIN_ENVS, MAX_TRAIN_SEED, SEED_RANGES
from agents.scenarios.sets import FAMILIES
from agents.training.checkpoint import json_text
from agents.training.hyperparams import (
    check_algorithm_constraints,
    check_hyperparams,
    check_mirror_invariance,
    load_hyperparams,
    rollout_size,
)
from agents.training.run import (
    eval_env_kwargs,
    final_comparison,
    format_table,
    has_checkpoint,
    seed_record,
    train,
    train_env_kwargs,
    trained_kept,
    versions,
)
from deploy_env import checks
from deploy_env.cli import (
    CLIError,
    Parser,
    interrupt_status,
    interrupted,
    named_int_in,
    sigterm_as_interrupt,
)
from deploy_env.envs.sources import check_source
from deploy_env.files import OutputPathError, atomic_write, check_output_dir, check_outputs

DEFAULT_EVAL_EPISODES = 200
DEFAULT_VAL_EPISODES = 200
LIMITS = {
    "timesteps": (1, 10**9),
    "n_envs": (1, MAX_TRAIN_ENVS),
    "seed": (0, MAX_TRAIN_SEED),
    "eval_episodes": (1, 100_000),
    "val_episodes": (1, 10_000),
    "eval_freq": (0, 10**9),
    "checkpoint_freq": (0, 10**9),
    "threads": (1, 256),
}


# ------------------------------------------------------------------------------ arguments
def _algo(text: str) -> str:
    try:
        return canonical_algo(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--algo must be one of {list(ALGOS)} (aliases {sorted(ALIASES)}), got {text!r}"
        ) from None


def _positive_deg(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and 0.0 < v <= 120.0):
        raise argparse.ArgumentTypeError(f"--oracle-step must be in (0, 120] deg, got {text!r}")
    return v


def _hp_item(text: str) -> tuple[str, object]:
    import yaml

    key, sep, value = text.partition(":")
    if not sep or not key.isidentifier():
        raise argparse.ArgumentTypeError(
            f"--hyperparams items must be KEY:VALUE (e.g. n_steps:64), got {text!r}"
        )
    try:
        parsed = yaml.safe_load(value)
    except yaml.YAMLError:
        raise argparse.ArgumentTypeError(
            f"--hyperparams {key}: value {value!r} is not valid YAML"
        ) from None
    if value.strip() == "" or parsed is None and key not in ("clip_range_vf", "max_grad_norm"):
        raise argparse.ArgumentTypeError(f"--hyperparams {key}: no value given ({text!r})")
    return key, parsed


def _out_dir(text: str) -> Path:
    try:
        return check_output_dir(text, "--out")
    except OutputPathError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _gamma_list(text: str) -> list[float]:
    out, given = [], []
    for g in text.split(","):
        try:
            value = check_gamma(float(g))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"--extra-gammas: each gamma must be a number in [0, 180] deg, got {g!r}"
            ) from None
        if value in out:  # equal numbers: 70 and 70.0 are one row
            raise argparse.ArgumentTypeError(
                f"--extra-gammas: gamma {value:g} is given twice ({given[out.index(value)]!r} "
                f"and {g!r} in {text!r}); give each gamma once"
            )
        out.append(value)
        given.append(g)
    return out


def build_parser() -> argparse.ArgumentParser:
    lim = LIMITS
    p = Parser(
        prog="train.py",
        description="Train an SB3 agent on deploy_env/WingDeploy-v2 (or --variant) and compare it with the "
        "best constant gamma (chosen on the validation scenarios) and the oracle on held-out "
        "scenarios.",
    )
    p.add_argument("--algo", type=_algo, default=None, help=f"one of {list(ALGOS)} (ppo)")
    p.add_argument(
        "--variant",
        choices=sorted(FAMILIES),
        default=None,
        help="the task variant trained, validated and evaluated on: random = WingDeploy-v2 "
        "(default), strong = WingDeployStrong-v2, gusty = WingDeployGusty-v2, note = "
        "WingDeployNote-v2 (the note's free-stream strip model)",
    )
    p.add_argument(
        "--timesteps",
        type=named_int_in("--timesteps", *lim["timesteps"]),
        default=None,
        help="total environment steps (default: n_timesteps of the YAML), rounded up to whole "
        "rollouts as SB3 trains them (n_steps x n_envs; DQN / QR-DQN: train_freq x n_envs): the "
        "figure trained is printed and recorded in config.json",
    )
    p.add_argument(
        "--seed", type=named_int_in("--seed", *lim["seed"]), default=None, help="training seed (0)"
    )
    p.add_argument(
        "--n-envs",
        type=named_int_in("--n-envs", *lim["n_envs"]),
        default=None,
        help="parallel environments (default: n_envs of the YAML)",
    )
    p.add_argument(
        "--eval-episodes",
        type=named_int_in("--eval-episodes", *lim["eval_episodes"]),
        default=None,
        help=f"held-out scenarios of the final comparison ({DEFAULT_EVAL_EPISODES})",
    )
    p.add_argument(
        "--val-episodes",
        type=named_int_in("--val-episodes", *lim["val_episodes"]),
        default=None,
        help=f"validation scenarios for model selection ({DEFAULT_VAL_EPISODES})",
    )
    p.add_argument(
        "--eval-freq",
        type=named_int_in("--eval-freq", *lim["eval_freq"]),
        default=None,
        help="timesteps between validation evaluations (default timesteps/20; 0: off)",
    )
    p.add_argument(
        "--checkpoint-freq",
        type=named_int_in("--checkpoint-freq", *lim["checkpoint_freq"]),
        default=None,
        help="timesteps between checkpoints (default timesteps/10; 0: only the final one)",
    )
    p.add_argument("--out", type=_out_dir, default=None, help="run directory (runs/<algo>)")
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    p.add_argument(
        "--overwrite", action="store_true", help="start afresh in an --out that holds a run"
    )
    p.add_argument(
        "--hyperparams",
        type=_hp_item,
        nargs="+",
        default=None,
        metavar="KEY:VALUE",
        help="override YAML hyperparameters (RL Zoo syntax), e.g. n_steps:64 batch_size:128",
    )
    p.add_argument(
        "--conf-file", type=Path, default=None, help="hyperparameter YAML (agents/hyperparams)"
    )
    p.add_argument(
        "--oracle-step",
        type=_positive_deg,
        default=None,
        help="gamma grid of the oracle in the final comparison, deg (1)",
    )
    p.add_argument(
        "--extra-gammas",
        type=_gamma_list,
        default=None,
        metavar="G1,G2,...",
        help="extra fixed-gamma rows in the final comparison, e.g. 0,30,45,60,70,90,120",
    )
    p.add_argument(
        "--threads",
        type=named_int_in("--threads", *lim["threads"]),
        default=None,
        help="torch threads (1: the env and the network share 2 cores best)",
    )
    p.add_argument("--no-final-eval", action="store_true", help="skip the final comparison (tests)")
    p.add_argument("--no-progress-bar", action="store_true", help="no progress bar")
    p.add_argument("--quiet", action="store_true", help="no stdout logger table")
    return p


DEFAULTS = {
    "algo": "ppo",
    "seed": 0,
    "eval_episodes": DEFAULT_EVAL_EPISODES,
    "val_episodes": DEFAULT_VAL_EPISODES,
    "oracle_step": 1.0,
    "threads": 1,
    "variant": "random",
}
RUN_DEFINING = ("algo", "variant", "seed", "n_envs", "conf_file", "hyperparams")
# what --resume takes from the run's config.json unless given again (not the output flags)
RESTORED = RUN_DEFINING + (
    "timesteps",
    "eval_episodes",
    "val_episodes",
    "eval_freq",
    "checkpoint_freq",
    "oracle_step",
    "extra_gammas",
    "threads",
)
SAVED_ARGS = ("algo", "seed", "n_envs", "timesteps")  # a config.json without them is corrupt
SAVED_HP = ("n_envs", "n_timesteps", "policy")
RUN_OUTPUT_FILES = (
    "config.json",
    "results.json",
    "model.zip",
    "vecnormalize.pkl",
    "progress.csv",
    "best/model.zip",
    "best/vecnormalize.pkl",
    "checkpoints/latest.json",
)
RUN_OUTPUT_DIRS = ("best", "checkpoints", "tb")


def check_saved_args(saved: dict) -> None:
    """The ``args`` of a run's config.json that ``--resume`` takes, each checked as its flag
    is (a ValueError naming ``args.<key>``): nothing of a corrupt config reaches the run."""
    for key in ("seed", "n_envs", "timesteps"):
        checks.integer(f"args.{key}", saved[key], *LIMITS[key])
    for key in ("eval_episodes", "val_episodes", "eval_freq", "checkpoint_freq", "threads"):
        if saved.get(key) is not None:
            checks.integer(f"args.{key}", saved[key], *LIMITS[key])
    if saved.get("variant") is not None:
        checks.choice("args.variant", saved["variant"], sorted(FAMILIES))
    if saved.get("oracle_step") is not None:
        checks.number("args.oracle_step", saved["oracle_step"], 0.0, 120.0, lo_open=True)
    gammas = saved.get("extra_gammas")
    if gammas is not None:
        if not isinstance(gammas, list):
            raise ValueError(f"args.extra_gammas must be a list of gammas or null, got {gammas!r}")
        for i, g in enumerate(gammas):
            checks.number(f"args.extra_gammas[{i}]", g, 0.0, 180.0, unit="deg")
    if saved.get("conf_file") is not None and not isinstance(saved["conf_file"], str):
        raise ValueError(f"args.conf_file must be a path or null, got {saved['conf_file']!r}")
    items = saved.get("hyperparams")
    ok = items is None or (
        isinstance(items, list)
        and all(isinstance(x, list) and len(x) == 2 and isinstance(x[0], str) for x in items)
    )
    if not ok:
        raise ValueError(f"args.hyperparams must be a list of [key, value] pairs, got {items!r}")


def check_run_paths(args) -> None:
    """The run directory's outputs by the one rule (:func:`deploy_env.files.check_outputs`):
    no file or directory of it a symbolic link (its target would be written), none the
    ``--conf-file``; a new run (neither --resume nor --overwrite) only where no run is."""
    out = Path(args.out)
    files = [(f"--out {name}", out / name) for name in RUN_OUTPUT_FILES]
    dirs = [(f"--out {name}", out / name) for name in RUN_OUTPUT_DIRS]
    check_outputs(files, [("--conf-file", args.conf_file)], dirs=[("--out", out), *dirs])
    if not args.resume and not args.overwrite:
        hint = "pass --resume to continue it, --overwrite to start afresh, or another --out"
        check_new_run_dir(out, "--out", hint)


def resolve_args(argv=None) -> tuple[argparse.Namespace, dict, set]:
    """Parsed args with defaults filled in, the hyperparameters, and the explicit flags.

    The steps, in this order (the first refusal is the one reported, as ``train.py: error:``
    and exit status 2, before any file is changed): parse; with ``--resume``, read the run's
    config.json (:func:`_saved_run`) and keep its settings (:func:`_keep_run_settings`); the
    defaults (:data:`DEFAULTS`); the hyperparameters (:func:`_hyperparameters`: the run's own
    on ``--resume``, else the YAML and ``--hyperparams``, checked); the run's size from them
    (:func:`_run_size`); the output directory (:func:`_output_dir`); the validation and
    checkpoint intervals (:func:`_intervals`)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    explicit = {k for k, v in vars(args).items() if v is not None and v is not False}
    if args.resume and args.overwrite:
        parser.error("--resume and --overwrite exclude each other")
    saved_hp = None
    if args.resume:
        out, cfg_path, saved, saved_hp = _saved_run(parser, args)
        _keep_run_settings(parser, args, explicit, saved, cfg_path)
        args.out = out
        if args.conf_file is not None:
            args.conf_file = Path(args.conf_file)
        if args.hyperparams is not None:
            args.hyperparams = [tuple(x) for x in args.hyperparams]
    for key, value in DEFAULTS.items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    hp = saved_hp if saved_hp is not None else _hyperparameters(parser, args)
    _run_size(parser, args, hp)
    _output_dir(parser, args)
    _whole_rollouts(parser, args, hp)
    _intervals(args)
    return args, hp, explicit


def _saved_run(parser, args) -> tuple[Path, Path, dict, dict]:
    """--resume: the run directory, its config.json, and the saved ``args`` and
    ``hyperparameters``, every one checked as its flag is (a refusal names the file)."""
    out = args.out if args.out is not None else Path("runs") / (args.algo or "ppo")
    cfg_path = out / "config.json"
    if not cfg_path.is_file():
        parser.error(f"--resume: no run to resume in --out {out} ({cfg_path} not found)")
    try:
        saved_config = json.loads(cfg_path.read_text())
        saved = dict(saved_config["args"])
        saved_hp = dict(saved_config["hyperparameters"])
    except (ValueError, KeyError, TypeError):
        parser.error(f"--resume: {cfg_path} is corrupt (no 'args' / 'hyperparameters')")
    if not isinstance(saved_config.get("resumed", []), list):
        parser.error(f"--resume: {cfg_path} is corrupt: 'resumed' must be a list of dates")
    missing = [f"args.{k}" for k in SAVED_ARGS if k not in saved]
    missing += [f"hyperparameters.{k}" for k in SAVED_HP if k not in saved_hp]
    if missing:
        parser.error(f"--resume: {cfg_path} is corrupt: it lacks {', '.join(missing)}")
    try:
        saved["algo"] = canonical_algo(saved["algo"])
        check_saved_args(saved)
        check_hyperparams(saved["algo"], saved_hp, f"{cfg_path} hyperparameters")
        check_algorithm_constraints(saved["algo"], saved_hp, f"{cfg_path} hyperparameters")
    except ValueError as e:
        parser.error(f"--resume: {cfg_path} is corrupt: {e}")
    return out, cfg_path, saved, saved_hp


def _keep_run_settings(parser, args, explicit: set, saved: dict, cfg_path: Path) -> None:
    """--resume: a run-defining flag given again must be the run's; the flags not given take
    the run's values (:data:`RESTORED`)."""
    for key in RUN_DEFINING:
        if key not in explicit:
            continue
        mine = getattr(args, key)
        mine = [list(x) for x in mine] if key == "hyperparams" else mine
        mine = str(mine) if key == "conf_file" else mine
        theirs = saved.get(key, DEFAULTS.get(key))  # a key a run predates: its default
        if mine != theirs:
            parser.error(
                f"--resume: --{key.replace('_', '-')} {mine!r} differs from the run's "
                f"{theirs!r} in {cfg_path}; a resumed run keeps its settings"
            )
    for key in RESTORED:
        if key not in explicit and key in saved:
            setattr(args, key, saved[key])


def _hyperparameters(parser, args) -> dict:
    """A new run's hyperparameters: the YAML (``--conf-file`` or the algorithm's), then
    ``--hyperparams``, checked (values, mirror invariance, ``env_kwargs``)."""
    try:
        hp = load_hyperparams(args.algo, args.conf_file)
    except (FileNotFoundError, ValueError) as e:
        parser.error(f"--conf-file: {e}" if args.conf_file else str(e))
    for key, value in args.hyperparams or ():
        hp[key] = value
    try:
        where = "--hyperparams / " + (str(args.conf_file) if args.conf_file else f"{args.algo}.yml")
        check_hyperparams(args.algo, hp, where)
        check_mirror_invariance(hp, where)
        if hp.get("env_kwargs") is not None:
            check_env_kwargs(hp["env_kwargs"], f"{where} env_kwargs")
    except (ValueError, CLIError) as e:
        parser.error(str(e))
    return hp


def _run_size(parser, args, hp: dict) -> None:
    """``--timesteps`` and ``--n-envs`` (the YAML's unless given), within :data:`LIMITS`,
    written into ``hp``; the algorithm's constraints on them."""
    if args.timesteps is None:
        args.timesteps = hp["n_timesteps"]
    if args.n_envs is None:
        args.n_envs = hp["n_envs"]
    for key in ("timesteps", "n_envs"):
        lo, hi = LIMITS[key]
        if not lo <= int(getattr(args, key)) <= hi:
            parser.error(f"--{key.replace('_', '-')} must be in [{lo}, {hi}] (from the YAML)")
    hp["n_envs"] = args.n_envs
    hp["n_timesteps"] = args.timesteps
    try:
        check_algorithm_constraints(args.algo, hp, "--hyperparams / --n-envs")
    except ValueError as e:
        parser.error(str(e))


def _whole_rollouts(parser, args, hp: dict) -> None:
    """``--timesteps`` rounded up to whole rollouts (:func:`rollout_size`: SB3's ``learn``
    stops only at a rollout's end), so that config.json records what is trained; the rounding
    is printed."""
    args.requested_timesteps = args.timesteps  # --resume refuses one below the steps done
    size = rollout_size(args.algo, hp)
    if size is None or args.timesteps % size == 0:
        return
    trained = -(-args.timesteps // size) * size
    hi = LIMITS["timesteps"][1]
    if trained > hi:
        parser.error(
            f"--timesteps {args.timesteps} rounds up to {trained} (whole rollouts of {size} "
            f"steps), above the limit {hi}; give at most {hi // size * size}"
        )
    unit = "train_freq" if args.algo in OFF_POLICY else "n_steps"
    print(
        f"train.py: --timesteps {args.timesteps} rounded up to {trained}: SB3 trains whole "
        f"rollouts of {size} steps ({unit} {size // args.n_envs} x n_envs {args.n_envs})"
    )
    args.timesteps = hp["n_timesteps"] = trained


def _output_dir(parser, args) -> None:
    """``--out`` (default ``runs/<algo>``), its files checked (:func:`check_run_paths`)."""
    if args.out is None:
        args.out = Path("runs") / args.algo
    try:
        args.out = Path(args.out)
        check_run_paths(args)
    except OutputPathError as e:
        parser.error(str(e))


def _intervals(args) -> None:
    """The validation and checkpoint intervals: timesteps / 20 and / 10 unless given."""
    if args.eval_freq is None:
        args.eval_freq = max(1, args.timesteps // 20)
    if args.checkpoint_freq is None:
        args.checkpoint_freq = max(1, args.timesteps // 10)


def args_record(args: argparse.Namespace) -> dict:
    d = dict(vars(args))
    d.pop("requested_timesteps", None)  # config.json records the steps trained (timesteps)
    d["extra_gammas"] = list(args.extra_gammas) if args.extra_gammas else None
    d["out"] = str(args.out)
    d["conf_file"] = str(args.conf_file) if args.conf_file is not None else None
    d["hyperparams"] = [list(x) for x in args.hyperparams] if args.hyperparams else None
    return d


def make_config(args, hp, source=None) -> dict:
    """The run's config.json: its environment, arguments, hyperparameters, seeds, versions and
    training-scenario source (:meth:`~deploy_env.envs.sources.ScenarioSource.describe`)."""
    config = {
        "env_id": FAMILIES[args.variant].spec.id,
        "env_kwargs": eval_env_kwargs(hp, args.variant),
        "train_env_kwargs": train_env_kwargs(hp, args.variant),
        "args": args_record(args),
        "hyperparameters": hp,
        "seeds": seed_record(args),
        "versions": versions(),
        "training_source": source_record(source),
    }
    cfg_path = args.out / "config.json"
    if args.resume:
        old = json.loads(cfg_path.read_text())
        check_resumed_source(old, config["training_source"], cfg_path)
        config["started"] = old.get("started")
        config["resumed"] = list(old.get("resumed", [])) + [time.strftime("%Y-%m-%dT%H:%M:%S")]
    else:
        config["started"] = time.strftime("%Y-%m-%dT%H:%M:%S")
    return config


def source_record(source) -> dict:
    """The training-scenario source as config.json records it (plain JSON data)."""
    return json.loads(json.dumps(check_source(source).describe()))


def check_resumed_source(old: dict, mine: dict, cfg_path) -> None:
    """--resume: the run continues from the source it was trained with (a run recorded
    without one was trained on the variant's distribution, train.py's only source).  A
    source's state (a replay buffer) is not saved: a resumed replay starts it empty."""
    theirs = old.get("training_source", source_record(None))
    if theirs != mine:
        raise ValueError(
            f"--resume: the run was trained with the training-scenario source {theirs} "
            f"({cfg_path}), not {mine}; resume it with the same source "
            "(agents.training.main(argv, source=...))"
        )


def report(result: dict, args) -> None:
    rows = result["table"]
    lo = SEED_RANGES["evaluation"][0]
    print(
        f"\nheld-out evaluation on {FAMILIES[args.variant].spec.id}: {args.eval_episodes} scenarios "
        f"(seeds {lo} + k); best constant gamma {result['best_constant']['gamma_deg']:g} deg "
        f"chosen on {args.val_episodes} validation scenarios (1-deg grid 0..120, ties: the "
        "smaller gamma)"
    )
    print(format_table(rows))
    for r in rows:
        pa = r.get("paired")
        if pa:
            lo_, hi_ = pa["ci95"]
            print(
                f"{r['policy']} vs {pa['over']}: return {pa['return_difference']:+.4f} "
                f"[{lo_:+.4f}, {hi_:+.4f}] (paired, 95 %), P(improvement) "
                f"{pa['probability_of_improvement']:.2f}: {pa['verdict']}; success "
                f"{pa['success_difference']:+.3f} [{pa['success_ci95'][0]:+.3f}, "
                f"{pa['success_ci95'][1]:+.3f}] (paired)"
            )


def interrupted_state(args) -> str:
    """What an interrupted training leaves in ``--out``, and the command that continues it,
    from the files there (a checkpoint counts once ``checkpoints/latest.json`` points to it)."""
    out = args.out
    if has_checkpoint(out):
        return (
            f"the last checkpoint in {out / 'checkpoints'} is kept: continue with  "
            f"python train.py --out {out} --resume"
        )
    kept = trained_kept(out)
    if kept:  # a validation before the first checkpoint saved best/
        return (
            f"stopped before the first checkpoint; {', '.join(str(out / n) for n in kept)} "
            f"kept: start afresh with  python train.py --out {out} --overwrite"
        )
    if (out / "config.json").is_file():
        return (
            f"stopped before the first checkpoint: nothing trained is kept, {out / 'config.json'} "
            f"records the run: start it from the beginning with  python train.py --out {out} "
            "--resume"
        )
    removed = f"; --overwrite had removed the previous run in {out}" if args.overwrite else ""
    return f"nothing of the run written{removed}: run the same command again"


def main(argv=None, on_validate=None, source=None) -> dict:
    """Run train.py with ``argv``; ``on_validate(entry)`` is called after each validation
    (scripts/tune.py prunes trials there); ``source``: where each training episode's scenario
    comes from (:mod:`agents.training.sources`; None: the variant's distribution, as train.py
    trains).  Returns the results (and the ``model``)."""
    with sigterm_as_interrupt():
        try:
            args, hp, _ = resolve_args(argv)
        except KeyboardInterrupt as e:
            raise SystemExit(interrupted("train.py", e, "nothing written")) from None
        t0 = time.perf_counter()
        cpu0 = time.process_time()
        try:
            info = train(args, hp, make_config(args, hp, source), on_validate, source)
        except (FileNotFoundError, ValueError) as e:
            print(f"train.py: error: {e}", file=sys.stderr)
            raise SystemExit(2) from None
        except KeyboardInterrupt as e:
            print(file=sys.stderr)  # after the progress bar's line
            raise SystemExit(interrupted("train.py", e, interrupted_state(args))) from None
        result = {k: v for k, v in info.items() if k != "model"}
        try:
            if not args.no_final_eval:
                t1 = time.perf_counter()
                result["table"], result["best_constant"] = final_comparison(
                    args, eval_env_kwargs(hp, args.variant)
                )
                result["comparison_seconds"] = time.perf_counter() - t1
                report(result, args)
            result["total_seconds"] = time.perf_counter() - t0
            # with the training CPU of the processes before a resume (train_cpu_seconds too)
            result["total_cpu_seconds"] = (
                time.process_time() - cpu0 + result.get("resumed_cpu_seconds", 0.0)
            )
            atomic_write(args.out / "results.json", json_text(result), "results.json")
        except KeyboardInterrupt as e:
            print(
                f"\ninterrupted during the final comparison; the trained model is in {args.out}",
                file=sys.stderr,
            )
            raise SystemExit(interrupt_status(e)) from None
    print(
        f"\n{args.out}: {result['num_timesteps']} timesteps, training {info['train_seconds']:.0f} s"
        f", total {result['total_seconds']:.0f} s wall ({result['total_cpu_seconds']:.0f} s CPU); "
        f"results in {args.out / 'results.json'}"
    )
    result["model"] = info["model"]
    return result
