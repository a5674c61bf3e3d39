"""WingDeploySB3VecEnv: a stable-baselines3 VecEnv over the batched deployment.

Checked against SB3's own DummyVecEnv of N ``gym.make`` environments (seeded the same way by
``seed()``): observations, rewards, dones and infos, ``terminal_observation`` and
``TimeLimit.truncated``, bit for bit over several episodes; then the VecEnv interface
(``get_attr``/``env_method``/...), bad input, and a tiny PPO run on it.
"""

from __future__ import annotations

import math
import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv, VecCheckNan, VecEnv, VecMonitor
from test_env import CONFIGS, ENV_ID, FINAL_KEYS

import deploy_env  # noqa: F401  (registers the environment)
from agents.training.callbacks import silent_logger
from deploy_env.envs.sb3 import WingDeploySB3VecEnv
from deploy_env.envs.wing_deploy import WingDeployEnv

ALL = CONFIGS["all"]


def make_reference(n, max_episode_steps=None, **kwargs):
    return DummyVecEnv(
        [lambda: gym.make(ENV_ID, max_episode_steps=max_episode_steps, **kwargs)] * n
    )


def same_value(a, b, path):
    """Exact equality of info values (numpy scalars and Python scalars compare alike)."""
    if isinstance(a, dict) or isinstance(b, dict):
        assert isinstance(a, dict) and isinstance(b, dict), f"{path}: {a!r} vs {b!r}"
        assert sorted(a) == sorted(b), f"{path}: {sorted(a)} vs {sorted(b)}"
        for k in a:
            same_value(a[k], b[k], f"{path}[{k!r}]")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape and a.tobytes() == b.astype(a.dtype).tobytes(), (
            f"{path}: {a!r} vs {b!r}"
        )
    elif a is None or b is None or isinstance(a, str) or isinstance(b, str):
        assert a == b, f"{path}: {a!r} vs {b!r}"
    else:
        assert float(a) == float(b), f"{path}: {a!r} vs {b!r}"
        assert isinstance(a, bool | np.bool_) == isinstance(b, bool | np.bool_), path


def compare_infos(ref_infos, nat_infos, dones):
    for i, (r, x) in enumerate(zip(ref_infos, nat_infos, strict=True)):
        r = dict(r)
        x = dict(x)
        if not dones[i]:
            # DummyVecEnv writes TimeLimit.truncated = False on every step; only done matters
            assert not r.pop("TimeLimit.truncated", False)
            assert not x.pop("TimeLimit.truncated", False)
        else:
            assert "terminal_observation" in x and "TimeLimit.truncated" in x
            assert type(x["TimeLimit.truncated"]) is bool
            for k in FINAL_KEYS:
                assert k in x or x["TimeLimit.truncated"], k
            if x["TimeLimit.truncated"]:
                # cut by the time limit: the single env has no end info; the batch does
                extra = set(x) - set(r)
                assert extra <= set(FINAL_KEYS), extra
                for k in extra:
                    del x[k]
        for k in ("time", "roll_deg", "transmission_engaged"):  # Python scalars, as the env's
            assert type(x[k]) is type(r[k]), (k, type(x[k]), type(r[k]))
        same_value(r, x, f"infos[{i}]")


def compare_reset_infos(ref, nat):
    """``reset_infos``: each sub-env's last reset info, as DummyVecEnv keeps it."""
    assert len(nat.reset_infos) == len(ref.reset_infos)
    for i, (r, x) in enumerate(zip(ref.reset_infos, nat.reset_infos, strict=True)):
        assert "scenario" in x, i
        same_value(r, x, f"reset_infos[{i}]")


def run_against_reference(n, steps, seed, max_episode_steps=None, actions_seed=0, **kwargs):
    ref = make_reference(n, max_episode_steps=max_episode_steps, **kwargs)
    extra = {} if max_episode_steps is None else {"max_episode_steps": max_episode_steps}
    nat = WingDeploySB3VecEnv(num_envs=n, **extra, **kwargs)
    assert nat.observation_space == ref.observation_space
    assert nat.action_space == ref.action_space
    assert ref.seed(seed) == nat.seed(seed)
    r_obs, x_obs = ref.reset(), nat.reset()
    assert x_obs.dtype == r_obs.dtype and x_obs.tobytes() == r_obs.tobytes()
    compare_reset_infos(ref, nat)
    rng = np.random.default_rng(actions_seed)
    done_count = np.zeros(n, dtype=int)
    truncations = 0
    for _ in range(steps):
        actions = rng.integers(0, 2, size=n)
        r_obs, r_rew, r_done, r_infos = ref.step(actions)
        x_obs, x_rew, x_done, x_infos = nat.step(actions)
        for name, a, b in (
            ("obs", r_obs, x_obs),
            ("reward", r_rew, x_rew),
            ("done", r_done, x_done),
        ):
            assert a.shape == b.shape and a.dtype == b.dtype, (name, a.dtype, b.dtype)
            assert a.tobytes() == b.tobytes(), f"{name}: {a} vs {b}"
        assert isinstance(x_infos, list | tuple) and len(x_infos) == n
        compare_infos(r_infos, x_infos, r_done)
        compare_reset_infos(ref, nat)
        done_count += r_done
        truncations += sum(bool(i.get("TimeLimit.truncated")) for i in r_infos)
    return done_count, truncations


# ---------------------------------------------------------------------------- construction
def test_it_is_an_sb3_vec_env_with_the_single_env_spaces():
    venv = WingDeploySB3VecEnv(num_envs=3)
    single = WingDeployEnv()
    assert isinstance(venv, VecEnv)
    assert venv.num_envs == 3
    assert venv.observation_space == single.observation_space
    assert venv.action_space == single.action_space == spaces.Discrete(2)
    obs = venv.reset()
    assert obs.shape == (3, 13) and obs.dtype == np.float32
    venv.close()


def test_arguments_reach_the_task_and_unknown_ones_are_refused():
    venv = WingDeploySB3VecEnv(num_envs=2, observation="privileged", configuration="UD")
    assert venv.get_attr("config")[0].observation == "privileged"
    assert venv.observation_space.shape == (27,)
    with pytest.raises(TypeError, match="wingspan"):
        WingDeploySB3VecEnv(num_envs=2, wingspan=1.4)
    with pytest.raises(ValueError, match="num_envs"):
        WingDeploySB3VecEnv(num_envs=0)


# ---------------------------------------------------------------------------- bit for bit
def test_identical_to_dummy_vec_env_over_several_episodes():
    done, _ = run_against_reference(4, steps=500, seed=42)
    assert np.all(done >= 1) and done.sum() >= 10, done


def test_identical_to_dummy_vec_env_in_the_richest_configuration():
    done, _ = run_against_reference(3, steps=300, seed=9, actions_seed=5, **ALL)
    assert np.all(done >= 1), done


def test_identical_to_dummy_vec_env_with_the_avionics_observation():
    kw = {"observation": "avionics", "wind": {"gust": True, "turbulence": True}}
    done, _ = run_against_reference(3, steps=300, seed=19, actions_seed=4, **kw)
    assert np.all(done >= 1), done


def test_identical_to_dummy_vec_env_with_time_limit_truncation():
    kw = {"deadline": 3.0, "wind": {"backwind": (12.0, 12.0), "sidewind": (10.0, 15.0)}}
    done, truncations = run_against_reference(3, steps=150, seed=3, max_episode_steps=40, **kw)
    assert truncations >= 3 and np.all(done >= 3), (done, truncations)


def test_terminal_observation_and_time_limit_flag():
    venv = WingDeploySB3VecEnv(num_envs=2, deadline=0.05)  # episodes of 10 steps
    venv.seed(0)
    venv.reset()
    for k in range(10):
        obs, rew, done, infos = venv.step(np.array([1, 0]))
        assert done.tolist() == [k == 9] * 2
    for info in infos:
        assert info["failure"] == "deadline" and info["TimeLimit.truncated"] is False
        term = info["terminal_observation"]
        assert term.shape == (13,) and term.dtype == np.float32
        assert term[12] == pytest.approx(1.0)  # t = deadline
    assert np.all(obs[:, 12] == 0.0)  # the returned obs are already those of the new episode
    assert rew.dtype == np.float32 and np.all(rew < -9.0)
    # truncation by the safety-net limit
    venv = WingDeploySB3VecEnv(num_envs=1, max_episode_steps=5)
    venv.reset()
    for _ in range(5):
        obs, rew, done, infos = venv.step(np.array([0]))
    assert done[0] and infos[0]["TimeLimit.truncated"] is True
    assert "terminal_observation" in infos[0]


# ---------------------------------------------------------------------------- seeding, options
def test_seed_makes_runs_reproducible_and_sub_envs_get_seed_plus_i():
    def run(seed):
        venv = WingDeploySB3VecEnv(num_envs=3)
        assert venv.seed(seed) == [seed, seed + 1, seed + 2]
        out = [venv.reset().tobytes()]
        rng = np.random.default_rng(0)
        for _ in range(120):
            obs, rew, done, infos = venv.step(rng.integers(0, 2, 3))
            out += [obs.tobytes(), rew.tobytes(), done.tobytes()]
        return out, venv

    a, venv = run(5)
    b, _ = run(5)
    c, _ = run(6)
    assert a == b and a != c
    # sub-env i was seeded 5 + i: its scenario is the single env's
    venv.seed(5)
    venv.reset()
    for i, scen in enumerate(venv.get_attr("scenario")):
        _, info = WingDeployEnv().reset(seed=5 + i)
        np.testing.assert_array_equal(scen["wind"], info["scenario"]["wind"])


def test_set_options_pins_the_next_reset():
    venv = WingDeploySB3VecEnv(num_envs=2)
    venv.set_options({"wind": [1.0, 2.0, 0.0], "launch_speed": 33.0})
    venv.reset()
    for scen in venv.get_attr("scenario"):
        np.testing.assert_array_equal(scen["wind"], [1.0, 2.0, 0.0])
        assert scen["launch_speed"] == 33.0
    venv.reset()  # options are used once, like DummyVecEnv
    assert not np.array_equal(venv.get_attr("scenario")[0]["wind"], [1.0, 2.0, 0.0])
    venv.set_options({"launch_speed": math.nan})
    with pytest.raises(ValueError) as exc:
        venv.reset()
    assert "launch_speed" in str(exc.value) and "nan" in str(exc.value)
    venv.set_options({"mass": 2.0})
    with pytest.raises(ValueError, match="mass"):
        venv.reset()


# ---------------------------------------------------------------------------- VecEnv interface
def test_get_attr_and_env_method_match_dummy_vec_env():
    ref = make_reference(3)
    nat = WingDeploySB3VecEnv(num_envs=3)
    ref.seed(1)
    nat.seed(1)
    ref.reset()
    nat.reset()
    for name in ("config", "render_mode", "observation_space", "action_space"):
        assert nat.get_attr(name) == ref.get_attr(name), name
    for a, b in zip(nat.get_attr("state"), ref.get_attr("state"), strict=True):
        assert a.tobytes() == b.tobytes()
    for a, b in zip(nat.get_attr("np_random"), ref.get_attr("np_random"), strict=True):
        assert a.bit_generator.state == b.bit_generator.state
    assert len(nat.get_attr("state", indices=[0, 2])) == 2
    assert len(nat.get_attr("state", indices=1)) == 1
    np.testing.assert_array_equal(nat.get_attr("state", indices=2)[0], ref.get_attr("state")[2])
    # state is a copy: writing to it does not touch the batch
    s = nat.get_attr("state", indices=0)[0]
    s[:] = 1e9
    assert np.all(nat.get_attr("state", indices=0)[0] < 1e9)
    assert nat.env_is_wrapped(gym.Wrapper) == [False] * 3
    frames = nat.env_method("render", indices=[0, 1])
    assert len(frames) == 2
    for f in frames:
        assert f.dtype == np.uint8 and f.ndim == 3 and f.shape[2] == 3
    images = nat.get_images()
    assert len(images) == 3 and all(im.dtype == np.uint8 and im.ndim == 3 for im in images)
    with pytest.raises(AttributeError):
        nat.get_attr("no_such_attribute")
    with pytest.raises(AttributeError):
        nat.set_attr("render_mode", "rgb_array")
    with pytest.raises(AttributeError):
        nat.env_method("no_such_method")


# ---------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "actions, shown",
    [
        (np.array([0, 2]), "2"),
        (np.array([-1, 0]), "-1"),
        (np.array([0.0, 1.0]), "float64"),
        (np.array([0.5, 1.0]), "float64"),
        (np.array([True, False]), "bool"),
        (np.array([0, 1, 1]), "(3,)"),
        (np.array([1]), "(1,)"),
    ],
)
def test_bad_actions_name_the_value_and_the_allowed_range(actions, shown):
    venv = WingDeploySB3VecEnv(num_envs=2)
    venv.reset()
    with pytest.raises(ValueError) as exc:
        venv.step(actions)
    msg = str(exc.value)
    assert shown in msg and re.search(r"\{0, 1\}|\(2,\)", msg), msg
    venv.step(np.array([0, 1]))  # still usable


def test_step_wait_without_step_async_raises():
    venv = WingDeploySB3VecEnv(num_envs=2)
    venv.reset()
    with pytest.raises(RuntimeError):
        venv.step_wait()


def test_no_nan_in_observations_rewards_or_infos():
    venv = VecCheckNan(WingDeploySB3VecEnv(num_envs=4, **ALL), raise_exception=True)
    venv.seed(0)
    venv.reset()
    rng = np.random.default_rng(0)
    for _ in range(250):
        obs, rew, done, infos = venv.step(rng.integers(0, 2, 4))
        for info in infos:
            for k, v in info.items():
                if isinstance(v, float | np.floating | np.ndarray) and k != "scenario":
                    assert np.all(np.isfinite(v)), (k, v)


# ---------------------------------------------------------------------------- PPO
def test_ppo_trains_on_it():
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    venv = VecMonitor(WingDeploySB3VecEnv(num_envs=4))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, seed=0, device="cpu")
        model.set_logger(silent_logger())
        model.learn(256)
    relevant = [str(w.message) for w in caught if "deploy_env" in str(w.filename)]
    assert relevant == []
    assert model.num_timesteps >= 256
    assert len(model.ep_info_buffer) >= 1  # episodes ended and were recorded by VecMonitor
    for ep in model.ep_info_buffer:
        assert math.isfinite(ep["r"]) and 1 <= ep["l"] <= 310
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (4,) and set(action.tolist()) <= {0, 1}


def test_the_per_env_infos_are_the_batched_infos_row_by_row():
    """``_info_dicts`` (a literal on the hot path) has the declared keys in order, and each
    sub-env's values are its row of the batched infos: Python scalars, fresh (2,) rows."""
    from deploy_env.envs.batch import STEP_INFO_KEYS
    from deploy_env.envs.sb3 import _info_dicts

    venv = WingDeploySB3VecEnv(num_envs=3)
    venv.seed(4)
    venv.reset()
    for _ in range(5):
        venv.step(np.array([1, 0, 1]))
    batched = venv._step_infos(masks=False)
    assert tuple(batched) == STEP_INFO_KEYS
    infos = _info_dicts(*batched.values())
    assert len(infos) == 3
    for i, info in enumerate(infos):
        assert tuple(info) == STEP_INFO_KEYS
        for key, value in info.items():
            want = batched[key][i]
            if isinstance(value, np.ndarray):
                assert value.shape == (2,) and value.tobytes() == want.tobytes(), key
            else:
                assert type(value) in (float, bool) and value == want.item(), key
