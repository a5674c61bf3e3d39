"""On-disk cache of the benchmark's best constant gamma.

The validation phase (every gamma of the 1-deg grid on the validation scenarios: 121 x 1000
deployments for the default sets) is a pure function of the validation scenarios, the
environment arguments, the grid and the code.  Its choice is kept in
``$XDG_CACHE_HOME/deploy_env/best_constant/<key>.json`` (default ``~/.cache``), the key the
sha256 of those four: the scenarios' digest, the canonical JSON of the environment arguments,
the grid step and the sha256 of every source file of ``deploy_env`` and ``agents`` (so any
change of the code, the physics included, misses).  A cached file that does not read back as
a choice is ignored (and recomputed over).  ``python -m agents.benchmark --no-cache`` neither
reads nor writes it.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

FORMAT = 1
_FIELDS = ("gamma_deg", "mean_return", "success_rate", "episodes", "grid", "returns")


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "deploy_env" / "best_constant"


def source_digest() -> str:
    """sha256 over the relative paths and bytes of every .py file of deploy_env and agents."""
    import agents
    import deploy_env

    h = hashlib.sha256()
    for package in (deploy_env, agents):
        root = Path(package.__file__).resolve().parent
        for path in sorted(root.rglob("*.py")):
            h.update(f"{package.__name__}/{path.relative_to(root).as_posix()}".encode())
            h.update(path.read_bytes())
    return h.hexdigest()


def cache_key(scenarios_sha256: str, env_kwargs: dict, step_deg: float) -> str:
    blob = json.dumps(
        {
            "format": FORMAT,
            "scenarios": scenarios_sha256,
            "env_kwargs": env_kwargs,
            "step_deg": float(step_deg),
            "source": source_digest(),
        },
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:32]


def load(key: str) -> dict | None:
    """The cached choice of ``key``, or None (absent, unreadable or not a choice)."""
    path = cache_dir() / f"{key}.json"
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    choice = doc.get("choice") if isinstance(doc, dict) else None
    if doc.get("key") != key or not isinstance(choice, dict):
        return None
    if not all(f in choice for f in _FIELDS):
        return None
    return choice


def store(key: str, choice: dict) -> Path | None:
    """Write the choice of ``key`` (atomically); None if the cache directory is not writable
    (the benchmark goes on without it)."""
    from deploy_env.files import atomic_write

    path = cache_dir() / f"{key}.json"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, json.dumps({"key": key, "choice": choice}) + "\n")
    except (OSError, ValueError):
        return None
    return path
