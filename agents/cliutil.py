"""What every command line of the project shares: one-line errors, SIGTERM as SIGINT, and the
checks of JSON arguments.

* :class:`Parser`: an ``argparse.ArgumentParser`` whose errors are one line on stderr
  (``prog: error: ...``, no usage block) with exit status 2; ``--help`` writes nothing but
  the help text.
* :func:`sigterm_as_interrupt`: while active, SIGTERM raises ``KeyboardInterrupt`` (its
  subclass :class:`deploy_env.cli.Terminated`) in the main thread, so that a terminated run
  cleans up exactly as an interrupted one (workers stopped, temporary files removed, nothing
  half-written); :func:`interrupted` prints the one line and gives the exit status (130 for
  SIGINT, 143 for SIGTERM).
* :func:`check_new_run_dir`: an output directory that already holds a run (of train.py, of the
  distillation) is refused: a command never replaces another run's files.
* :func:`env_kwargs_argument`: a ``--env-kwargs`` JSON object checked by the environment's own
  validation, with its numbers through :mod:`deploy_env.checks` first (a string or a bool is
  not a number).
* :func:`fraction_variable`: an environment variable of a script that must be a number in
  [0, 1].
"""

from __future__ import annotations

import argparse
import contextlib
import inspect
import json
import os
import signal
import sys
import threading

from deploy_env import checks
from deploy_env.cli import Terminated, interrupt_status
from deploy_env.files import OutputPathError, check_output_dir


class CLIError(ValueError):
    """A bad argument or input file: reported as one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """ArgumentParser with one-line errors (``prog: error: message``) and exit status 2."""

    def error(self, message):  # argparse's hook
        self.exit(2, f"{self.prog}: error: {message}\n")


def fraction_variable(name: str, text: str) -> float:
    """The value ``text`` of the environment variable ``name`` as a number in [0, 1];
    SystemExit naming the variable otherwise (NaN and non-numbers included)."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0.0 <= value <= 1.0:
        raise SystemExit(f"{name} must be a number in [0, 1], got {text!r}")
    return value


def fail(prog: str, message: str) -> SystemExit:
    """Print ``prog: error: message`` on stderr; the SystemExit(2) to raise."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    return SystemExit(2)


@contextlib.contextmanager
def sigterm_as_interrupt():
    """SIGTERM raises KeyboardInterrupt in the main thread while the block runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Terminated(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def interrupted(prog: str, err: KeyboardInterrupt, what: str = "nothing written") -> int:
    """Print ``prog: interrupted (SIGINT|SIGTERM); <what>`` on stderr; the exit status
    (130 for SIGINT, 143 for SIGTERM)."""
    name = "SIGTERM" if isinstance(err, Terminated) else "SIGINT"
    print(f"{prog}: interrupted ({name}); {what}", file=sys.stderr)
    return interrupt_status(err)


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


BOOTSTRAP_REPS = (1, 100_000)
"""The bootstrap's resamples a command accepts (the default 2000; more is slow, not better)."""


def add_bootstrap_arguments(parser: argparse.ArgumentParser) -> None:
    """``--bootstrap-reps`` in :data:`BOOTSTRAP_REPS` and ``--bootstrap-seed`` in
    [0, 2^32 - 1], checked when the command line is parsed (before any work)."""
    from deploy_env.cli import int_in

    parser.add_argument(
        "--bootstrap-reps",
        type=int_in(*BOOTSTRAP_REPS),
        default=2000,
        help=f"bootstrap resamples, in [{BOOTSTRAP_REPS[0]}, {BOOTSTRAP_REPS[1]}] (2000)",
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
