"""scripts/bench_interleaved.py: another checkout imported next to this one, renamed."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from scripts_module import load_script

ROOT = Path(__file__).resolve().parents[1]


def _script():
    return load_script("bench_interleaved")


def test_the_copy_renames_module_names_and_keeps_env_ids(tmp_path):
    tree = tmp_path / "tree"
    (tree / "deploy_env" / "envs").mkdir(parents=True)
    (tree / "deploy_env" / "__init__.py").write_text(
        "import deploy_env\n"
        "from deploy_env.envs.a import B  # deploy_env.envs\n"
        'ENV_ID = "deploy_env/WingDeploy-v2"\n'
        'ENTRY = "deploy_env.envs.a:B"\n'
        "my_deploy_env_x = 1\n"
    )
    (tree / "deploy_env" / "envs" / "a.py").write_text("from deploy_env import ENV_ID\n")
    (tree / "deploy_env" / "__pycache__").mkdir()
    (tree / "deploy_env" / "__pycache__" / "stale.pyc").write_bytes(b"x")
    out = _script().renamed_copy(tree, tmp_path / "dest", "pkg_ref")
    assert out == tmp_path / "dest" / "pkg_ref"
    assert (out / "__init__.py").read_text() == (
        "import pkg_ref\n"
        "from pkg_ref.envs.a import B  # pkg_ref.envs\n"
        'ENV_ID = "deploy_env/WingDeploy-v2"\n'
        'ENTRY = "pkg_ref.envs.a:B"\n'
        "my_deploy_env_x = 1\n"
    )
    assert (out / "envs" / "a.py").read_text() == "from pkg_ref import ENV_ID\n"
    assert not (out / "__pycache__").exists()
    assert (tree / "deploy_env" / "__pycache__" / "stale.pyc").is_file()  # REF untouched


_BOTH = """
import importlib.util, json, sys
from pathlib import Path
import gymnasium as gym
import deploy_env
from deploy_env import AircraftParams
entry = gym.spec(deploy_env.ENV_ID).entry_point
spec = importlib.util.spec_from_file_location("bench_interleaved", sys.argv[2])
script = importlib.util.module_from_spec(spec)
spec.loader.exec_module(script)
deploy_env_ref = script.import_copy(Path(sys.argv[1]) / "deploy_env_ref")
import deploy_env_ref.physics.params
print(json.dumps({
    "same_pack": AircraftParams().pack().tobytes() == deploy_env_ref.AircraftParams().pack().tobytes(),
    "ref_file": deploy_env_ref.physics.params.__file__,
    "entries": [entry, gym.spec(deploy_env_ref.ENV_ID).entry_point],
    "distinct": deploy_env.AircraftParams is not deploy_env_ref.AircraftParams,
}))
"""


def test_this_checkout_renamed_imports_next_to_itself(tmp_path):
    """The renamed copy of this checkout imports in the same process as the package itself
    (in a child process: its registration overrides the env ids), a separate package with
    the same parameters, registering its own entry points."""
    dest = tmp_path / "copy"
    _script().renamed_copy(ROOT, dest)
    done = subprocess.run(
        [sys.executable, "-c", _BOTH, str(dest), str(ROOT / "scripts" / "bench_interleaved.py")],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    got = json.loads(done.stdout.strip().splitlines()[-1])
    assert got["same_pack"] and got["distinct"]
    assert got["ref_file"].startswith(str(dest))
    assert got["entries"] == [
        "deploy_env.envs.wing_deploy:WingDeployEnv",
        "deploy_env_ref.envs.wing_deploy:WingDeployEnv",
    ]


_OVERRIDDEN = """
import importlib.util, sys, warnings
from pathlib import Path
warnings.filterwarnings("ignore", message=".*Overriding environment.*")
spec = importlib.util.spec_from_file_location("bench_interleaved", sys.argv[2])
script = importlib.util.module_from_spec(spec)
spec.loader.exec_module(script)
script.import_copy(Path(sys.argv[1]) / "deploy_env_ref")
try:
    script._version("deploy_env")
except RuntimeError as e:
    print("refused:", e)
"""


def test_a_version_whose_env_id_another_registered_over_is_refused(tmp_path):
    """Once REF's copy registers the same env ids, this version's spec names REF's classes:
    timing it would time REF twice, so the script refuses (and reads this version's spec
    before it imports REF)."""
    dest = tmp_path / "copy"
    _script().renamed_copy(ROOT, dest)
    done = subprocess.run(
        [
            sys.executable,
            "-c",
            _OVERRIDDEN,
            str(dest),
            str(ROOT / "scripts" / "bench_interleaved.py"),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT / "scripts")},  # bench_env, which it imports
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "refused: deploy_env/WingDeploy-v2 is registered to deploy_env_ref.envs" in done.stdout
    order = Path(ROOT / "scripts" / "bench_interleaved.py").read_text()
    assert order.index('now = _version("deploy_env")') < order.index("import_copy(renamed_copy(")
