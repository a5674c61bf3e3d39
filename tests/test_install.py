"""The install without extras: the environment and the open-loop baselines need no torch.

``pip install .`` installs the core dependencies only (gymnasium, numpy, scipy, numba, pillow);
torch, SB3, sb3-contrib, PyYAML, tqdm and rich come with the ``agents`` extra.  These tests
check, statically, that nothing reachable from ``import deploy_env`` or from ``agents``'
``__init__`` (``FixedGamma``, ``evaluate``, the scenario sets) imports them at module level,
and, in a subprocess where they cannot be imported, that a rollout runs.  ``.ci/check_wheel``
(``make check-wheel``) does the same from the built wheel in a fresh virtual environment.
"""

from __future__ import annotations

import ast
import fnmatch
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXTRA = ("torch", "stable_baselines3", "sb3_contrib", "yaml", "tqdm", "rich")
CORE = {"gymnasium", "numpy", "scipy", "numba", "pillow"}
AGENTS_EXTRA = {"torch", "stable-baselines3", "sb3-contrib", "pyyaml", "tqdm", "rich"}


def _module_path(name: str) -> Path | None:
    base = ROOT.joinpath(*name.split("."))
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    return None


def _top_level_imports(path: Path, module: str) -> list[str]:
    """Absolute names imported at module level (also inside module-level if/try blocks)."""
    is_pkg = path.name == "__init__.py"
    out = []

    def visit(body):
        for node in body:
            if isinstance(node, ast.Import):
                out.extend(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    parts = module.split(".")
                    base = parts[: len(parts) - node.level + (1 if is_pkg else 0)]
                    prefix = ".".join(base + ([node.module] if node.module else []))
                else:
                    prefix = node.module or ""
                out.append(prefix)
                out.extend(f"{prefix}.{a.name}" for a in node.names)
            elif isinstance(node, ast.If | ast.Try):
                for field in ("body", "orelse", "finalbody"):
                    visit(getattr(node, field, []))
                for h in getattr(node, "handlers", []):
                    visit(h.body)

    visit(ast.parse(path.read_text()).body)
    return out


def _closure(roots) -> dict[str, str]:
    """{third-party top-level name: the first project module importing it} over the
    module-level import closure of ``roots`` (parents of each module included, as Python
    imports them)."""
    seen, external, todo = set(), {}, list(roots)
    while todo:
        name = todo.pop()
        parts = name.split(".")
        for k in range(1, len(parts) + 1):
            mod = ".".join(parts[:k])
            path = _module_path(mod)
            if path is None or mod in seen:
                continue
            seen.add(mod)
            for imp in _top_level_imports(path, mod):
                top = imp.split(".")[0]
                if top in ("deploy_env", "agents"):
                    while imp and _module_path(imp) is None:
                        imp = imp.rpartition(".")[0]
                    if imp:
                        todo.append(imp)
                else:
                    external.setdefault(top, mod)
    return external


def test_environment_and_fixed_gamma_import_nothing_of_the_agents_extra():
    roots = ["deploy_env", "deploy_env.envs.wing_deploy", "deploy_env.envs.vector", "agents"]
    roots += ["deploy_env.render.frame", "deploy_env.render.plots", "deploy_env.cli"]
    roots += ["agents.scenarios", "agents.evaluation", "agents.policies.search.oracle"]
    external = _closure(roots)
    bad = {m: by for m, by in external.items() if m in EXTRA}
    assert not bad, f"imported at module level (move into the function that needs it): {bad}"
    assert {"gymnasium", "numpy", "numba"} <= set(external)


def test_closure_sees_a_module_level_torch_import():
    """The check above is not vacuous: the mirror features do import torch at module level."""
    assert "torch" in _closure(["agents.policies.mirror"])


def _pyproject():
    tomllib = pytest.importorskip("tomllib")
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def _names(reqs):
    import re

    return {re.split(r"[<>=!~\[ ;]", r, maxsplit=1)[0].lower() for r in reqs}


def test_core_dependencies_are_the_environments_and_agents_has_the_rest():
    project = _pyproject()["project"]
    assert _names(project["dependencies"]) == CORE
    extras = project["optional-dependencies"]
    assert _names(extras["agents"]) == AGENTS_EXTRA
    assert not any("zoo" in n for n in _names(project["dependencies"]))
    assert "rl_zoo3" in _names(extras["zoo"])  # optional: docs/zoo.md
    makefile = (ROOT / "Makefile").read_text()
    assert 'pip install -e ".[agents,' in makefile  # make train / make test install everything


def test_every_data_file_of_the_packages_is_package_data():
    """Every tracked non-Python file under deploy_env/ and agents/ matches a package-data glob
    (the scenario sets, the hyperparameters): a wheel without them would fail at run time."""
    globs = _pyproject()["tool"]["setuptools"]["package-data"]
    out = subprocess.run(
        ["git", "ls-files", "deploy_env", "agents"], cwd=ROOT, capture_output=True, text=True
    )
    if out.returncode != 0:
        pytest.skip("not a git checkout")
    files = [f for f in out.stdout.split() if not f.endswith(".py")]
    assert any(f.endswith(".json") for f in files) and any(f.endswith(".yml") for f in files)
    missing = []
    for f in files:
        pkg, _, rel = f.partition("/")
        if not any(fnmatch.fnmatch(rel, g) for g in globs.get(pkg, [])):
            missing.append(f)
    assert not missing, f"not package data (add to [tool.setuptools.package-data]): {missing}"


BLOCKED_ROLLOUT = """
import sys

class Blocker:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {extra!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}} (blocked by the test)")

sys.meta_path.insert(0, Blocker())
import gymnasium as gym
import numpy as np
import deploy_env
from agents import FixedGamma, evaluate, summarize
from agents.scenarios import load_scenarios

env, policy = gym.make("deploy_env/WingDeploy-v2"), FixedGamma(70)
obs, info = env.reset(seed=0, options={{"wind": (0.0, 13.0, 0.0)}})
done = False
while not done:
    obs, reward, terminated, truncated, info = env.step(policy.predict(obs)[0])
    done = terminated or truncated
assert info["success"], info
venv = gym.make_vec("deploy_env/WingDeploy-v2", num_envs=2, vectorization_mode="vector_entry_point")
venv.reset(seed=0)
venv.step(np.ones(2, dtype=np.int64))
assert summarize(evaluate(FixedGamma(70), load_scenarios("random-v2")[:4]))["episodes"] == 4
print("ok")
"""


@pytest.mark.slow
def test_rollout_runs_with_the_agents_extra_unimportable():
    code = BLOCKED_ROLLOUT.format(extra=set(EXTRA))
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip().endswith("ok")
