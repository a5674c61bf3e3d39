"""WingDeployVectorEnv: the native vector env against N single environments, bit for bit.

After Gymnasium's own vector tests (tests/envs/test_env_implementation.py::
test_cartpole_vector_equiv, tests/vector/test_vector_env.py, the autoreset-mode tests): the
native env and a ``SyncVectorEnv`` of N ``gym.make`` environments are reset with the same seed
(sub-env i gets seed + i) and stepped with the same random actions, drawn from a fixed rng,
over several episodes per sub-env including autoresets, in the NEXT_STEP and SAME_STEP modes;
observations, rewards, terminations, truncations and infos must be identical.
"""

from __future__ import annotations

import copy
import math
import re

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from test_env import CONFIGS, ENV_ID, FINAL_KEYS, STEP_KEYS

import deploy_env  # noqa: F401  (registers the environment)
import deploy_env.envs.batch as task
import deploy_env.envs.vector as vector_env
from deploy_env.envs.vector import WingDeployVectorEnv
from deploy_env.envs.wing_deploy import WingDeployEnv

MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
ALL = CONFIGS["all"]


def make_native(n, mode=AutoresetMode.NEXT_STEP, **kwargs):
    return gym.make_vec(
        ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kwargs
    )


def make_reference(n, mode=AutoresetMode.NEXT_STEP, max_episode_steps=None, **kwargs):
    """N single environments (gym.make, with its TimeLimit) in Gymnasium's SyncVectorEnv."""

    def thunk():
        return gym.make(ENV_ID, max_episode_steps=max_episode_steps, **kwargs)

    return SyncVectorEnv([thunk] * n, autoreset_mode=mode)


def unbatch(infos: dict, i: int) -> dict:
    """Sub-env i's info out of a vector info dict (keys present where ``_key`` is set)."""
    out = {}
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        mask = infos.get("_" + key)
        if mask is not None and not mask[i]:
            continue
        out[key] = unbatch(value, i) if isinstance(value, dict) else value[i]
    return out


def assert_same(a, b, path="info"):
    """Deep, exact equality: same keys, same types of arrays, same bits."""
    if isinstance(a, dict) or isinstance(b, dict):
        assert isinstance(a, dict) and isinstance(b, dict), f"{path}: {a!r} vs {b!r}"
        assert sorted(a) == sorted(b), f"{path}: keys {sorted(a)} vs {sorted(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{path}[{k!r}]")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape, f"{path}: shape {a.shape} vs {b.shape}"
        assert a.tobytes() == b.astype(a.dtype).tobytes(), f"{path}: {a!r} vs {b!r}"
        assert np.array_equal(a, b), f"{path}: {a!r} vs {b!r}"
    else:
        assert type(a) is type(b) or (
            isinstance(a, int | float | np.number) and isinstance(b, int | float | np.number)
        ), f"{path}: {a!r} ({type(a)}) vs {b!r} ({type(b)})"
        assert a == b or (a != a and b != b), f"{path}: {a!r} vs {b!r}"


def assert_step_equal(ref, nat, n, mode):
    """The step results (obs, reward, terminated, truncated, info) of the two vector envs."""
    names = ("obs", "reward", "terminated", "truncated")
    for name, r, x in zip(names, ref[:4], nat[:4], strict=False):
        assert x.shape == r.shape, name
        assert x.dtype == r.dtype, (name, x.dtype, r.dtype)
        assert x.tobytes() == r.tobytes(), f"{name}: {r} vs {x}"
    ri, xi = ref[4], nat[4]
    if mode == AutoresetMode.SAME_STEP:
        assert ("final_obs" in ri) == ("final_obs" in xi)
        if "final_obs" in ri:
            np.testing.assert_array_equal(ri["_final_obs"], xi["_final_obs"])
            np.testing.assert_array_equal(ri["_final_info"], xi["_final_info"])
            for key in STEP_KEYS:
                np.testing.assert_array_equal(
                    xi["final_info"]["_" + key], ri["final_info"]["_" + key], err_msg=key
                )
            for i in np.flatnonzero(ri["_final_obs"]):
                assert xi["final_obs"][i].tobytes() == ri["final_obs"][i].tobytes()
                r_final, x_final = unbatch(ri["final_info"], i), unbatch(xi["final_info"], i)
                if ref[3][i] and not ref[2][i]:
                    drop_end_info_of_truncation(r_final, x_final)
                assert_same(r_final, x_final, f"final_info[{i}]")
        ri = {k: v for k, v in ri.items() if "final_" not in k}
        xi = {k: v for k, v in xi.items() if "final_" not in k}
    for key in STEP_KEYS:  # Gymnasium's ``_key`` masks of the per-step info, as SyncVectorEnv's
        assert xi["_" + key].dtype == np.bool_
        np.testing.assert_array_equal(xi["_" + key], ri["_" + key], err_msg=key)
    for i in range(n):
        r_info, x_info = unbatch(ri, i), unbatch(xi, i)
        if ref[3][i] and not ref[2][i] and mode == AutoresetMode.NEXT_STEP:
            drop_end_info_of_truncation(r_info, x_info)
        assert_same(r_info, x_info, f"info[{i}]")


def drop_end_info_of_truncation(r_info, x_info):
    """On truncation the single env (cut by its TimeLimit) has no end info; the vector env
    reports one (not a success, no failure): accepted, the rest must match."""
    extra = set(x_info) - set(r_info)
    assert extra <= set(FINAL_KEYS), extra
    if extra:
        assert x_info["success"] == False and x_info["failure"] is None  # noqa: E712
    for k in extra:
        del x_info[k]


def run_against_reference(
    n, mode, steps, seed, max_episode_steps=None, actions_seed=0, native_extra=None, **kw
):
    """Step both with the same random actions; return the number of episodes ended."""
    ref = make_reference(n, mode, max_episode_steps=max_episode_steps, **kw)
    extra = {} if max_episode_steps is None else {"max_episode_steps": max_episode_steps}
    extra.update(native_extra or {})
    nat = make_native(n, mode, **extra, **kw)
    assert nat.single_observation_space == ref.single_observation_space
    assert nat.single_action_space == ref.single_action_space
    assert nat.action_space == ref.action_space
    r_obs, r_info = ref.reset(seed=seed)
    x_obs, x_info = nat.reset(seed=seed)
    assert x_obs.tobytes() == r_obs.tobytes() and x_obs.dtype == r_obs.dtype
    for key in STEP_KEYS:
        np.testing.assert_array_equal(x_info["_" + key], r_info["_" + key], err_msg=key)
    for i in range(n):
        assert_same(unbatch(r_info, i), unbatch(x_info, i), f"reset info[{i}]")
    rng = np.random.default_rng(actions_seed)
    ended = np.zeros(n, dtype=int)
    for _ in range(steps):
        actions = rng.integers(0, 2, size=n)
        r = ref.step(actions)
        x = nat.step(actions)
        assert_step_equal(r, x, n, mode)
        ended += r[2] | r[3]
    ref.close()
    nat.close()
    return ended


# ---------------------------------------------------------------------------- construction
def test_make_vec_uses_the_native_vector_env():
    for kwargs in ({"vectorization_mode": "vector_entry_point"}, {}):
        envs = gym.make_vec(ENV_ID, num_envs=3, **kwargs)
        assert isinstance(envs.unwrapped, WingDeployVectorEnv)
        assert envs.num_envs == 3
        assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
        single = WingDeployEnv()
        assert envs.single_action_space == single.action_space == spaces.Discrete(2)
        assert envs.single_observation_space == single.observation_space
        assert envs.action_space == spaces.MultiDiscrete([2, 2, 2])
        assert envs.observation_space.shape == (3, 13)
        assert envs.observation_space.dtype == np.float32
        # the safety net is derived from the config, as the single env's
        assert envs.unwrapped.max_episode_steps == single.max_episode_steps == 310
        envs.close()


def test_make_vec_passes_arguments():
    envs = make_native(2, AutoresetMode.SAME_STEP, observation="privileged", stiffness=500)
    assert envs.unwrapped.config.observation == "privileged"
    assert envs.unwrapped.config.params.wing_stiffness == 500.0
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert envs.single_observation_space.shape == (27,)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 27)


def test_unknown_argument_is_refused_by_name():
    with pytest.raises(TypeError, match="wingspan"):
        make_native(2, wingspan=1.4)
    with pytest.raises(TypeError, match="wingspan"):
        WingDeployVectorEnv(num_envs=2, wingspan=1.4)


@pytest.mark.parametrize("num_envs", [0, -1, 2.5, "4"])
def test_bad_num_envs_names_the_value(num_envs):
    with pytest.raises((ValueError, TypeError)) as exc:
        WingDeployVectorEnv(num_envs=num_envs)
    assert "num_envs" in str(exc.value) and repr(num_envs) in str(exc.value)


def test_bad_autoreset_mode_is_refused():
    with pytest.raises(ValueError, match="autoreset_mode|Disabled|DISABLED"):
        WingDeployVectorEnv(num_envs=2, autoreset_mode=AutoresetMode.DISABLED)
    with pytest.raises(ValueError):
        WingDeployVectorEnv(num_envs=2, autoreset_mode="sometimes")


# ---------------------------------------------------------------------------- bit for bit
@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.name)
def test_identical_to_single_envs_over_several_episodes(mode):
    ended = run_against_reference(4, mode, steps=600, seed=42)
    assert np.all(ended >= 2), f"every sub-env should end several episodes, got {ended}"


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.name)
def test_identical_to_single_envs_in_the_richest_configuration(mode):
    ended = run_against_reference(3, mode, steps=350, seed=7, actions_seed=1, **ALL)
    assert np.all(ended >= 1), ended


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.name)
def test_identical_to_single_envs_with_truncation(mode):
    # deadline beyond the time limit, tailwind: some episodes end on the limit, truncated
    kw = {"deadline": 3.0, "wind": {"backwind": (12.0, 12.0), "sidewind": (10.0, 15.0)}}
    ended = run_against_reference(3, mode, steps=160, seed=3, max_episode_steps=40, **kw)
    assert np.all(ended >= 3), ended


AVIONICS = {"observation": "avionics", "wind": {"gust": True, "turbulence": True}}


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.name)
def test_identical_to_single_envs_with_the_avionics_observation(mode):
    """The avionics set's sensor noise (drawn per episode) is the same in the vector env."""
    ended = run_against_reference(3, mode, steps=300, seed=17, actions_seed=3, **AVIONICS)
    assert np.all(ended >= 1), ended


@pytest.mark.slow
def test_avionics_identical_on_the_parallel_path():
    ended = run_against_reference(
        8, AutoresetMode.NEXT_STEP, steps=120, seed=50, native_extra={"parallel": True}, **AVIONICS
    )
    assert ended.sum() >= 4, ended


@pytest.mark.slow
def test_identical_to_single_envs_on_the_parallel_path():
    """parallel=True steps the batch with the prange kernel: the same data."""
    envs = make_native(64, parallel=True)
    assert envs.unwrapped.batch.parallel
    envs.close()
    ended = run_against_reference(
        64, AutoresetMode.NEXT_STEP, steps=100, seed=1000, native_extra={"parallel": True}
    )
    assert ended.sum() >= 30, ended


def test_parallel_is_off_by_default_and_must_be_a_bool():
    assert WingDeployVectorEnv(num_envs=256).batch.parallel is False
    assert WingDeployVectorEnv(num_envs=2, parallel=True).batch.parallel is True
    for bad in ("auto", 1, None):
        with pytest.raises(ValueError, match=r"parallel must be True or False, got"):
            WingDeployVectorEnv(num_envs=2, parallel=bad)


def test_identical_to_a_loop_over_raw_single_envs():
    """Without SyncVectorEnv: N WingDeployEnv seeded seed + i, reset by hand (NEXT_STEP)."""
    n, seed = 3, 5
    singles = [WingDeployEnv() for _ in range(n)]
    nat = WingDeployVectorEnv(num_envs=n)
    obs, _ = nat.reset(seed=seed)
    ref = np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(singles)])
    assert obs.tobytes() == ref.tobytes()
    rng = np.random.default_rng(9)
    needs_reset = np.zeros(n, dtype=bool)
    episodes = 0
    for _ in range(400):
        a = rng.integers(0, 2, size=n)
        obs, reward, term, trunc, info = nat.step(a)
        for i, e in enumerate(singles):
            if needs_reset[i]:
                o, _ = e.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, _ = e.step(int(a[i]))
            assert obs[i].tobytes() == o.tobytes()
            assert reward[i] == r and term[i] == te and trunc[i] == tr
            needs_reset[i] = te or tr
        episodes += int(np.sum(term | trunc))
    assert episodes >= 4


# ---------------------------------------------------------------------------- autoreset
def test_next_step_autoreset_ignores_the_action_and_starts_a_new_episode():
    envs = WingDeployVectorEnv(num_envs=2, deadline=0.05)  # 10 steps
    envs.reset(seed=0)
    for _ in range(10):
        obs, rew, term, trunc, info = envs.step(np.array([0, 1]))
    assert term.tolist() == [True, True]
    assert info["_failure"].tolist() == [True, True]
    assert list(info["failure"]) == ["deadline", "deadline"]
    obs, rew, term, trunc, info = envs.step(np.array([1, 0]))
    assert rew.tolist() == [0.0, 0.0] and not term.any() and not trunc.any()
    assert np.all(obs[:, :9] == 0.0) and np.all(obs[:, 12] == 0.0)  # launch state, t = 0
    assert "failure" not in info
    np.testing.assert_array_equal(info["time"], [0.0, 0.0])
    obs, *_ = envs.step(np.array([1, 0]))
    assert obs[:, 9].tolist() == [1.0, 0.0]  # the first action of the new episode


def test_same_step_autoreset_returns_the_reset_obs_and_the_final_obs():
    envs = WingDeployVectorEnv(num_envs=2, deadline=0.05, autoreset_mode="SameStep")
    envs.reset(seed=0)
    for _ in range(9):
        obs, rew, term, trunc, info = envs.step(np.array([0, 1]))
        assert "final_obs" not in info
    last = obs.copy()
    obs, rew, term, trunc, info = envs.step(np.array([0, 1]))
    assert term.tolist() == [True, True]
    assert info["_final_obs"].tolist() == [True, True]
    np.testing.assert_allclose(info["final_obs"][1][12], 1.0, rtol=1e-6)  # t = deadline
    assert not np.array_equal(info["final_obs"][1], last[1])
    assert np.all(obs[:, 12] == 0.0)  # already reset
    assert list(info["final_info"]["failure"]) == ["deadline", "deadline"]
    np.testing.assert_array_equal(info["time"], [0.0, 0.0])


def test_gymnasium_vector_wrappers_work_on_it():
    from gymnasium.wrappers.vector import DictInfoToList, RecordEpisodeStatistics

    for mode in MODES:
        envs = RecordEpisodeStatistics(WingDeployVectorEnv(num_envs=2, autoreset_mode=mode))
        envs.reset(seed=0)
        rng = np.random.default_rng(0)
        total = np.zeros(2)
        lengths = np.zeros(2, dtype=int)
        seen = 0
        for _ in range(400):
            obs, rew, term, trunc, info = envs.step(rng.integers(0, 2, 2))
            total += rew
            lengths += 1
            for i in np.flatnonzero(info.get("_episode", [])):
                assert info["episode"]["r"][i] == pytest.approx(total[i], rel=1e-5)
                assert info["episode"]["l"][i] == lengths[i]
                seen += 1
            done = term | trunc
            if mode == AutoresetMode.NEXT_STEP:
                # the next step is the reset step: no reward, not counted by the wrapper
                total[done], lengths[done] = 0.0, -1
            else:
                total[done], lengths[done] = 0.0, 0
        assert seen >= 2
    envs = DictInfoToList(WingDeployVectorEnv(num_envs=3, deadline=0.05))
    _, infos = envs.reset(seed=0)
    assert isinstance(infos, list) and len(infos) == 3 and "time" in infos[0]
    for _ in range(10):
        _, _, term, _, infos = envs.step(np.zeros(3, dtype=np.int64))
    assert [i["failure"] for i in infos] == ["deadline"] * 3


def test_one_batched_call_per_step(monkeypatch):
    """All sub-envs advance in one compiled call: the number of calls from Python into
    compiled code per step does not grow with N; Python loops only over the ones that reset."""
    from numba.core.registry import CPUDispatcher

    calls = {"step": 0, "compiled": 0, "reset_one": 0}

    def counting(name, f):
        def g(*args, **kwargs):
            calls[name] += 1
            return f(*args, **kwargs)

        return g

    for module in (task, vector_env):
        for attr, value in list(vars(module).items()):
            if isinstance(value, CPUDispatcher):
                monkeypatch.setattr(module, attr, counting("compiled", value))
    for name in ("step", "reset_one"):
        orig = getattr(task.DeploymentBatch, name)
        monkeypatch.setattr(task.DeploymentBatch, name, counting(name, orig))
    per_step = {}
    for n in (8, 64):
        envs = WingDeployVectorEnv(num_envs=n)
        envs.reset(seed=0)
        assert calls["reset_one"] == n
        rng = np.random.default_rng(0)
        resets = 0
        compiled = set()
        prev_done = np.zeros(n, dtype=bool)
        for _ in range(70):
            for key in calls:
                calls[key] = 0
            _, _, term, trunc, _ = envs.step(rng.integers(0, 2, n))
            assert calls["step"] == 1
            assert calls["reset_one"] == prev_done.sum()
            resets += int(prev_done.sum())
            if not prev_done.any():
                compiled.add(calls["compiled"])
            prev_done = term | trunc
        assert resets > 0
        assert len(compiled) == 1, compiled  # the same number of compiled calls every step
        per_step[n] = compiled.pop()
    assert 1 <= per_step[8] == per_step[64] <= 3, per_step


# ---------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "actions, shown",
    [
        (np.array([0, 1, 2]), "2"),
        (np.array([0, -1, 1]), "-1"),
        (np.array([0.0, 1.0, 1.0]), "float64"),
        (np.array([0.5, 1.0, 1.0]), "float64"),
        (np.array([True, False, True]), "bool"),
        (np.array([0, 1]), "(2,)"),
        (np.array([0, 1, 1, 0]), "(4,)"),
        (np.array([[0, 1, 1]]), "(1, 3)"),
        (np.array([[0], [1], [1]]), "(3, 1)"),
        (np.int64(1), "()"),
        (1, "()"),
        ([0, 1, 5], "5"),
        (np.array(["0", "1", "1"]), "<U1"),
    ],
)
def test_bad_actions_name_the_value_and_the_allowed_range(actions, shown):
    envs = WingDeployVectorEnv(num_envs=3)
    twin = WingDeployVectorEnv(num_envs=3)
    envs.reset(seed=0)
    twin.reset(seed=0)
    with pytest.raises(ValueError) as exc:
        envs.step(actions)
    msg = str(exc.value)
    assert shown in msg, msg
    assert re.search(r"\{0, 1\}|\(3,\)", msg), msg
    # the refused step changed nothing
    good = np.array([1, 0, 1])
    a = envs.step(good)
    b = twin.step(good)
    assert a[0].tobytes() == b[0].tobytes() and np.array_equal(a[1], b[1])


@pytest.mark.parametrize(
    "actions, bad",
    [
        (np.array([1, np.iinfo(np.int64).min, 0]), np.iinfo(np.int64).min),
        (np.array([np.iinfo(np.int64).max, 0, 1]), np.iinfo(np.int64).max),
        (np.array([0, 1, 3, 1, 0, 0])[::2], 3),  # a strided int64 view: [0, 3, 0]
    ],
)
def test_int64_actions_out_of_range_are_refused_by_the_fast_check(actions, bad):
    with pytest.raises(ValueError, match=re.escape(f"got [{bad}]")):
        vector_env.check_batch_actions(actions, 3)


def test_checked_actions_are_a_copy_of_the_callers_array():
    """What the step uses cannot change under it (SB3's step_async keeps the checked actions
    until step_wait): the common int64 case is copied like every other one."""
    for given in (np.array([1, 0, 1]), np.array([1, 7, 0, 7, 1, 7])[::2], [1, 0, 1]):
        checked = vector_env.check_batch_actions(given, 3)
        assert checked.dtype == np.int64 and checked.tolist() == [1, 0, 1]
        assert not np.shares_memory(checked, np.asarray(given))


def test_a_deep_copy_of_the_vector_env_steps_as_the_original():
    envs = WingDeployVectorEnv(num_envs=4)
    envs.reset(seed=2)
    rng = np.random.default_rng(0)
    for _ in range(4):
        envs.step(rng.integers(0, 2, 4))
    twin = copy.deepcopy(envs)
    for _ in range(30):  # episodes end and reset on the way
        a = rng.integers(0, 2, 4)
        got, want = twin.step(a), envs.step(a)
        for x, y in zip(got[:4], want[:4], strict=True):
            assert np.asarray(x).tobytes() == np.asarray(y).tobytes()
        assert twin.batch.X.tobytes() == envs.batch.X.tobytes()
    assert not np.shares_memory(twin.batch.X, envs.batch.X)


def test_step_info_masks_are_separate_arrays():
    envs = WingDeployVectorEnv(num_envs=3)
    _, info = envs.reset(seed=0)
    masks = [info["_" + key] for key in STEP_KEYS]
    assert all(m.dtype == np.bool_ and m.shape == (3,) and m.all() for m in masks)
    masks[0][1] = False  # a user's change to one mask leaves the others as they were
    assert all(m.all() for m in masks[1:])


@pytest.mark.parametrize("actions", [[0, 1, 1], np.array([1, 0, 1], dtype=np.int32), (1, 1, 0)])
def test_valid_action_containers(actions):
    envs = WingDeployVectorEnv(num_envs=3)
    envs.reset(seed=0)
    obs, *_ = envs.step(actions)
    assert obs[:, 9].tolist() == [float(a) for a in actions]


def test_step_before_reset_raises():
    envs = WingDeployVectorEnv(num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        envs.step(np.array([0, 1]))


def test_reset_options_apply_to_every_sub_env_and_are_validated():
    envs = WingDeployVectorEnv(num_envs=3, deadline=0.05)
    envs.reset(seed=0, options={"wind": [1.0, -2.0, 0.0], "launch_speed": 33.0})
    for _ in range(10):
        _, _, term, _, info = envs.step(np.zeros(3, dtype=np.int64))
    assert term.all()
    np.testing.assert_array_equal(info["scenario"]["wind"], [[1.0, -2.0, 0.0]] * 3)
    np.testing.assert_array_equal(info["scenario"]["launch_speed"], [33.0] * 3)
    with pytest.raises(ValueError, match="mass"):
        envs.reset(seed=0, options={"mass": 1.0})
    with pytest.raises(ValueError) as exc:
        envs.reset(seed=0, options={"launch_speed": math.nan})
    assert "launch_speed" in str(exc.value) and "nan" in str(exc.value)
    with pytest.raises(ValueError, match="seed"):
        envs.reset(seed=[1, 2])


# ---------------------------------------------------------------------------- properties
def test_observations_are_new_arrays_in_the_space_and_never_nan():
    envs = WingDeployVectorEnv(num_envs=4, **ALL)
    obs, info = envs.reset(seed=0)
    history = [(obs, obs.copy())]
    rng = np.random.default_rng(0)
    for _ in range(300):
        obs, rew, term, trunc, info = envs.step(rng.integers(0, 2, 4))
        assert obs.dtype == np.float32 and obs in envs.observation_space
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
        assert rew.dtype == np.float64 and term.dtype == np.bool_ and trunc.dtype == np.bool_
        for key in STEP_KEYS:
            assert key in info and len(info[key]) == 4
        for key in ("time", "hinge_angle", "hinge_rate", "roll_deg"):
            assert np.all(np.isfinite(info[key])), key
        for key in ("t_B", "t_C", "I_B", "I_C", "transmission_impulse", "peak_roll_deg"):
            if key in info:
                assert np.all(np.isfinite(info[key])), key
        assert not np.shares_memory(obs, history[-1][0])
        history.append((obs, obs.copy()))
    for o, c in history:
        assert o.tobytes() == c.tobytes()


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.name)
def test_same_seed_same_data(mode):
    def digest():
        envs = WingDeployVectorEnv(num_envs=3, autoreset_mode=mode, **ALL)
        rng = np.random.default_rng(3)
        obs, _ = envs.reset(seed=123)
        out = [obs.tobytes()]
        for _ in range(150):
            obs, rew, term, trunc, info = envs.step(rng.integers(0, 2, 3))
            out += [obs.tobytes(), rew.tobytes(), term.tobytes(), trunc.tobytes()]
            out.append(repr(sorted((k, repr(v)) for k, v in info.items())))
        return out

    a, b = digest(), digest()
    assert a == b


def test_seeds():
    envs = WingDeployVectorEnv(num_envs=3)
    _, i1 = envs.reset(seed=10)
    o_list, _ = envs.reset(seed=[10, 11, 12])
    o_int, _ = envs.reset(seed=10)
    assert o_list.tobytes() == o_int.tobytes()
    envs_b = WingDeployVectorEnv(num_envs=3, deadline=0.05)
    envs_b.reset(seed=10)
    for _ in range(10):
        _, _, _, _, info = envs_b.step(np.zeros(3, dtype=np.int64))
    winds = info["scenario"]["wind"]
    for i in range(3):
        _, single = WingDeployEnv().reset(seed=10 + i)
        np.testing.assert_array_equal(winds[i], single["scenario"]["wind"])
    assert len({tuple(w) for w in winds}) == 3
    # unseeded: a fresh random stream
    a = WingDeployVectorEnv(num_envs=2, deadline=0.05)
    a.reset()
    for _ in range(10):
        _, _, _, _, info_a = a.step(np.zeros(2, dtype=np.int64))
    assert not np.array_equal(info_a["scenario"]["wind"], winds[:2])


def test_render():
    envs = WingDeployVectorEnv(num_envs=2, render_mode="rgb_array")
    envs.reset(seed=0)
    envs.step(np.array([1, 0]))
    frames = envs.render()
    assert len(frames) == 2
    for f in frames:
        assert isinstance(f, np.ndarray) and f.dtype == np.uint8
        assert f.ndim == 3 and f.shape[2] == 3
    assert WingDeployVectorEnv(num_envs=2).render() is None


@pytest.mark.parametrize(
    "kwargs, steps",
    [({"deadline": 2.0, "roll_limit_deg": 180.0}, 400), ({"control_dt": 0.002}, 750)],
)
def test_vector_episode_length_follows_deadline_over_control_dt(kwargs, steps):
    from test_env import never_locking_wind

    envs = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    assert envs.unwrapped.max_episode_steps == steps + 10
    envs.reset(seed=0, options={"wind": list(never_locking_wind())})
    n_steps, terminated = 0, np.zeros(2, dtype=bool)
    while not terminated.any() and n_steps <= steps:
        _, _, terminated, truncated, infos = envs.step(np.zeros(2, dtype=np.int64))
        assert not truncated.any()
        n_steps += 1
    assert n_steps == steps and terminated.all()
    assert list(infos["failure"]) == ["deadline", "deadline"]
    envs.close()
