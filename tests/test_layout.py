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


def _from_module(node: ast.ImportFrom, module: str, path: Path) -> str:
    """The absolute module a ``from ... import`` statement of ``module`` (at ``path``) reads."""
    if not node.level:
        return node.module or ""
    base = module.split(".")[: -node.level + (1 if path.name == "__init__.py" else 0)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(path: Path, module: str, top_level_only: bool):
    """Absolute names imported by the module (module-level statements only if asked)."""
    tree = ast.parse(path.read_text())
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    names = []
    for node in nodes:
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            prefix = _from_module(node, module, path)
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


# ---- private names and other modules' attributes ---------------------------------------------
PROJECT = ("deploy_env", "agents", "scripts", "experiments")
SCANNED = [p for d in PROJECT for p in sorted((ROOT / d).rglob("*.py"))] + [ROOT / "train.py"]
_FILES = {str(p.relative_to(ROOT)) for p in SCANNED}
INSTRUMENTS = {
    "scripts/profile_training.py": "times DeploymentBatch's step, reset and observe in a run",
    "scripts/bench_env.py": "times every compiled function the batch module calls",
    "scripts/bench_physics.py": "counts the mass-matrix assemblies by caller (no JIT) and "
    "times DeploymentBatch's step inside the vector env",
    "scripts/physics_accuracy.py": "caps the reference integration's events (simulate's "
    "apply_event wrapped)",
}
"""Measurement tools that wrap a library function for the duration of a measurement and put it
back: the library has no timing hooks, and they change no result.  Nothing else may assign."""


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _project_imports(path: Path):
    """(node, source module, imported name, local name) of every import of a project module
    (or of a name from one) in the file, at any depth."""
    module = _module_name(path)
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            src = _from_module(node, module, path)
            if src.split(".")[0] in PROJECT:
                for a in node.names:
                    yield node, src, a.name, a.asname or a.name
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] in PROJECT:
                    yield node, a.name, None, a.asname or a.name.split(".")[0]


def test_nothing_imports_a_private_name_of_another_module():
    """No ``from m import _x``, ``import m._x`` or ``m._x`` on an imported project module: a
    module's _-prefixed names are its own (a package may import its own private modules)."""
    found = []
    for path in SCANNED:
        module = _module_name(path)
        modules = {}
        for node, src, name, local in _project_imports(path):
            where = f"{path.relative_to(ROOT)}:{node.lineno}"
            dotted = src.split(".") + ([name] if name else [])
            for i, part in enumerate(dotted):
                if part.startswith("_") and not part.startswith("__"):
                    owner = ".".join(dotted[:i])  # the package or module that holds it
                    if owner != module:
                        found.append(f"{where} {'.'.join(dotted[: i + 1])}")
            stem = f"{src}.{name}".replace(".", "/")
            if name is None or f"{stem}.py" in _FILES or f"{stem}/__init__.py" in _FILES:
                modules[local] = src if name is None else f"{src}.{name}"  # a module
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in modules
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
            ):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.value.id}.{node.attr}")
    assert not found, found


_PASS_THROUGH = {"zip", "enumerate", "list", "tuple", "reversed", "sorted", "iter"}
"""Builtins whose result holds what their arguments refer to: a name bound from
``zip(classes, ...)`` still refers to a project object (as one bound from ``getattr(module,
name)`` does, through its first argument only)."""


def _project_module_string(node) -> bool:
    return (
        isinstance(node, ast.Constant)
        and isinstance(node.value, str)
        and node.value.split(".")[0] in PROJECT
    )


def _refers(expr, bound: set) -> bool:
    """Whether ``expr`` evaluates to (or holds) a bound name's object: the name itself, an
    attribute or item of it, a display or comprehension over it, a pass-through builtin of it,
    ``sys.modules[...]`` / ``sys.modules.get(...)`` / ``importlib.import_module(...)`` of a
    project module.  Not the result of another call: that is a new object (an instance)."""
    if isinstance(expr, ast.Name):
        return expr.id in bound
    if isinstance(expr, ast.Attribute):
        return _refers(expr.value, bound)
    if isinstance(expr, ast.Subscript):
        if ast.unparse(expr.value) == "sys.modules" and _project_module_string(expr.slice):
            return True
        return _refers(expr.value, bound)
    if isinstance(expr, ast.Call):
        func = ast.unparse(expr.func)
        if func in ("sys.modules.get", "importlib.import_module"):
            return bool(expr.args) and _project_module_string(expr.args[0])
        if func == "getattr":
            return bool(expr.args) and _refers(expr.args[0], bound)
        if func in _PASS_THROUGH:
            return any(_refers(a, bound) for a in expr.args)
        return False
    if isinstance(expr, ast.Tuple | ast.List | ast.Set):
        return any(_refers(e, bound) for e in expr.elts)
    if isinstance(expr, ast.Dict):
        return any(_refers(v, bound) for v in expr.values)
    if isinstance(expr, ast.ListComp | ast.SetComp | ast.GeneratorExp):
        return _refers(expr.elt, bound) or any(_refers(g.iter, bound) for g in expr.generators)
    if isinstance(expr, ast.DictComp):
        return _refers(expr.value, bound) or any(_refers(g.iter, bound) for g in expr.generators)
    if isinstance(expr, ast.IfExp):
        return _refers(expr.body, bound) or _refers(expr.orelse, bound)
    if isinstance(expr, ast.BoolOp):
        return any(_refers(v, bound) for v in expr.values)
    if isinstance(expr, ast.Starred):
        return _refers(expr.value, bound)
    if isinstance(expr, ast.NamedExpr):
        return _refers(expr.value, bound)
    return False


def _bindings(tree):
    """(target, value) of every binding of names in the module: assignments, ``for`` and
    comprehension targets (bound from what they iterate), ``with ... as`` and ``:=``."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign):
            for t in node.targets:
                yield t, node.value
        elif isinstance(node, ast.AugAssign | ast.AnnAssign) and node.value is not None:
            yield node.target, node.value
        elif isinstance(node, ast.NamedExpr):
            yield node.target, node.value
        elif isinstance(node, ast.For | ast.AsyncFor | ast.comprehension):
            yield node.target, node.iter
        elif isinstance(node, ast.With | ast.AsyncWith):
            for item in node.items:
                if item.optional_vars is not None:
                    yield item.optional_vars, item.context_expr


def _bound_names(target):
    """The names a binding target binds: itself, or the names of a tuple or list of targets
    (not the names inside an attribute or item target, which bind nothing)."""
    if isinstance(target, ast.Name):
        return [target.id]
    if isinstance(target, ast.Starred):
        return _bound_names(target.value)
    if isinstance(target, ast.Tuple | ast.List):
        return [n for t in target.elts for n in _bound_names(t)]
    return []


def _aliases(tree, imported: set) -> set:
    """The imported project names and every name bound, directly or through others, from an
    expression that refers to one (:func:`_refers`), to a fixed point; names are not scoped
    (a name bound so anywhere in the file counts everywhere)."""
    bound = set(imported)
    bindings = list(_bindings(tree))
    while True:
        new = {
            name
            for target, value in bindings
            if _refers(value, bound)
            for name in _bound_names(target)
            if name not in bound
        }
        if not new:
            return bound
        bound |= new


def assigned_attributes(source: str, imported: set) -> list[tuple[int, str]]:
    """(line, target) of every attribute set, deleted or setattr()'d on a project object in
    ``source``: on one of the ``imported`` names or on an alias of one (:func:`_aliases`)."""
    tree = ast.parse(source)
    bound = _aliases(tree, imported)
    found = []
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, ast.Assign):
            targets = node.targets
        elif isinstance(node, ast.AugAssign | ast.AnnAssign):
            targets = [node.target]
        elif isinstance(node, ast.Delete):
            targets = node.targets
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in ("setattr", "delattr")
            and node.args
        ):
            targets = [ast.Attribute(value=node.args[0], attr="?")]
        for t in targets:
            for tt in t.elts if isinstance(t, ast.Tuple | ast.List) else [t]:
                if isinstance(tt, ast.Attribute) and _refers(tt.value, bound):
                    found.append((node.lineno, ast.unparse(tt)))
    return found


def test_no_module_assigns_another_modules_attribute():
    """Outside the tests no code sets, deletes or setattr()s an attribute of an imported
    project module or of a name imported from one (a class, a function), directly or through
    an alias (a name bound from one, ``sys.modules[...]``, a loop over a list of them): an
    experiment takes the library's parameters (a training-scenario source, ...) instead of
    replacing its parts.  Third-party configuration hooks (``numba.config.CACHE_DIR``,
    ``threading.excepthook``) are those libraries' documented interfaces and not scanned."""
    found = []
    for path in SCANNED:
        rel = str(path.relative_to(ROOT))
        imported = {local for _, _, _, local in _project_imports(path)}
        found += [
            f"{rel}:{line} {t}" for line, t in assigned_attributes(path.read_text(), imported)
        ]
        if rel in INSTRUMENTS:
            assert any(f.startswith(rel) for f in found), f"{rel} no longer assigns: drop it"
            found = [f for f in found if not f.startswith(rel)]
    assert not found, found


@pytest.mark.parametrize(
    "source",
    [
        "import m\nm.f = 1",
        "from m import C\nsetattr(C, 'step', 1)",
        "from m import C\nk = C\nk.step = 1",
        "import sys\nmod = sys.modules['deploy_env.physics.simulate']\nmod.apply_event = 1",
        "import importlib\nmod = importlib.import_module('deploy_env.envs')\ndel mod.x",
        "from m import A, B\nfor cls in (A, B):\n    cls.x = 1",
        "from m import A\npairs = [(A, 'x')]\nfor cls, name in zip(pairs, pairs):\n"
        "    setattr(cls[0], name, 1)",
        "from m import A\norig = [(c, getattr(c, 'x')) for c in [A]]\n"
        "for c, f in orig:\n    c.x = f",
        "from m import A\nwith A as a:\n    a.x = 1",
    ],
)
def test_assigned_attributes_sees_aliases(source):
    """The rule above finds an assignment through every kind of alias it claims to follow."""
    assert assigned_attributes(source, {"m", "C", "A", "B"}), source


@pytest.mark.parametrize(
    "source",
    [
        "from m import C\nenv = C()\nenv.x = 1",  # an instance, not the class
        "import sys\nmod = sys.modules['numba']\nmod.x = 1",  # not a project module
        "from m import C\nd = {}\nd['k'] = C",  # the dict is the script's own
        "from m import C\nk = C\nobj = k(1)\nobj.x = 1",  # an instance made through an alias
    ],
)
def test_assigned_attributes_leaves_own_objects(source):
    """Instances of project classes and the script's own containers are the script's."""
    assert not assigned_attributes(source, {"m", "C"}), source


# ---- DeploymentBatch's public surface --------------------------------------------------------
def test_deployment_batch_is_used_through_its_declared_surface():
    """Outside deploy_env/envs/batch.py (tests aside) the batch module is imported only for
    its ``__all__`` and a batch is used only through ``DeploymentBatch.SURFACE``, the table of
    its docstring (a batch is a name ``batch``, ``b`` where DeploymentBatch is imported, or an
    attribute ``.batch`` / ``._batch``)."""
    from deploy_env.envs import batch as batch_module
    from deploy_env.envs.batch import DeploymentBatch

    rows = re.findall(r"^    (``.+?)(?:  |$)", DeploymentBatch.__doc__, re.M)  # first column
    named = {m for row in rows for m in re.findall(r"``(\w+)", row)}
    assert named - {"DeploymentBatch"} == set(DeploymentBatch.SURFACE)
    for name in batch_module.__all__:
        assert hasattr(batch_module, name), name
    surface, found = set(DeploymentBatch.SURFACE), []
    for path in SCANNED:
        rel = str(path.relative_to(ROOT))
        if rel == "deploy_env/envs/batch.py":
            continue
        text = path.read_text()
        for node, src, name, _ in _project_imports(path):
            if src == "deploy_env.envs.batch" and name not in (None, *batch_module.__all__):
                found.append(f"{rel}:{node.lineno} imports {name}")
        for node in _batch_attributes(text):
            if node.attr not in surface:
                found.append(f"{rel}:{node.lineno} {ast.unparse(node)}")
    assert not found, found


def _batch_attributes(text: str):
    """The attributes of a batch in a module's source: of a name ``batch``, ``b`` where
    DeploymentBatch is imported, or an attribute ``.batch`` / ``._batch``."""
    for node in ast.walk(ast.parse(text)):
        if not isinstance(node, ast.Attribute):
            continue
        v = node.value
        if (
            isinstance(v, ast.Name)
            and (v.id == "batch" or (v.id == "b" and "DeploymentBatch" in text))
        ) or (isinstance(v, ast.Attribute) and v.attr in ("batch", "_batch")):
            yield node


def test_only_the_episode_loop_steps_a_batch():
    """deploy_env/envs/episodes.py is the one episode loop: no other module (tests aside)
    calls a batch's ``step`` or ``step_first``, so truncation and the end info are the same for
    the environments, the evaluation, the planner and the release option."""
    found = []
    for path in SCANNED:
        rel = str(path.relative_to(ROOT))
        if rel in ("deploy_env/envs/episodes.py", "deploy_env/envs/batch.py"):
            continue
        for node in _batch_attributes(path.read_text()):
            if node.attr in ("step", "step_first"):
                found.append(f"{rel}:{node.lineno} {ast.unparse(node)}")
    assert not found, found


# ---- one command-line toolkit ------------------------------------------------------------------
CHILD_PARSERS = {"scripts/bench_env.py": "its side-by-side child runs on any checkout's public API"}


def test_every_entry_point_uses_the_one_command_line_toolkit():
    """deploy_env/cli.py is the only module that defines a parser class or installs a SIGTERM
    handler (the parser, the one-line errors, the exit codes, the signals); every other command
    builds its parser from it (a child process's private parser aside, declared), and
    deploy_env imports nothing of agents (agents.cliutil builds on deploy_env.cli, never the
    reverse)."""
    found = []
    for path in SCANNED:
        rel = str(path.relative_to(ROOT))
        if rel == "deploy_env/cli.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and any(
                "ArgumentParser" in ast.unparse(b) or ast.unparse(b).endswith("Parser")
                for b in node.bases
            ):
                found.append(f"{rel}:{node.lineno} class {node.name}")
            if isinstance(node, ast.Call):
                call = ast.unparse(node.func)
                if call.endswith("ArgumentParser") and rel not in CHILD_PARSERS:
                    found.append(f"{rel}:{node.lineno} {call}()")
                if call == "signal.signal" and "SIGTERM" in ast.unparse(node.args[0]):
                    found.append(f"{rel}:{node.lineno} a SIGTERM handler")
        if rel.startswith("deploy_env/"):
            for node, src, _, _ in _project_imports(path):
                if src.split(".")[0] == "agents":
                    found.append(f"{rel}:{node.lineno} imports {src}")
    assert not found, found
    from agents import cliutil
    from deploy_env import cli

    assert not hasattr(cliutil, "Parser") and cli.Parser.__module__ == "deploy_env.cli"
