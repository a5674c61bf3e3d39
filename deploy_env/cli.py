"""What every command line of the project shares: one-line errors, exit status 2, signals.

The one toolkit of every entry point (the environment's scripts, train.py, the benchmark and
its tools, the experiments; ``agents.cliutil`` adds only the agents' own arguments on top):

* :class:`Parser`: an ``argparse.ArgumentParser`` whose errors are one line on stderr
  (``prog: error: argument --jobs: must be an integer in [1, 64], got '0'``), exit status 2;
  :func:`fail` prints such a line for a check after parsing and gives the ``SystemExit(2)``;
  :class:`CLIError`, a bad argument or input file reported so.
* Argument types that name the range: :func:`int_in`, :func:`named_int_in` (train.py's
  integers: the flag in the message, ``1e3`` accepted), :func:`float_in`,
  :func:`output_file`, :func:`output_dir` (outputs that exist and are not regular files /
  directories are refused before anything runs); :func:`fraction_variable`, an environment
  variable that must be a number in [0, 1].
* Signals, two forms.  :func:`run` runs a whole ``main(argv)``: SIGTERM is handled like SIGINT
  (the worker processes of this process are ended, then ``KeyboardInterrupt`` unwinds, so that
  :mod:`deploy_env.files`' atomic writers leave no half-written file); a ``ValueError`` or
  ``OSError`` that escapes (a bad file, a bad value) becomes one line and exit status 2; an
  interruption exits with 130 (SIGINT) or 143 (SIGTERM).  :func:`sigterm_as_interrupt` is the
  block form for a command that handles its own interruption: while active, SIGTERM raises
  :class:`Terminated` (a ``KeyboardInterrupt``) in the main thread, and :func:`interrupted`
  prints the one line and gives the exit status (:func:`interrupt_status`).  Both forms record
  the interruption until it is reported: one that a callback from C dropped (see
  :mod:`deploy_env.files`) stops the next atomic write, and :func:`run` ends a command that
  returns after one as interrupted.

``--help`` only prints: every script parses its arguments before it does anything else.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Callable
from pathlib import Path

from deploy_env.files import (
    check_output_dir,
    check_output_path,
    interruption_arrived,
    interruption_handled,
    raise_arrived_interruption,
)

__all__ = [
    "Parser",
    "CLIError",
    "fail",
    "Terminated",
    "int_in",
    "named_int_in",
    "float_in",
    "output_file",
    "output_dir",
    "fraction_variable",
    "interrupt_status",
    "interrupted",
    "sigterm_as_interrupt",
    "run",
]


class Parser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` with one-line errors (exit status 2)."""

    def error(self, message: str):  # noqa: D401  (argparse's interface)
        self.exit(2, f"{self.prog}: error: {message}\n")


class CLIError(ValueError):
    """A bad argument or input file: reported as one line, exit status 2."""


def fail(prog: str, message: str) -> SystemExit:
    """Print ``prog: error: message`` on stderr; the SystemExit(2) to raise."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    return SystemExit(2)


def int_in(lo: int, hi: int | None = None, unit: str = "") -> Callable[[str], int]:
    """An argparse type: an integer in [lo, hi] (hi None: no upper bound)."""
    rng = f"[{lo}, {'inf)' if hi is None else f'{hi}]'}" + (f" {unit}" if unit else "")

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = None
        if v is None or v < lo or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"must be an integer in {rng}, got {text!r}")
        return v

    return parse


def named_int_in(flag: str, lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: an integer in [lo, hi], written as an integer or an integral number
    (``1e3``), the message naming ``flag`` (train.py's integers)."""

    def parse(text: str) -> int:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{flag} must be an integer in [{lo}, {hi}], got {text!r}"
            ) from None
        if not (math.isfinite(v) and v == int(v) and lo <= v <= hi):
            raise argparse.ArgumentTypeError(
                f"{flag} must be an integer in [{lo}, {hi}], got {text!r}"
            )
        return int(v)

    parse.__name__ = flag  # argparse names the type in its message
    return parse


def float_in(lo: float, hi: float, unit: str = "", lo_open: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number in [lo, hi] (or (lo, hi] with ``lo_open``)."""
    rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]" + (f" {unit}" if unit else "")

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not (math.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi):
            raise argparse.ArgumentTypeError(f"must be a finite number in {rng}, got {text!r}")
        return v

    return parse


def output_file(text: str) -> Path:
    """An argparse type: a path that is a regular file or can be created (nothing written)."""
    try:
        return check_output_path(text, "output")
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def output_dir(text: str) -> Path:
    """An argparse type: a directory, or a path where one can be created (nothing written)."""
    try:
        return check_output_dir(text, "directory")
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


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


_excepthook = threading.excepthook


def _quiet_excepthook(args):
    if args.thread is not None and args.thread.name.startswith(("Thread-", "QueueManagerThread")):
        return
    _excepthook(args)


class Terminated(KeyboardInterrupt):
    """SIGTERM, unwound as SIGINT is."""


def interrupt_status(err: KeyboardInterrupt) -> int:
    """The exit status of an interruption: 143 for SIGTERM (:class:`Terminated`), else 130;
    the interruption counts as reported (:func:`deploy_env.files.interruption_handled`)."""
    interruption_handled()
    return 143 if isinstance(err, Terminated) else 130


def interrupted(prog: str, err: KeyboardInterrupt, what: str = "nothing written") -> int:
    """Print ``prog: interrupted (SIGINT|SIGTERM); <what>`` on stderr; the exit status
    (130 for SIGINT, 143 for SIGTERM)."""
    name = "SIGTERM" if isinstance(err, Terminated) else "SIGINT"
    print(f"{prog}: interrupted ({name}); {what}", file=sys.stderr)
    return interrupt_status(err)


def _raised(err: KeyboardInterrupt) -> KeyboardInterrupt:
    """``err``, recorded for the atomic writers (a callback from C may drop it: see
    :mod:`deploy_env.files`)."""
    interruption_arrived(err)
    return err


@contextlib.contextmanager
def sigterm_as_interrupt():
    """SIGTERM raises :class:`Terminated` (a KeyboardInterrupt) in the main thread while the
    block runs, so that a terminated command cleans up exactly as an interrupted one (workers
    stopped, temporary files removed, nothing half-written); SIGINT raises KeyboardInterrupt
    as usual; both are recorded for the atomic writers.  The previous handlers after."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        if signum == signal.SIGTERM:
            raise _raised(Terminated(f"signal {signum}"))
        raise _raised(KeyboardInterrupt())

    previous = {s: signal.signal(s, handler) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def _interrupt(signum, frame):
    """SIGINT and SIGTERM: stop the worker processes this process started (a process pool's
    workers compute, the parent writes, so killing them loses nothing), then unwind."""
    if multiprocessing.parent_process() is not None:  # a worker: leave quietly
        os._exit(128 + signum)
    # a process pool's management thread reports the workers killed here as a broken pool:
    # expected now, so not printed
    threading.excepthook = _quiet_excepthook
    for child in multiprocessing.active_children():
        child.kill()
    raise _raised(Terminated() if signum == signal.SIGTERM else KeyboardInterrupt())


def run(main: Callable[[list[str] | None], int | None], argv=None, prog: str | None = None) -> int:
    """Run ``main(argv)`` as a command: signals, one-line errors, exit status."""
    prog = prog or Path(sys.argv[0]).name
    signal.signal(signal.SIGTERM, _interrupt)
    signal.signal(signal.SIGINT, _interrupt)
    interruption_handled()  # none of an earlier command in this process
    try:
        code = main(argv)
        raise_arrived_interruption()  # one that a callback from C dropped: not a success
    except Terminated:
        interruption_handled()
        print(f"{prog}: terminated (SIGTERM); no output was left half-written", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        interruption_handled()
        print(f"{prog}: interrupted; no output was left half-written", file=sys.stderr)
        return 130
    except (ValueError, OSError) as e:
        text = " ".join(str(e).split()) or type(e).__name__
        print(f"{prog}: error: {text}", file=sys.stderr)
        return 2
    return code if isinstance(code, int) and not isinstance(code, bool) else 0
