"""scripts/profile_training.py: the environment's share of a (tiny) training run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from scripts_module import load_script
from test_train import FAST

from deploy_env.envs.batch import DeploymentBatch
from deploy_env.envs.sb3 import WingDeploySB3VecEnv

ROOT = Path(__file__).resolve().parents[1]
# train.py's tiny runs (4 envs x 128 steps), 512 steps with validations every 256
TINY = ["--timesteps", "512", "--eval-freq", "256", *FAST]


def _script():
    return load_script("profile_training")


@pytest.mark.slow
def test_profile_counts_the_environment_calls_of_training_and_validation(tmp_path):
    originals = {n: getattr(DeploymentBatch, n) for n in ("step", "reset_one", "observe")}
    vec_originals = {n: getattr(WingDeploySB3VecEnv, n) for n in ("step_wait", "reset")}
    out = tmp_path / "profile.json"
    assert _script().main(["--profile-out", str(out), "--out", str(tmp_path / "run"), *TINY]) == 0
    doc = json.loads(out.read_text())
    # 512 steps of 4 envs: 128 training steps, plus the validations' steps of their own batch
    calls = doc["env_calls"]
    assert doc["timesteps"] == 512
    assert calls["step"]["calls"] > 128
    assert calls["reset_one"]["calls"] >= 4 + 4  # the training envs and the validation scenarios
    assert 0.0 < doc["env_in_training_s"] < doc["train_s"] <= doc["wall_s"]
    assert doc["env_share_of_training"] == pytest.approx(doc["env_in_training_s"] / doc["train_s"])
    # the whole environment: the training VecEnv's calls (the core's inside them) and the
    # core's calls from the validations; more than the core, less than the training
    vec = doc["vecenv_calls"]
    assert vec["step_wait"]["calls"] == 128 and vec["reset"]["calls"] >= 1
    assert doc["env_in_training_s"] < doc["whole_env_in_training_s"] < doc["train_s"]
    assert vec["step_wait"]["seconds"] + vec["reset"]["seconds"] <= doc["whole_env_in_training_s"]
    assert doc["whole_env_share_of_training"] == pytest.approx(
        doc["whole_env_in_training_s"] / doc["train_s"]
    )
    # the kernels were loaded before the timing: not counted as the environment's time
    assert doc["warm_up_s"] > 0.0
    # the timing wrappers are gone once the run is over
    assert {n: getattr(DeploymentBatch, n) for n in originals} == originals
    assert {n: getattr(WingDeploySB3VecEnv, n) for n in vec_originals} == vec_originals


@pytest.mark.parametrize(
    "where, message",
    [
        ("run/results.json", "lies inside the run directory --out"),
        ("run", "lies inside the run directory --out"),
        ("adir", "is a directory"),
    ],
)
def test_a_profile_output_in_the_run_or_on_a_directory_is_refused_before_anything(
    tmp_path, capsys, where, message
):
    (tmp_path / "adir").mkdir()
    argv = ["--profile-out", str(tmp_path / where), "--out", str(tmp_path / "run"), *TINY]
    with pytest.raises(SystemExit) as e:
        _script().main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("scripts/profile_training.py: error: --profile-out") and message in err
    assert "\n" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["adir"]  # nothing written


def test_train_arguments_are_refused_as_train_py_refuses_them(tmp_path, capsys):
    out = tmp_path / "profile.json"
    with pytest.raises(SystemExit) as e:
        _script().main(["--profile-out", str(out), "--timesteps", "0"])
    assert e.value.code == 2
    assert "--timesteps must be an integer" in capsys.readouterr().err
    assert not out.exists()
