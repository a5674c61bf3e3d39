"""The agents packages load their names on first use (agents/lazy.py): importing them loads
no module of the package, numba or torch, and every public name is the one of its module."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ["agents", "agents.benchmark", "agents.training"]


def test_importing_the_packages_loads_nothing_heavy():
    code = (
        "import sys, agents, agents.benchmark, agents.training\n"
        "heavy = [m for m in sys.modules if m.split('.')[0] in ('numba', 'torch', 'deploy_env',"
        " 'stable_baselines3', 'gymnasium') or m in ('agents.evaluation', 'agents.benchmark.cli',"
        " 'agents.training.cli')]\n"
        "assert not heavy, heavy\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


@pytest.mark.parametrize("package", PACKAGES)
def test_every_public_name_is_its_modules(package):
    pkg = importlib.import_module(package)
    assert pkg.__all__ and len(set(pkg.__all__)) == len(pkg.__all__)
    for name in pkg.__all__:
        value = getattr(pkg, name)
        modules = [m for n, m in list(sys.modules.items()) if n.startswith(package + ".")]
        assert any(vars(m).get(name) is value for m in modules), name  # a submodule's own
        assert name in dir(pkg) and vars(pkg)[name] is value  # kept after the first use
    namespace: dict = {}
    exec(f"from {package} import *", namespace)
    assert set(pkg.__all__) <= set(namespace)


@pytest.mark.parametrize("package", PACKAGES)
def test_an_unknown_name_is_an_attribute_error_naming_it(package):
    pkg = importlib.import_module(package)
    with pytest.raises(AttributeError, match=rf"module '{package}' has no attribute 'nope'"):
        pkg.nope  # noqa: B018
