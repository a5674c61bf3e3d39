"""agents.policies.mirror: the mirror-invariant policy and its symmetric normalization.

The invariance is exact (bit for bit), so the tests compare with ``array_equal``: the
normalization commutes with the mirror map, the features and therefore the action distribution
and the value are equal on an observation and on its mirror image, and in the environment a
trained model takes the same actions in a sidewind and in the mirrored one."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from gymnasium import spaces

from agents.evaluation import evaluate
from agents.policies.learned import load_policy
from agents.policies.mirror import MirrorInvariant, MirrorVecNormalize, mirror_map_of
from agents.training import main as train_main
from agents.training.hyperparams import (
    HYPERPARAMS_DIR,
    check_hyperparams,
    check_mirror_invariance,
    load_hyperparams,
    mirror_normalization,
)
from deploy_env.envs.observation import OBSERVATION_SETS

CONF = HYPERPARAMS_DIR / "ppo.yml"  # train.py's default agent is mirror-invariant


def box(n):
    return spaces.Box(-10.0, 10.0, (n,), np.float32)


@pytest.mark.parametrize("observation", list(OBSERVATION_SETS))
def test_symmetric_statistics_commute_with_the_mirror(observation):
    """Raw statistics that are not symmetric (as after a finite run): the normalization of the
    mirror image is the mirror image of the normalization, to the bit."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from deploy_env.envs.wing_deploy import WingDeployEnv

    venv = MirrorVecNormalize(DummyVecEnv([lambda: WingDeployEnv(observation=observation)]))
    n = venv.observation_space.shape[0]
    rng = np.random.default_rng(1)
    venv.obs_rms.mean = rng.normal(size=n)
    venv.obs_rms.var = rng.uniform(0.1, 3.0, size=n)
    index, sign = mirror_map_of(venv.observation_space)
    x = rng.normal(scale=3.0, size=(500, n)).astype(np.float32)
    z, zm = venv.normalize_obs(x), venv.normalize_obs(x[:, index] * sign)
    assert np.array_equal(zm, z[:, index] * sign)
    # and the plain VecNormalize with the same statistics does not commute (the check bites)
    from stable_baselines3.common.vec_env import VecNormalize

    plain = VecNormalize(DummyVecEnv([lambda: WingDeployEnv(observation=observation)]))
    plain.obs_rms = venv.obs_rms
    assert not np.allclose(
        plain.normalize_obs(x[:, index] * sign), plain.normalize_obs(x)[:, index] * sign
    )


@pytest.mark.parametrize("observation", list(OBSERVATION_SETS))
def test_features_are_invariant_and_not_trivial(observation):
    n = len(OBSERVATION_SETS[observation])
    torch.manual_seed(0)
    f = MirrorInvariant(box(n), features_dim=32)
    index, sign = mirror_map_of(box(n))
    z = torch.randn(256, n)
    zm = z[:, torch.as_tensor(index)] * torch.as_tensor(sign)
    assert torch.equal(f(z), f(zm))
    assert f(z).shape == (256, 32) and f(z).std(dim=0).min() > 1e-3  # features vary with z
    # not invariant to what is not a symmetry: negating the pitch rate changes the features
    zp = z.clone()
    zp[:, 5] = -zp[:, 5]
    assert not torch.allclose(f(z), f(zp))


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="observation size must be one of"):
        MirrorInvariant(box(14))
    with pytest.raises(ValueError, match="flat observation"):
        MirrorInvariant(spaces.Box(-1.0, 1.0, (2, 13), np.float32))
    for bad in (0, -3, 2.5, True):
        with pytest.raises(ValueError, match=r"features_dim must be an integer in \[1, inf\)"):
            MirrorInvariant(box(13), features_dim=bad)
    hp = load_hyperparams("ppo", CONF)
    check_hyperparams("ppo", hp, "ppo.yml")  # the shipped file passes
    check_mirror_invariance(hp, "ppo.yml")
    plain = dict(hp, normalize="{'norm_obs': True, 'norm_reward': False}")
    with pytest.raises(ValueError, match="x.yml: .*needs normalize's 'mirror': True"):
        check_mirror_invariance(plain, "x.yml")
    with pytest.raises(ValueError, match="x.yml normalize 'mirror' must be"):
        check_hyperparams("ppo", dict(hp, normalize="{'mirror': 'yes'}"), "x.yml")
    check_mirror_invariance(dict(hp, normalize=False), "x.yml")  # unnormalized: exact anyway
    # normalize_kwargs' mirror is honoured (it overrides normalize's, as VecNormalize's keys do)
    check_mirror_invariance(dict(plain, normalize_kwargs={"mirror": True}), "x.yml")
    assert mirror_normalization(dict(plain, normalize_kwargs={"mirror": True}))
    assert not mirror_normalization(dict(hp, normalize_kwargs={"mirror": False}))
    with pytest.raises(ValueError, match="needs normalize's 'mirror': True"):
        check_mirror_invariance(dict(hp, normalize_kwargs={"mirror": False}), "x.yml")
    with pytest.raises(ValueError, match="x.yml normalize 'mirror' must be"):
        check_hyperparams("ppo", dict(hp, normalize_kwargs={"mirror": 2}), "x.yml")


@pytest.fixture(scope="module")
def mirror_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("mirror") / "ppo"
    argv = ["--conf-file", str(CONF), "--timesteps", "1024", "--n-envs", "4", "--out", str(out)]
    argv += ["--no-final-eval", "--no-progress-bar", "--quiet", "--val-episodes", "4"]
    argv += ["--hyperparams", "n_steps:128", "batch_size:256", "n_epochs:2"]
    train_main(argv)
    return out


@pytest.mark.slow
def test_trained_model_acts_alike_in_mirrored_winds(mirror_run):
    """After training, saved and reloaded: the same action probabilities and values on mirror
    images, and the same actions along a deployment and its mirror (locks exchanged)."""
    policy = load_policy(mirror_run)
    assert isinstance(policy.vecnorm, MirrorVecNormalize)
    assert not np.allclose(
        policy.vecnorm.obs_rms.mean[[0, 2]], policy.vecnorm.obs_rms.mean[[1, 3]], rtol=0, atol=1e-12
    )
    index, sign = mirror_map_of(policy.model.observation_space)
    rng = np.random.default_rng(2)
    x = rng.normal(size=(300, 13)).astype(np.float32)
    z = torch.as_tensor(policy.normalize(x))
    zm = torch.as_tensor(policy.normalize(x[:, index] * sign))
    pol = policy.model.policy
    with torch.no_grad():
        assert torch.equal(
            pol.get_distribution(z).distribution.probs, pol.get_distribution(zm).distribution.probs
        )
        assert torch.equal(pol.predict_values(z), pol.predict_values(zm))
    winds = [(-3.0, 14.0), (5.0, 9.0), (0.0, 16.5)]
    scen = [{"seed": 7 + k, "wind": [b, s, 0.0]} for k, (b, s) in enumerate(winds)]
    mirrored = [{"seed": 7 + k, "wind": [b, -s, 0.0]} for k, (b, s) in enumerate(winds)]
    a, b = evaluate(policy, scen), evaluate(policy, mirrored)
    for ra, rb in zip(a, b, strict=True):
        assert ra["length"] == rb["length"] and ra["release_deg"] == pytest.approx(
            rb["release_deg"], abs=1e-9
        )
        assert ra["t_B"] == pytest.approx(rb["t_C"], abs=1e-9)
        assert ra["return"] == pytest.approx(rb["return"], abs=1e-9)
    cfg = json.loads((mirror_run / "config.json").read_text())
    assert "MirrorInvariant" in cfg["hyperparameters"]["policy_kwargs"]


def test_train_py_refuses_a_mirror_policy_on_plain_statistics(tmp_path, capsys):
    argv = ["--out", str(tmp_path / "x"), "--timesteps", "512", "--no-final-eval"]
    argv += ["--hyperparams", "normalize:{'norm_obs': True, 'norm_reward': False}"]
    with pytest.raises(SystemExit) as err:
        train_main(argv)
    assert err.value.code == 2
    assert "needs normalize's 'mirror': True" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
