"""add_infos: several sub-environments' infos in one pass, as Gymnasium's ``_add_info`` adds
them one at a time: the same keys in the same order, the same array types, values and masks.

Compared against ``gymnasium.vector.VectorEnv._add_info`` itself, on made-up infos (every type
its rule distinguishes, nested dicts, ``final_obs``, key sets and nestings that differ between
sub-environments, infos added to a dict that already holds some keys) and on the vector env's
own infos in both autoreset modes.
"""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, VectorEnv
from test_env import ENV_ID

import deploy_env  # noqa: F401  (registers the environment)
from deploy_env.envs.infos import add_infos


class _Vector(VectorEnv):
    """The bare VectorEnv whose ``_add_info`` is Gymnasium's, for ``num_envs`` sub-envs."""

    def __init__(self, n):
        self.num_envs = n


def sequential(vector_infos, env_infos, env_nums, n):
    """Gymnasium's result: ``_add_info`` for each sub-environment in turn."""
    env = _Vector(n)
    for info, i in zip(env_infos, env_nums, strict=True):
        vector_infos = VectorEnv._add_info(env, vector_infos, info, i)
    return vector_infos


def batched(vector_infos, env_infos, env_nums, n):
    return add_infos(vector_infos, env_infos, env_nums, n, _Vector(n)._add_info)


def assert_identical(a, b, path="infos"):
    """Same type; dicts: the same keys in the same order; arrays: dtype, shape and elements
    (object arrays element by element, recursively)."""
    assert type(a) is type(b), f"{path}: {type(a)} vs {type(b)}"
    if isinstance(a, dict):
        assert list(a) == list(b), f"{path}: keys {list(a)} vs {list(b)}"
        for k in a:
            assert_identical(a[k], b[k], f"{path}[{k!r}]")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, f"{path}: {a!r} vs {b!r}"
        if a.dtype == object:
            for j, (x, y) in enumerate(zip(a, b, strict=True)):
                assert_identical(x, y, f"{path}[{j}]")
        else:
            assert a.tobytes() == b.tobytes(), f"{path}: {a!r} vs {b!r}"
    else:
        assert a == b or (a != a and b != b), f"{path}: {a!r} vs {b!r}"


def made_up(rng, env_num, same_keys=True):
    """An info with a value of every kind Gymnasium's rule tells apart."""
    info = {
        "time": float(rng.random()),
        "steps": int(rng.integers(0, 100)),
        "ok": bool(rng.integers(0, 2)),
        "f32": np.float32(rng.random()),
        "i16": np.int16(rng.integers(-5, 5)),
        "flag": np.bool_(rng.integers(0, 2)),  # not an np.number: an object array
        "failure": None if rng.random() < 0.5 else "stall",
        "hinge_angle": rng.random(2),
        "image": rng.integers(0, 255, (2, 3)).astype(np.uint8),
        "scenario": {"wind": rng.random(3), "kind": "gust", "speed": float(rng.random())},
        "final_obs": rng.random(4).astype(np.float32),
        "obs_dict": {"a": np.float32(1.0), "b": {"c": int(env_num)}},
    }
    if not same_keys and env_num % 2:
        del info["steps"]
        info["extra"] = float(env_num)
    return info


@pytest.mark.parametrize("same_keys", [True, False])
@pytest.mark.parametrize("env_nums", [[3], [0, 2, 5], [5, 1, 4, 0], [2, 2]])
def test_made_up_infos_match_gymnasium(env_nums, same_keys):
    n = 6
    rng = np.random.default_rng(len(env_nums))
    infos = [made_up(rng, i, same_keys) for i in env_nums]
    for start in ({}, {"time": np.zeros(n), "_time": np.zeros(n, bool), "other": np.ones(n)}):
        ref = sequential({k: v.copy() for k, v in start.items()}, infos, env_nums, n)
        got = batched({k: v.copy() for k, v in start.items()}, infos, env_nums, n)
        assert_identical(ref, got)


def test_a_key_nested_for_one_and_not_another_matches_gymnasium():
    infos = [{"x": 1.0, "s": {"a": 1.0}}, {"x": 2.0, "s": 3.0}]
    ref = sequential({}, infos, [0, 1], 2)
    assert_identical(ref, batched({}, infos, [0, 1], 2))


def test_a_final_obs_dict_is_kept_whole_as_gymnasium_keeps_it():
    # a Dict observation space's final_obs is a dict: stored in the object array, not nested
    infos = [{"final_obs": {"a": np.ones(2) * i}, "x": float(i)} for i in range(3)]
    got = batched({}, infos, [1, 2, 0], 3)
    assert got["final_obs"].dtype == object and isinstance(got["final_obs"][2], dict)
    assert_identical(sequential({}, infos, [1, 2, 0], 3), got)


def test_types_come_from_the_first_sub_environment():
    # an int first makes an integer array that truncates the float after it, as in Gymnasium
    infos = [{"x": 1}, {"x": 2.75}, {"x": True}]
    got = batched({}, infos, [2, 0, 1], 3)
    assert got["x"].dtype == np.int64 and got["x"].tolist() == [2, 1, 1]
    assert_identical(sequential({}, infos, [2, 0, 1], 3), got)


def test_nothing_to_add_leaves_the_infos():
    start = {"time": np.arange(3.0)}
    assert batched(start, [], [], 3) is start


def _with_sequential_infos(env):
    """The env with its one-pass info builder replaced by Gymnasium's one-at-a-time form."""
    base = env.unwrapped

    def one_at_a_time(infos, env_infos):
        add = functools.partial(VectorEnv._add_info, base)
        for i, info in env_infos.items():
            infos = add(infos, info, i)
        return infos

    base._add_infos = one_at_a_time
    return env


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_env_infos_match_gymnasium_one_at_a_time(mode):
    n, steps = 6, 160
    make = functools.partial(
        gym.make_vec, ENV_ID, num_envs=n, vectorization_mode="vector_entry_point"
    )
    fast, ref = make(autoreset_mode=mode), _with_sequential_infos(make(autoreset_mode=mode))
    assert_identical(ref.reset(seed=11)[1], fast.reset(seed=11)[1])
    actions = np.random.default_rng(2).integers(0, 2, (steps, n))
    ended = 0
    for a in actions:
        r, x = ref.step(a), fast.step(a)
        for y, z in zip(r[:4], x[:4], strict=True):
            assert y.tobytes() == z.tobytes()
        assert_identical(r[4], x[4])
        ended += int(np.sum(r[2] | r[3]))
    assert ended >= n  # the end infos and the fresh scenarios were built, several at once
