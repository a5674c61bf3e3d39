"""train.py (agents.training) and agents.policies.learned: save / reload / predict, resume,
flag validation, bad files, the final comparison against the best constant gamma."""

from __future__ import annotations

import csv
import json
import zipfile

import numpy as np
import pytest

from agents.policies.learned import ALGOS, LearnedPolicy, ModelLoadError, load_policy
from agents.scenarios.seeds import SEED_RANGES
from agents.training import callbacks
from agents.training import main as train_main
from agents.training.hyperparams import load_hyperparams, make_model, normalize_kwargs
from agents.training.run import validation_scenarios

# tiny runs: 4 envs x 128 steps = 512 steps per PPO rollout
FAST = [
    "--n-envs",
    "4",
    "--no-final-eval",
    "--no-progress-bar",
    "--quiet",
    "--val-episodes",
    "4",
    "--hyperparams",
    "n_steps:128",
    "batch_size:256",
    "n_epochs:2",
]


def fixed_observations(n=64, seed=3):
    """A fixed batch of observations of the environment along random-action episodes."""
    from deploy_env.envs.sb3 import WingDeploySB3VecEnv

    env = WingDeploySB3VecEnv(num_envs=8)
    env.seed(seed)
    obs = [env.reset()]
    rng = np.random.default_rng(seed)
    while sum(len(o) for o in obs) < n:
        o, _, _, _ = env.step(rng.integers(0, 2, 8))
        obs.append(o)
    return np.concatenate(obs)[:n]


def progress_steps(run_dir):
    with open(run_dir / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return [int(float(r["time/total_timesteps"])) for r in rows if r["time/total_timesteps"]]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "ppo"
    res = train_main(["--timesteps", "1024", "--out", str(out), "--eval-freq", "512", *FAST])
    return out, res


@pytest.mark.slow
def test_save_reload_predicts_identically(trained):
    out, res = trained
    model = res["model"]
    assert res["num_timesteps"] == 1024
    for name in ("model.zip", "vecnormalize.pkl", "config.json", "results.json", "progress.csv"):
        assert (out / name).is_file(), name
    assert (out / "best" / "model.zip").is_file()
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["args"]["algo"] == "ppo" and cfg["hyperparameters"]["n_steps"] == 128
    assert cfg["seeds"]["evaluation_scenarios"][0] == SEED_RANGES["evaluation"][0]
    assert cfg["seeds"]["validation_scenarios"][0] == SEED_RANGES["validation-random-v2"][0]
    assert "torch" in cfg["versions"]
    obs = fixed_observations()
    live = LearnedPolicy(model, model.get_env(), "ppo")
    loaded = load_policy(out)
    a_live, _ = live.predict(obs, deterministic=True)
    a_loaded, state = loaded.predict(obs, deterministic=True)
    assert state is None
    np.testing.assert_array_equal(a_live, a_loaded)
    # the normalization is applied: the same network on raw observations is another function
    np.testing.assert_allclose(loaded.normalize(obs), live.normalize(obs), rtol=0, atol=0)
    assert not np.allclose(loaded.normalize(obs), obs)
    # probabilities, not just argmax, are the same
    import torch

    with torch.no_grad():
        p1 = model.policy.get_distribution(torch.as_tensor(live.normalize(obs))).distribution
        p2 = loaded.model.policy.get_distribution(
            torch.as_tensor(loaded.normalize(obs))
        ).distribution
    np.testing.assert_array_equal(p1.probs.numpy(), p2.probs.numpy())
    # single observations as well as batches
    a0, _ = loaded.predict(obs[0], deterministic=True)
    assert int(a0) == int(a_loaded[0])


@pytest.mark.slow
def test_loaded_policy_runs_in_evaluate(trained):
    from agents.evaluation import evaluate

    out, _ = trained
    recs = evaluate(load_policy(out), validation_scenarios(3))
    assert len(recs) == 3 and all("return" in r for r in recs)


@pytest.mark.slow
def test_recurrent_policy_state_and_reload(tmp_path):
    out = tmp_path / "lstm"
    argv = ["--algo", "ppo_lstm", "--timesteps", "512", "--out", str(out), *FAST]
    res = train_main(argv)
    assert res["num_timesteps"] == 512
    pol = load_policy(out)
    assert pol.recurrent
    obs = fixed_observations(16)
    start = np.ones(16, dtype=bool)
    a1, s1 = pol.predict(obs, state=None, episode_start=start)
    assert isinstance(s1, tuple) and s1[0].shape[1] == 16
    # an episode start resets the LSTM state: the same as starting from None
    a2, s2 = pol.predict(obs, state=s1, episode_start=start)
    np.testing.assert_array_equal(a1, a2)
    np.testing.assert_allclose(s1[0], s2[0])
    live = LearnedPolicy(res["model"], res["model"].get_env(), "ppo_lstm")
    a3, s3 = live.predict(obs, state=None, episode_start=start)
    np.testing.assert_array_equal(a1, a3)
    np.testing.assert_allclose(s1[0], s3[0], rtol=0, atol=0)


@pytest.mark.slow
def test_resume_continues_step_count_and_log(tmp_path):
    out = tmp_path / "resume"
    first = train_main(["--timesteps", "2048", "--out", str(out), "--eval-freq", "1024", *FAST])
    assert first["num_timesteps"] == 2048
    steps1 = progress_steps(out)
    assert steps1[-1] == 2048
    resume = ["--resume", "--timesteps", "4096", "--out", str(out), "--quiet", "--no-final-eval"]
    second = train_main(resume)
    assert second["num_timesteps"] == second["model"].num_timesteps == 4096
    steps2 = progress_steps(out)
    assert steps2[: len(steps1)] == steps1  # the first run's log is kept
    assert steps2[-1] == 4096
    assert sorted(steps2) == steps2  # in order (the final validation adds a row at 4096)
    assert set(steps2) == set(range(512, 4097, 512))
    latest = json.loads((out / "checkpoints" / "latest.json").read_text())
    assert latest["num_timesteps"] == 4096
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["args"]["timesteps"] == 4096 and len(cfg["resumed"]) == 1


@pytest.mark.slow
def test_resume_after_interruption(tmp_path, monkeypatch):
    out = tmp_path / "crash"
    argv = ["--timesteps", "3072", "--out", str(out), "--checkpoint-freq", "1024", *FAST]
    original = callbacks.Run.on_rollout_start

    def crash(self, model):
        original(self, model)
        if model.num_timesteps >= 2560:
            raise KeyboardInterrupt

    monkeypatch.setattr(callbacks.Run, "on_rollout_start", crash)
    with pytest.raises(SystemExit) as e:
        train_main(argv)
    assert e.value.code == 130
    assert progress_steps(out)[-1] == 2560  # logged past the last checkpoint (2048)
    monkeypatch.setattr(callbacks.Run, "on_rollout_start", original)
    latest = json.loads((out / "checkpoints" / "latest.json").read_text())["path"]
    before = json.loads((out / "checkpoints" / latest / "checkpoint.json").read_text())
    res = train_main(["--resume", "--out", str(out), "--no-final-eval", "--quiet"])  # to 3072
    assert res["num_timesteps"] == 3072
    # the records count the first process's training CPU up to the checkpoint, too
    assert before["train_cpu_seconds"] > 0.0
    assert res["resumed_cpu_seconds"] == before["train_cpu_seconds"]
    assert res["train_cpu_seconds"] > before["train_cpu_seconds"]
    assert res["total_cpu_seconds"] >= res["train_cpu_seconds"]
    steps = progress_steps(out)  # 2560 once: the rows past the checkpoint were dropped
    assert sorted(steps) == steps and set(steps) == {512, 1024, 1536, 2048, 2560, 3072}
    assert steps.count(2560) == 1


@pytest.mark.parametrize(
    "flags, words",
    [
        (["--timesteps", "0"], ["--timesteps", "[1, 1000000000]"]),
        (["--timesteps", "12.5"], ["--timesteps", "integer"]),
        (["--n-envs", "5000"], ["--n-envs", "[1, 4096]"]),
        (["--n-envs", "0"], ["--n-envs", "[1, 4096]"]),
        (["--seed", "-1"], ["--seed", "[0, 100000000]"]),
        (["--eval-episodes", "0"], ["--eval-episodes", "[1,"]),
        (["--algo", "sac"], ["--algo", "ppo", "qrdqn"]),
        (["--oracle-step", "0"], ["--oracle-step", "(0, 120]"]),
        (["--hyperparams", "n_steps=64"], ["--hyperparams", "KEY:VALUE"]),
        (["--resume", "--out", "/nonexistent/run"], ["--resume", "/nonexistent/run"]),
    ],
)
def test_bad_flags_are_refused(flags, words, capsys):
    with pytest.raises(SystemExit) as e:
        train_main(flags)
    assert e.value.code == 2
    err = capsys.readouterr().err
    for w in words:
        assert w in err, (w, err)


@pytest.mark.slow
def test_existing_run_is_not_overwritten(trained, capsys):
    out, _ = trained
    with pytest.raises(SystemExit):
        train_main(["--out", str(out), "--timesteps", "512"])
    assert "--resume" in capsys.readouterr().err


@pytest.mark.slow
def test_resume_refuses_changed_settings(trained, capsys):
    out, _ = trained
    with pytest.raises(SystemExit):
        train_main(["--resume", "--out", str(out), "--n-envs", "8"])
    assert "--n-envs" in capsys.readouterr().err


@pytest.mark.slow
def test_variant_trains_validates_and_evaluates_on_its_winds(tmp_path, capsys, monkeypatch):
    """--variant gusty: the training envs get the variant's winds, validation and the held-out
    comparison its scenarios (validation-gusty-v2's seeds, the evaluation seeds), config.json
    its id; a resumed run keeps its variant."""
    from agents.scenarios import load_scenarios
    from agents.training import run as run_mod
    from deploy_env.envs.variants import VARIANTS

    seen = {}
    real_train_env = run_mod.make_train_env

    def spy(n_envs, hp, env_kwargs, vecnorm_path=None, source=None):
        seen["train"] = env_kwargs
        return real_train_env(n_envs, hp, env_kwargs, vecnorm_path, source)

    monkeypatch.setattr(run_mod, "make_train_env", spy)
    out = tmp_path / "gusty"
    argv = ["--variant", "gusty", "--timesteps", "512", "--out", str(out), *FAST]
    train_main([a for a in argv if a != "--no-final-eval"] + ["--eval-episodes", "2"])
    assert seen["train"]["wind"]["gust"] and seen["train"]["wind"]["turbulence"]
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["env_id"] == VARIANTS["WingDeployGusty"].id and cfg["args"]["variant"] == "gusty"
    assert cfg["train_env_kwargs"] == json.loads(json.dumps(seen["train"]))
    assert cfg["seeds"]["validation_scenarios"][0] == SEED_RANGES["validation-gusty-v2"][0]
    assert run_mod.validation_scenarios(4, "gusty") == load_scenarios("validation-gusty-v2")[:4]
    held_out = run_mod.evaluation_scenarios(2, "gusty")
    assert [s["seed"] for s in held_out] == [SEED_RANGES["evaluation"][0] + k for k in (0, 1)]
    assert all(s["gust"] is not None for s in held_out)
    assert "held-out evaluation on deploy_env/WingDeployGusty-v2" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        train_main(["--resume", "--out", str(out), "--variant", "strong"])
    assert "--variant 'strong' differs from the run's 'gusty'" in capsys.readouterr().err


@pytest.mark.slow
def test_note_variant_trains_validates_and_compares_on_its_aircraft(tmp_path, capsys, monkeypatch):
    """--variant note: the training envs, the validation and the final comparison all run on
    the variant's aircraft (no leeward wake), its scenarios from validation-note-v2's seeds."""
    from agents.training import run as run_mod
    from deploy_env.envs.config import make_config

    seen = {}
    real_train_env, real_best = run_mod.make_train_env, run_mod.best_constant

    def spy_train(n_envs, hp, env_kwargs, vecnorm_path=None, source=None):
        seen["train"] = env_kwargs
        return real_train_env(n_envs, hp, env_kwargs, vecnorm_path, source)

    def spy_best(scenarios, env_kwargs=None, **kw):
        seen["best"] = env_kwargs
        return real_best(scenarios, env_kwargs, **kw)

    monkeypatch.setattr(run_mod, "make_train_env", spy_train)
    monkeypatch.setattr(run_mod, "best_constant", spy_best)
    out = tmp_path / "note"
    argv = ["--variant", "note", "--timesteps", "512", "--out", str(out), *FAST]
    train_main([a for a in argv if a != "--no-final-eval"] + ["--eval-episodes", "2"])
    note = {"variant": "WingDeployNote"}
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["env_id"] == "deploy_env/WingDeployNote-v2" and cfg["env_kwargs"] == note
    assert seen["best"] == note and seen["train"]["variant"] == "WingDeployNote"
    assert make_config(**seen["train"]).params.crossflow_wake_velocity_ratio == 1.0
    assert cfg["seeds"]["validation_scenarios"][0] == SEED_RANGES["validation-note-v2"][0]
    assert "held-out evaluation on deploy_env/WingDeployNote-v2" in capsys.readouterr().out


@pytest.mark.slow
def test_yaml_observation_is_the_evaluated_one_and_the_reward_trains_only(tmp_path, capsys):
    """env_kwargs: the observation set (the model's input) also applies to the validation and
    the final comparison; a reward weight shapes the training only (the task scored stays the
    variant's).  Before, an avionics model was validated on the sensors set and failed."""
    import yaml

    from agents.training.hyperparams import HYPERPARAMS_DIR
    from deploy_env.envs.observation import observation_set_of_size

    hp = yaml.safe_load((HYPERPARAMS_DIR / "ppo.yml").read_text())
    key = next(iter(hp))
    hp[key]["env_kwargs"] = {"observation": "avionics", "reward_weights": {"failure_penalty": 30}}
    conf = tmp_path / "ppo_avionics.yml"
    conf.write_text(yaml.safe_dump(hp))
    out = tmp_path / "avionics"
    argv = ["--conf-file", str(conf), "--timesteps", "512", "--out", str(out), *FAST]
    argv.remove("--no-final-eval")
    res = train_main([*argv, "--eval-episodes", "2", "--oracle-step", "60"])
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["env_kwargs"] == {"observation": "avionics"}
    assert cfg["train_env_kwargs"]["reward_weights"] == {"failure_penalty": 30}
    for d in (out, out / "best"):
        assert observation_set_of_size(load_policy(d).observation_shape[0]) == "avionics"
    # the constant and the oracle are scored with the task's own reward: the same records
    # as a comparison with the default reward weights
    from agents.evaluation import evaluate
    from agents.policies.fixed_gamma import FixedGamma
    from agents.training.run import evaluation_scenarios

    g = res["best_constant"]["gamma_deg"]
    ref = evaluate(FixedGamma(g), evaluation_scenarios(2), {"observation": "avionics"})
    row = next(r for r in res["table"] if r["kind"] == "reference")
    assert row["return"] == pytest.approx(np.mean([r["return"] for r in ref]), abs=1e-12)


@pytest.mark.slow
def test_corrupt_and_missing_model_files(trained, tmp_path):
    out, _ = trained
    with pytest.raises(FileNotFoundError, match="model file .*nothere.*not found"):
        load_policy(tmp_path / "nothere.zip")
    with pytest.raises(FileNotFoundError, match="run directory"):
        load_policy(tmp_path / "nothere")
    bad = tmp_path / "garbage"
    bad.mkdir()
    (bad / "model.zip").write_bytes(b"this is not a model")
    with pytest.raises(ModelLoadError, match=r"garbage/model.zip is corrupt: not a zip"):
        load_policy(bad, algo="ppo")
    cut = tmp_path / "truncated"
    cut.mkdir()
    data = (out / "model.zip").read_bytes()
    (cut / "model.zip").write_bytes(data[: len(data) // 2])
    with pytest.raises(ModelLoadError, match=r"truncated/model.zip is corrupt"):
        load_policy(cut, algo="ppo")
    other = tmp_path / "not_sb3"
    other.mkdir()
    with zipfile.ZipFile(other / "model.zip", "w") as zf:
        zf.writestr("hello.txt", "hi")
    with pytest.raises(
        ModelLoadError, match=r"not_sb3/model.zip is corrupt or not an SB3 model archive"
    ):
        load_policy(other, algo="ppo")
    with pytest.raises(ModelLoadError, match=r"model.zip cannot be loaded as dqn"):
        load_policy(out, algo="dqn")
    with pytest.raises(ModelLoadError, match=r"shape \(13,\).*\(27,\)"):
        load_policy(out, env_kwargs={"observation": "privileged"})
    vn = tmp_path / "badnorm"
    vn.mkdir()
    (vn / "model.zip").write_bytes(data)
    (vn / "vecnormalize.pkl").write_bytes(b"\x80\x04garbage")
    with pytest.raises(ModelLoadError, match=r"badnorm/vecnormalize.pkl is corrupt"):
        load_policy(vn, algo="ppo")


@pytest.mark.parametrize("algo", ALGOS)
def test_hyperparameter_files_build_models(algo):
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from deploy_env.envs.sb3 import WingDeploySB3VecEnv

    hp = load_hyperparams(algo)
    assert {"n_envs", "n_timesteps", "policy"} <= set(hp)
    nk = normalize_kwargs(hp)
    assert nk is not None and nk["norm_reward"] is False
    venv = VecNormalize(VecMonitor(WingDeploySB3VecEnv(num_envs=8)), **nk)
    hp = dict(hp, n_envs=8)
    if algo in ("dqn", "qrdqn"):
        hp["buffer_size"] = 1000
    model = make_model(algo, venv, hp, seed=0)
    assert model.observation_space.shape == (13,)


@pytest.mark.slow
def test_final_comparison_table(tmp_path, capsys):
    out = tmp_path / "table"
    argv = ["--timesteps", "512", "--out", str(out), *FAST]
    argv.remove("--no-final-eval")
    extra = ["--eval-episodes", "3", "--oracle-step", "40", "--extra-gammas", "0,90"]
    res = train_main([*argv, *extra])
    names = [r["policy"] for r in res["table"]]
    g = res["best_constant"]["gamma_deg"]
    assert names == ["ppo (final)", "ppo (best)", f"best constant {g:g}", "fixed:0", "fixed:90"] + [
        "oracle:40deg"
    ]
    # the best constant is chosen on the validation scenarios (4 here), by the one rule
    from agents.policies.search.oracle import best_constant

    assert res["best_constant"] == {
        k: v
        for k, v in best_constant(validation_scenarios(4)).items()
        if k not in ("grid", "returns")
    }
    saved = json.loads((out / "results.json").read_text())
    assert [r["policy"] for r in saved["table"]] == names
    row = saved["table"][0]
    assert row["episodes"] == 3 and len(row["success_ci95"]) == 2
    lo, hi = row["paired"]["ci95"]
    assert lo <= row["paired"]["return_difference"] <= hi
    ref = saved["table"][2]
    assert row["paired"]["return_difference"] == pytest.approx(row["return"] - ref["return"])
    assert row["paired"]["verdict"] in ("wins", "loses", "no difference")
    sd = row["paired"]["success_difference"]
    assert sd == pytest.approx(row["success_rate"] - ref["success_rate"])
    assert row["paired"]["success_ci95"][0] <= sd <= row["paired"]["success_ci95"][1]
    printed = capsys.readouterr().out
    assert "success [95% CI]" in printed and "Δ return vs best constant" in printed
