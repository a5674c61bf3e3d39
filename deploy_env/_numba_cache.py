"""Point numba's on-disk cache at a directory keyed by the package's source, and keep it bounded.

numba's ``cache=True`` keys a compiled function on its own file only: when a function it calls
in another module changes, the stale machine code is loaded silently and old physics runs.
Imported first by ``deploy_env/__init__.py``, this sets ``numba.config.CACHE_DIR`` to
``$XDG_CACHE_HOME/deploy_env/numba/<sha256 of every .py file of the package>`` (default
``~/.cache``), so any change to the source gives a fresh cache.  A ``NUMBA_CACHE_DIR`` set by the
user is respected (and nothing under it is touched).

Each source version's cache takes 40-300 MB (the kernels of every checkout of it), and a new one
begins with every edit of the package: kept forever they had grown to 3.1 GB over 80 versions on
one development machine.  So each import marks its version's directory as used (its mtime) and
removes all but the ``KEEP`` most recently used versions' directories (the current one always
stays; only directories named by a source key are considered).  A process still running a
removed version loses nothing it has loaded; numba recreates the directory when it next saves,
and a kernel it has to load again is compiled again.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
from pathlib import Path

KEEP = 8
"""Source versions whose caches are kept: the current one and the most recently used others."""

_KEY = re.compile(r"[0-9a-f]{16}")


def source_key() -> str:
    """sha256 (16 hex digits) over the relative paths and bytes of the package's .py files."""
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _last_used(path: Path) -> float:
    try:
        return path.stat().st_mtime
    except OSError:  # removed meanwhile by another process
        return 0.0


def prune(root: Path, current: str, keep: int = KEEP) -> list[Path]:
    """Remove from ``root`` the cache directories (named by a source key) of all but the
    ``keep`` most recently used versions, ``current`` always kept; returns those removed."""
    try:
        caches = [p for p in root.iterdir() if _KEY.fullmatch(p.name) and p.is_dir()]
    except OSError:
        return []
    caches.sort(key=lambda p: (p.name == current, _last_used(p)), reverse=True)
    removed = caches[keep:]
    for path in removed:
        shutil.rmtree(path, ignore_errors=True)  # another process may be removing it too
    return removed


def configure() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    import numba

    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    key = source_key()
    path = base / "deploy_env" / "numba" / key
    numba.config.CACHE_DIR = str(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        os.utime(path)  # used now
    except OSError:  # a read-only home: numba says so when it cannot save
        return
    prune(path.parent, key)


configure()
