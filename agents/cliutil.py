"""What every command line of the project shares: one-line errors, SIGTERM as SIGINT, and the
checks of JSON arguments.

* :class:`Parser`: an ``argparse.ArgumentParser`` whose errors are one line on stderr
  (``prog: error: ...``, no usage block) with exit status 2; ``--help`` writes nothing but
  the help text.
* :func:`sigterm_as_interrupt`: while active, SIGTERM raises ``KeyboardInterrupt`` in the main
  thread, so that a terminated run cleans up exactly as an interrupted one (workers stopped,
  temporary files removed, nothing half-written).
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
import signal
import sys
import threading

from deploy_env import checks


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
        raise KeyboardInterrupt(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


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
