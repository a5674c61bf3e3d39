"""The numba cache stays bounded: each import marks its source version's directory as used and
removes all but the KEEP most recently used versions' (deploy_env/_numba_cache.py)."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import numba

from deploy_env import _numba_cache

ROOT = Path(__file__).resolve().parents[1]


def _versions(root: Path, n: int) -> list[Path]:
    """n cache directories named like source keys, each with a file, used 1, 2, ... days ago
    (the first the most recently)."""
    dirs = []
    for k in range(n):
        path = root / f"{k:016x}"
        (path / "envs_x").mkdir(parents=True)
        (path / "envs_x" / "kernel.nbc").write_bytes(b"x")
        t = 1_700_000_000 - 86_400 * (k + 1)
        os.utime(path, (t, t))
        dirs.append(path)
    return dirs


def test_prune_keeps_the_most_recently_used_and_the_current(tmp_path):
    dirs = _versions(tmp_path, 12)
    current = dirs[-1].name  # the oldest mark: kept all the same
    (tmp_path / "notes").mkdir()  # not a source key: never touched
    (tmp_path / "0123").mkdir()
    (tmp_path / "readme.txt").write_text("x")
    removed = _numba_cache.prune(tmp_path, current, keep=8)
    kept = sorted(p.name for p in tmp_path.iterdir())
    assert sorted(p.name for p in removed) == sorted(d.name for d in dirs[7:11])
    assert kept == sorted([d.name for d in dirs[:7]] + [current, "notes", "0123", "readme.txt"])
    assert _numba_cache.prune(tmp_path, current, keep=8) == []  # nothing more to remove


def test_prune_of_a_missing_root_does_nothing(tmp_path):
    assert _numba_cache.prune(tmp_path / "absent", "0" * 16) == []


def _fresh_configure(monkeypatch, tmp_path):
    """Run a copy of the module's configure() with the cache under tmp_path; returns the copy."""
    spec = importlib.util.spec_from_file_location(
        "copy_of_numba_cache", ROOT / "deploy_env" / "_numba_cache.py"
    )
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setattr(numba.config, "CACHE_DIR", numba.config.CACHE_DIR)  # restored after
    spec.loader.exec_module(mod)  # configure() runs at import
    return mod


def test_an_import_marks_its_version_used_and_prunes_the_rest(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    root = tmp_path / "deploy_env" / "numba"
    root.mkdir(parents=True)
    dirs = _versions(root, _numba_cache.KEEP + 3)
    key = _numba_cache.source_key()
    (root / key).mkdir()
    os.utime(root / key, (1_600_000_000, 1_600_000_000))  # last used long before the others
    mod = _fresh_configure(monkeypatch, tmp_path)
    assert mod.source_key() == key
    assert numba.config.CACHE_DIR == str(root / key)
    assert (root / key).is_dir() and (root / key).stat().st_mtime > 1_700_000_000  # used now
    kept = sorted(p.name for p in root.iterdir())
    assert kept == sorted([key] + [d.name for d in dirs[: _numba_cache.KEEP - 1]])


def test_a_cache_dir_set_by_the_user_is_left_alone(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    root = tmp_path / "deploy_env" / "numba"
    root.mkdir(parents=True)
    dirs = _versions(root, _numba_cache.KEEP + 3)
    before = numba.config.CACHE_DIR
    _fresh_configure(monkeypatch, tmp_path)
    assert numba.config.CACHE_DIR == before
    assert sorted(p.name for p in root.iterdir()) == sorted(d.name for d in dirs)
