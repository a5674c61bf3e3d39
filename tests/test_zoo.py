"""RL Baselines3 Zoo with the default hyperparameters (``agents/hyperparams/ppo_zoo.py``).

The YAML ``ppo.yml`` names the project's classes, which the Zoo cannot evaluate; ``ppo_zoo.py``
gives the Zoo the same values with the classes themselves and makes its normalization the
mirror-symmetric one (:mod:`agents.training.zoo`).  The end-to-end test runs
``rl_zoo3.train`` and ``rl_zoo3.enjoy`` for a few hundred steps when the Zoo is installed
(``pip install ".[agents,zoo]"``).
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import types
from pathlib import Path

import pytest

from agents.policies.mirror import MirrorInvariant, MirrorVecNormalize
from agents.training import zoo
from agents.training.hyperparams import (
    load_hyperparams,
    mirror_normalization,
    normalize_kwargs,
    resolve_policy_kwargs,
)
from deploy_env.envs.variants import ENV_ID, VARIANTS

ROOT = Path(__file__).resolve().parents[1]
ZOO_CONF = ROOT / "agents" / "hyperparams" / "ppo_zoo.py"


def test_zoo_hyperparams_are_train_pys_defaults_with_the_classes():
    yml = load_hyperparams("ppo")
    hp = zoo.zoo_hyperparams("ppo")
    assert mirror_normalization(yml)  # the defaults are the mirror-symmetric ones
    assert hp["policy_kwargs"] == resolve_policy_kwargs(yml["policy_kwargs"])
    assert hp["policy_kwargs"]["features_extractor_class"] is MirrorInvariant
    assert hp["normalize"] == normalize_kwargs(yml) and "mirror" not in hp["normalize"]
    assert {k: v for k, v in hp.items() if k not in ("policy_kwargs", "normalize")} == {
        k: v for k, v in yml.items() if k not in ("policy_kwargs", "normalize")
    }
    plain = zoo.zoo_hyperparams("ppo", ROOT / "agents" / "hyperparams" / "ppo_plain.yml")
    assert plain["policy_kwargs"] == {"net_arch": [64, 64]}


def test_the_python_conf_loads_as_the_zoo_loads_it(monkeypatch):
    """The Zoo ``exec``s the file in empty globals and takes ``hyperparams[env id]``."""
    monkeypatch.delitem(sys.modules, zoo.ZOO_MODULE, raising=False)
    scope: dict = {}
    exec(ZOO_CONF.read_text(), scope)
    assert set(scope["hyperparams"]) == {v.id for v in VARIANTS.values()}
    assert scope["hyperparams"][ENV_ID] == zoo.zoo_hyperparams("ppo")


def test_mirror_normalization_is_installed_into_the_zoo(monkeypatch):
    from stable_baselines3.common.vec_env import VecNormalize

    monkeypatch.delitem(sys.modules, zoo.ZOO_MODULE, raising=False)
    assert zoo.install_mirror_normalization() is False  # no Zoo running: nothing touched
    fake = types.ModuleType(zoo.ZOO_MODULE)
    fake.VecNormalize = VecNormalize
    monkeypatch.setitem(sys.modules, zoo.ZOO_MODULE, fake)
    zoo.zoo_config("ppo")
    assert fake.VecNormalize is MirrorVecNormalize
    del fake.VecNormalize
    with pytest.raises(RuntimeError, match="cannot be installed"):
        zoo.install_mirror_normalization()


def _zoo(tmp_path, script: str, *args: str) -> str:
    """``python -m rl_zoo3.<script>`` on the default task in ``tmp_path``; its stdout."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    argv = ["--algo", "ppo", "--env", ENV_ID, "--gym-packages", "deploy_env", "-f", "logs"]
    run = subprocess.run(
        [sys.executable, "-m", f"rl_zoo3.{script}", *argv, *args],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-3000:]
    return run.stdout


@pytest.mark.slow
def test_zoo_trains_and_enjoys_the_default_ppo(tmp_path):
    pytest.importorskip("rl_zoo3", reason="rl_zoo3 not installed (pip install '.[agents,zoo]')")
    pytest.importorskip("requests", reason="rl_zoo3.enjoy imports requests")
    from stable_baselines3 import PPO

    assert "Normalization activated" in _zoo(tmp_path, "train", "-conf", str(ZOO_CONF), "-n", "300")
    (exp,) = (tmp_path / "logs" / "ppo").iterdir()
    name = ENV_ID.replace("/", "-")
    with open(exp / name / "vecnormalize.pkl", "rb") as f:
        assert type(pickle.load(f)) is MirrorVecNormalize
    model = PPO.load(exp / f"{name}.zip", device="cpu")
    assert isinstance(model.policy.features_extractor, MirrorInvariant)
    assert model.num_timesteps >= 300

    out = _zoo(tmp_path, "enjoy", "--no-render", "-n", "300")
    assert "Loading running average" in out and "Mean reward" in out
