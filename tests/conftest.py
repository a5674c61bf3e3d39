"""Shared test set-up: the benchmark's best-constant cache in a temporary directory per test;
every test leaves the signal handlers as it found them."""

from __future__ import annotations

import signal

import pytest


@pytest.fixture(autouse=True)
def _signal_handlers_restored():
    """A test that runs a worker's set-up in-process (``executors.limit_threads`` ignores
    SIGINT) must not leave SIGINT ignored: the subprocesses of later tests would inherit it,
    and a Python started with SIGINT ignored never raises KeyboardInterrupt."""
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    yield
    for sig, handler in saved.items():
        if signal.getsignal(sig) is not handler and handler is not None:
            signal.signal(sig, handler)


@pytest.fixture(autouse=True)
def _private_constant_cache(tmp_path_factory, monkeypatch):
    """Each test its own (empty) best-constant cache: no test reads another's (or the user's)
    cached choice.  Subprocesses use the user's cache; their choice is the same either way."""
    from agents.benchmark import constant_cache

    path = tmp_path_factory.mktemp("best_constant")
    monkeypatch.setattr(constant_cache, "cache_dir", lambda: path)
