"""Light package entry points: names loaded on first use, and commands that start quietly.

``import agents`` (and ``agents.benchmark``, ``agents.training``) loads no submodule: each
package's names are imported on first use (PEP 562, :func:`exports`), so that ``python -m
agents.benchmark`` and ``python -m agents.training`` run their ``__main__`` before anything
heavy (numba's kernels, torch) loads, and :func:`starting` can take a signal
that arrives while it does.  This module imports the standard library only.
"""

from __future__ import annotations

import contextlib
import importlib
import signal
import sys

SIGNALS = (signal.SIGINT, signal.SIGTERM)


def exports(package: str, names: dict[str, str]):
    """``__getattr__``, ``__dir__`` and ``__all__`` for ``package`` whose public ``names``
    (name -> the module defining it) are imported when first asked for, then kept in the
    package."""

    def __getattr__(name: str):
        module = names.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(names))

    return __getattr__, __dir__, list(names)


@contextlib.contextmanager
def starting(prog: str):
    """A command's start: SIGINT and SIGTERM in the block (until the command's own handlers
    replace these) end the process with one line on stderr and the exit status 128 + the
    signal's number (130, 143), instead of Python's traceback from inside an import.  The
    previous handlers after."""

    def interrupted(signum, frame):
        name = signal.Signals(signum).name
        print(f"{prog}: interrupted ({name}) while starting; nothing written", file=sys.stderr)
        raise SystemExit(128 + signum)

    previous = {s: signal.signal(s, interrupted) for s in SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
