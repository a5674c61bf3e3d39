"""The shape of the code: layers, declared layouts, no cycles, a self-contained repository."""

from __future__ import annotations

import ast
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import numba
import pytest

from deploy_env import _numba_cache
from deploy_env.layout import layout_markdown, packed_layout
from deploy_env.physics.integrator import METRIC_ROWS
from deploy_env.physics.params import PARAM_ROWS
from deploy_env.physics.state import SPEED_ROWS, STATE_ROWS
from deploy_env.wind.field import WIND_ROWS

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("deploy_env", "agents")
HEAVY = ("gymnasium", "torch", "stable_baselines3", "sb3_contrib")


def _modules():
    """{dotted module name: path} of every module in the packages."""
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _imports(path: Path, module: str, top_level_only: bool):
    """Absolute names imported by the module (module-level statements only if asked)."""
    tree = ast.parse(path.read_text())
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    names = []
    for node in nodes:
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")[: -node.level + (1 if path.name == "__init__.py" else 0)]
                prefix = ".".join(base + ([node.module] if node.module else []))
            else:
                prefix = node.module or ""
            names.append(prefix)
            names += [f"{prefix}.{a.name}" for a in node.names]
    return names


@pytest.mark.slow
def test_physics_imports_no_gymnasium_torch_or_sb3():
    mods = _modules()
    for name, path in mods.items():
        if name.startswith("deploy_env.physics") or name.startswith("deploy_env.wind"):
            for imp in _imports(path, name, top_level_only=False):
                assert imp.split(".")[0] not in HEAVY, f"{name} imports {imp}"
    code = "import sys, deploy_env.physics; bad = [m for m in ('torch', 'stable_baselines3') if m in sys.modules]; assert not bad, bad"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


@pytest.mark.parametrize(
    "name, rows",
    [
        ("STATE", STATE_ROWS),
        ("SPEED", SPEED_ROWS),
        ("PARAM", PARAM_ROWS),
        ("WIND", WIND_ROWS),
        ("METRIC", METRIC_ROWS),
    ],
)
def test_model_doc_tables_are_generated_from_the_declared_layouts(name, rows):
    text = (ROOT / "docs" / "MODEL.md").read_text()
    m = re.search(rf"<!-- layout:{name}:start -->\n(.*?)\n<!-- layout:{name}:end -->", text, re.S)
    assert m, f"docs/MODEL.md has no generated {name} table"
    assert m.group(1) == layout_markdown(rows)


def test_layout_offsets_are_contiguous_and_named_once():
    index, size = packed_layout("T", [("A", 3, "m", ""), ("B", 1, "s", ""), ("C", 2, "1", "")])
    assert tuple(index) == (0, 3, 4) and size == 6
    with pytest.raises(ValueError, match="duplicate"):
        packed_layout("T", [("A", 1, "", ""), ("A", 1, "", "")])
    with pytest.raises(ValueError, match="width"):
        packed_layout("T", [("A", 0, "", "")])


def test_no_import_cycles_between_modules():
    mods = _modules()
    graph = {}
    for name, path in mods.items():
        deps = set()
        for imp in _imports(path, name, top_level_only=True):
            while imp and imp not in mods:
                imp = imp.rpartition(".")[0]
            if imp and imp != name and not name.startswith(imp + "."):
                deps.add(imp)
        graph[name] = deps
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for d in sorted(graph[n]):
            if d.startswith(n + "."):
                continue  # a package importing its own submodules
            if state.get(d) == 1:
                cycle = stack[stack.index(d) :] + [d]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if d not in state:
                visit(d)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n)


def _tracked(*patterns):
    out = subprocess.run(["git", "ls-files", *patterns], cwd=ROOT, capture_output=True, text=True)
    return [ROOT / p for p in out.stdout.split()]


def test_no_sys_path_edits():
    offenders = [
        str(p.relative_to(ROOT))
        for p in _tracked("*.py")
        if re.search(r"sys\.path\.(insert|append)", p.read_text()) and p.name != "test_layout.py"
    ]
    assert not offenders, offenders


def test_repository_cites_no_file_outside_it():
    offenders = [
        str(p.relative_to(ROOT))
        for p in _tracked("*.py", "*.md", "*.toml", "Makefile")
        if "DESIGN.md" in p.read_text() and p.name != "test_layout.py"
    ]
    assert not offenders, offenders


def test_numba_cache_is_keyed_by_the_whole_source(tmp_path, monkeypatch):
    """A change in any module gives a fresh numba cache (numba alone keys on one file)."""
    if not os.environ.get("NUMBA_CACHE_DIR"):
        assert numba.config.CACHE_DIR.endswith(_numba_cache.source_key())
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "_numba_cache.py").write_text((ROOT / "deploy_env" / "_numba_cache.py").read_text())
    spec = importlib.util.spec_from_file_location("copy_of_numba_cache", pkg / "_numba_cache.py")
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))  # configure() leaves numba alone
    spec.loader.exec_module(mod)
    first = mod.source_key()
    (pkg / "a.py").write_text("x = 2\n")
    assert mod.source_key() != first
