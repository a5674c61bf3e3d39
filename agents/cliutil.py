"""The agents' own command-line arguments, over the one toolkit of :mod:`deploy_env.cli` (the
parser, one-line errors, exit codes, signals, output checks: agents import it, never the
reverse).

* :func:`check_new_run_dir`: an output directory that already holds a run (of train.py, of the
  distillation) is refused: a command never replaces another run's files.
* :func:`add_bootstrap_arguments`: ``--bootstrap-reps`` and ``--bootstrap-seed``.
* :func:`env_kwargs_argument`: a ``--env-kwargs`` JSON object checked by the environment's own
  validation, with its numbers through :mod:`deploy_env.checks` first (a string or a bool is
  not a number).
"""

from __future__ import annotations

import argparse
import inspect
import json
import os

from deploy_env import checks
from deploy_env.cli import CLIError, int_in
from deploy_env.files import OutputPathError, check_output_dir

RUN_MARKERS = ("config.json", "model.zip", "vecnormalize.pkl", "checkpoints")
"""The files whose presence makes a directory a run (train.py's, a distilled student's)."""


def check_new_run_dir(path, what: str = "--out", hint: str = "give a new directory"):
    """``path`` as an output directory that holds no run (:data:`RUN_MARKERS`); an
    OutputPathError naming ``what``, the path and the file found otherwise."""
    from pathlib import Path

    p = check_output_dir(path, what)
    found = [name for name in RUN_MARKERS if os.path.lexists(Path(p) / name)]
    if found:
        raise OutputPathError(
            f"{what} {p}: already holds a run ({found[0]}); its files are not replaced: {hint}"
        )
    return p


BOOTSTRAP_REPS = (100, 100_000)
"""The bootstrap's resamples a command accepts (the default 2000; more is slow, not better).
A 95 % percentile interval takes its ends from the 2.5 % tails of the resamples: below 100 a
tail holds fewer than 3 of them and the interval is a few extreme draws (with one resample it
is one draw, which need not hold the point estimate).  Efron & Tibshirani (1993) advise 1000 or
more for percentile intervals; 100 is the least for a quick look."""


def add_bootstrap_arguments(parser: argparse.ArgumentParser) -> None:
    """``--bootstrap-reps`` in :data:`BOOTSTRAP_REPS` and ``--bootstrap-seed`` in
    [0, 2^32 - 1], checked when the command line is parsed (before any work)."""
    parser.add_argument(
        "--bootstrap-reps",
        type=int_in(*BOOTSTRAP_REPS),
        default=2000,
        help=f"bootstrap resamples of the percentile intervals, in [{BOOTSTRAP_REPS[0]}, "
        f"{BOOTSTRAP_REPS[1]}] (2000; 1000 or more advised)",
    )
    parser.add_argument("--bootstrap-seed", type=int_in(0, 2**32 - 1), default=0)


def _numeric_defaults() -> dict:
    from deploy_env.envs.batch import make_config

    out = {}
    for name, p in inspect.signature(make_config).parameters.items():
        d = p.default
        if isinstance(d, int | float) and not isinstance(d, bool):
            out[name] = d
    return out


def check_env_kwargs(env_kwargs, what: str = "--env-kwargs") -> dict:
    """The environment arguments, validated (CLIError naming ``what`` and the argument)."""
    from deploy_env.envs.batch import make_config

    if not isinstance(env_kwargs, dict):
        raise CLIError(f"{what} must be a JSON object, got {type(env_kwargs).__name__}")
    try:
        for key, value in env_kwargs.items():
            if key in _numeric_defaults():
                checks.number(f"{what} {key}", value)
            elif key == "stiffness" and not isinstance(value, str):
                checks.number(f"{what} stiffness", value)
            elif key == "reward_weights" and isinstance(value, dict):
                for k, v in value.items():
                    checks.number(f"{what} reward_weights[{k!r}]", v)
        make_config(**env_kwargs)
    except TypeError as e:
        raise CLIError(f"{what}: {e}") from None
    except ValueError as e:
        text = str(e)
        raise CLIError(text if text.startswith(what) else f"{what}: {text}") from None
    return env_kwargs


def env_kwargs_argument(text: str, what: str = "--env-kwargs") -> dict:
    """A JSON object of environment arguments from the command line, validated."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        raise CLIError(f"{what} is not valid JSON: {e}") from None
    return check_env_kwargs(value, what)
