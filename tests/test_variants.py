"""The registered task variants: each id makes the env with its own wind distribution, the
shipped scenario families draw from the same distributions, and nothing else differs but the
note variant's parameter changes (tests/test_note_variant.py)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import deploy_env  # noqa: F401  (registers the ids)
from agents.scenarios.sets import FAMILIES
from deploy_env.envs.variants import DEFAULT_WIND, ENV_ID, VARIANTS
from deploy_env.wind.distribution import WindDistribution

FAMILY_OF = {
    "WingDeploy": "random",
    "WingDeployStrong": "strong",
    "WingDeployGusty": "gusty",
    "WingDeployNote": "note",
}


def test_default_id_and_winds():
    assert ENV_ID == "deploy_env/WingDeploy-v2"
    assert deploy_env.ENV_ID == ENV_ID
    assert WindDistribution() == DEFAULT_WIND
    assert DEFAULT_WIND.backwind == (-15.0, 15.0) and DEFAULT_WIND.sidewind == (-18.0, 18.0)


@pytest.mark.parametrize("name", list(VARIANTS))
def test_variant_makes_its_wind(name):
    v = VARIANTS[name]
    env = gym.make(v.id)
    assert env.unwrapped.config.wind == v.wind
    env.close()
    venv = gym.make_vec(v.id, num_envs=2, vectorization_mode="vector_entry_point")
    assert venv.unwrapped.config.wind == v.wind
    venv.close()


@pytest.mark.parametrize("name", list(VARIANTS))
def test_family_draws_the_variants_winds(name):
    assert FAMILIES[FAMILY_OF[name]].distribution() == VARIANTS[name].wind


def test_variants_differ_only_in_wind():
    a = gym.make(VARIANTS["WingDeploy"].id).unwrapped.config
    b = gym.make(VARIANTS["WingDeployStrong"].id).unwrapped.config
    assert a.wind != b.wind
    assert a.params == b.params and a.deadline == b.deadline and a.reward == b.reward


def test_variant_reset_draws_from_its_distribution():
    """A seeded reset of the strong variant draws the strong distribution's wind."""
    env = gym.make(VARIANTS["WingDeployStrong"].id)
    winds = []
    for seed in range(200):
        _, info = env.reset(seed=seed)
        winds.append(info["scenario"]["wind"])
    w = np.array(winds)
    assert np.abs(w[:, 1]).max() > 18.0  # beyond the default's sidewind
    assert np.abs(w[:, 1]).max() <= 25.0 and np.abs(w[:, 0]).max() <= 18.0


def test_old_version_is_refused_by_name():
    with pytest.raises(gym.error.Error, match="v1|v2|deprecated|not found|doesn't exist"):
        gym.make("deploy_env/WingDeploy-v1")
