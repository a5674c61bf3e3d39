"""Run a benchmark's public-API cases in this checkout and in another one, alternating rounds.

Used by ``bench_env.py --against REF`` and ``bench_physics.py --against REF``.  REF is a
directory holding another checkout (its ``deploy_env/`` package) or a git revision of this
repository, extracted with ``git archive`` into a temporary directory that is removed at the
end (nothing in the repository or in REF is written).  Each round runs one child process per
checkout (``PYTHONPATH`` and the working directory set to that checkout, the same Python and
the same script), in alternating order, so that a machine that gets busier slows both alike;
the comparison uses the median of the rounds and the ratio of the medians.
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


class AgainstError(ValueError):
    """REF is neither a checkout directory nor a revision of this repository."""


@contextmanager
def checkout(ref: str):
    """The directory of checkout ``ref`` (a path, or a git revision extracted for the duration)."""
    path = Path(ref)
    if path.is_dir():
        if not (path / "deploy_env" / "__init__.py").is_file():
            raise AgainstError(f"--against {ref}: the directory holds no deploy_env/ package")
        yield path.resolve()
        return
    try:
        rev = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--verify", f"{ref}^{{commit}}"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (subprocess.CalledProcessError, FileNotFoundError):
        raise AgainstError(
            f"--against {ref}: neither a directory nor a git revision of {ROOT}"
        ) from None
    tmp = Path(tempfile.mkdtemp(prefix=f"deploy_env_{rev[:8]}_"))
    try:
        archive = tmp / "tree.tar"
        with open(archive, "wb") as fh:
            subprocess.run(["git", "-C", str(ROOT), "archive", rev], stdout=fh, check=True)
        with tarfile.open(archive) as tar:
            tar.extractall(tmp / "tree", filter="data")
        archive.unlink()
        yield tmp / "tree"
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def child_run(script: Path, tree: Path, args: list[str], timeout: float) -> dict:
    """Run ``script --child OUT args`` against checkout ``tree``; its JSON result."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "child.json"
        env = dict(os.environ, PYTHONPATH=str(tree))
        cmd = [sys.executable, str(script), "--child", str(out), *args]
        done = subprocess.run(
            cmd, cwd=tree, env=env, capture_output=True, text=True, timeout=timeout
        )
        if done.returncode != 0 or not out.is_file():
            tail = (done.stderr or done.stdout).strip().splitlines()[-5:]
            raise RuntimeError(f"benchmark child in {tree} failed: " + " | ".join(tail))
        return json.loads(out.read_text())


def alternate(script: Path, trees: dict, args: list[str], rounds: int, timeout: float = 3600):
    """``{name: [result of each round]}``, the checkouts run in turn, the order flipped every
    round (A B, B A, A B, ...)."""
    names = list(trees)
    runs = {name: [] for name in names}
    for r in range(rounds):
        order = names if r % 2 == 0 else names[::-1]
        for name in order:
            print(f"  round {r + 1}/{rounds}: {name} ({trees[name]})", flush=True)
            runs[name].append(child_run(script, trees[name], args, timeout))
    return runs


def medians(results: list[dict]) -> dict:
    """The median over rounds of every numeric leaf of the (same-shaped) result dicts."""
    first = results[0]
    out = {}
    for key, value in first.items():
        if isinstance(value, dict):
            out[key] = medians([r[key] for r in results])
        elif isinstance(value, int | float) and not isinstance(value, bool):
            out[key] = statistics.median(float(r[key]) for r in results)
        else:
            out[key] = value
    return out


def loadavg() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:  # pragma: no cover
        return None
