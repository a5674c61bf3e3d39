"""Shared test set-up: the benchmark's best-constant cache in a temporary directory per test."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _private_constant_cache(tmp_path_factory, monkeypatch):
    """Each test its own (empty) best-constant cache: no test reads another's (or the user's)
    cached choice.  Subprocesses use the user's cache; their choice is the same either way."""
    from agents.benchmark import constant_cache

    path = tmp_path_factory.mktemp("best_constant")
    monkeypatch.setattr(constant_cache, "cache_dir", lambda: path)
