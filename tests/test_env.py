"""WingDeployEnv (deploy_env/WingDeploy-v2): the Gymnasium contract of the single environment.

Registration and arguments, spaces, reset options, episode end and info, rewards, bad input,
no NaN, determinism (also across processes), rendering, and the Gymnasium and SB3 checkers.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import math
import pickle
import re
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import deploy_env
import deploy_env.envs.batch as task
from deploy_env.envs.wing_deploy import WingDeployEnv
from deploy_env.physics.state import SPEED, STATE

ENV_ID = "deploy_env/WingDeploy-v2"
ROOT = Path(__file__).resolve().parents[1]
# the info contract (declared once, in deploy_env.envs.batch), shared by the vector env tests
STEP_KEYS = task.STEP_INFO_KEYS
FINAL_KEYS = task.FINAL_INFO_KEYS
SCENARIO_KEYS = task.SCENARIO_KEYS
# every documented configuration (docs/MODEL.md section 5, the WingDeployEnv docstring)
CONFIGS = {
    "default": {},
    "UD": {"configuration": "UD"},
    "elastic": {"stiffness": 500},
    "privileged": {"observation": "privileged"},
    "avionics": {"observation": "avionics"},
    "randomize": {"randomize": True},
    "gust_turbulence": {"wind": {"gust": True, "turbulence": True}},
    "all": {
        "configuration": "UD",
        "stiffness": 500,
        "observation": "privileged",
        "randomize": True,
        "wind": {"gust": True, "turbulence": True},
    },
}
CALM = {"wind": [0.0, 0.0, 0.0]}
# winds in which released wings (action 0) do not both lock: the first that works is used
NEVER_LOCKING = ([12.0, 15.0, 0.0], [0.0, 25.0, 0.0], [0.0, 30.0, 0.0], [12.0, 25.0, 0.0])


def run_episode(env, seed=None, options=None, policy=None, rng=None, max_steps=400):
    """One episode; returns (obs list, rewards, terminated, truncated, infos), obs[0] at reset."""
    obs, info = env.reset(seed=seed, options=options)
    observations, rewards, terms, truncs, infos = [obs], [], [], [], [info]
    for _ in range(max_steps):
        if policy is not None:
            a = policy(len(rewards))
        else:
            a = int(rng.integers(2))
        obs, r, term, trunc, info = env.step(a)
        observations.append(obs)
        rewards.append(r)
        terms.append(term)
        truncs.append(trunc)
        infos.append(info)
        if term or trunc:
            return observations, rewards, terms, truncs, infos
    raise AssertionError(f"episode did not end within {max_steps} steps")


def all_finite(value, path="info") -> None:
    """Every number anywhere in ``value`` (nested dicts, arrays, scalars) is finite."""
    if isinstance(value, dict):
        for k, v in value.items():
            all_finite(v, f"{path}[{k!r}]")
    elif isinstance(value, np.ndarray):
        if value.dtype.kind in "fc":
            assert np.all(np.isfinite(value)), f"{path} = {value!r} is not finite"
    elif isinstance(value, float | np.floating):
        assert math.isfinite(value), f"{path} = {value!r} is not finite"


def episode_digest(env, seeds, actions_seed=123) -> str:
    """sha256 over the raw bytes of obs, rewards, flags and infos of episodes (reset with seeds)."""
    h = hashlib.sha256()
    rng = np.random.default_rng(actions_seed)
    for s in seeds:
        obs, rewards, terms, truncs, infos = run_episode(env, seed=s, rng=rng)
        for o in obs:
            h.update(o.tobytes())
        h.update(np.asarray(rewards, dtype=np.float64).tobytes())
        h.update(bytes(terms) + bytes(truncs))
        h.update(repr(infos[-1]).encode())
        h.update(np.asarray([i["time"] for i in infos]).tobytes())
    return h.hexdigest()


@pytest.fixture(scope="module")
def env():
    e = WingDeployEnv()
    yield e
    e.close()


@pytest.fixture(scope="module")
def penv():
    """Privileged observation (the wind and airspeed are in it), elastic wings."""
    e = WingDeployEnv(observation="privileged", stiffness=500)
    yield e
    e.close()


# ---------------------------------------------------------------------------- registration
def test_registered_with_single_and_vector_entry_points():
    spec = gym.spec(ENV_ID)
    assert spec.entry_point == "deploy_env.envs.wing_deploy:WingDeployEnv"
    assert spec.vector_entry_point == "deploy_env.envs.vector:WingDeployVectorEnv"
    assert deploy_env.ENV_ID == ENV_ID
    # no registered TimeLimit: the env ends itself at its deadline (its safety net is its own)
    assert spec.max_episode_steps is None


def test_make_passes_arguments_to_the_environment():
    e = gym.make(
        ENV_ID,
        configuration="UD",
        stiffness=500,
        observation="privileged",
        deadline=1.0,
        roll_limit_deg=45.0,
        launch_speed=28.0,
        reward_weights={"time": 1.0},
        wind={"sidewind": (-5.0, 5.0)},
    )
    cfg = e.unwrapped.config
    assert cfg.params.configuration == "UD"
    assert cfg.params.wing_stiffness == 500.0
    assert cfg.observation == "privileged"
    assert (cfg.deadline, cfg.roll_limit_deg, cfg.launch_speed) == (1.0, 45.0, 28.0)
    assert cfg.reward.time == 1.0 and cfg.reward.success_bonus == 10.0
    assert cfg.wind.sidewind == (-5.0, 5.0)
    assert e.observation_space.shape == (27,)
    _, info = e.reset(seed=0)
    assert -5.0 <= info["scenario"]["wind"][1] <= 5.0
    assert info["scenario"]["launch_speed"] == 28.0
    e.close()


@pytest.mark.parametrize("maker", ["make", "class"])
def test_unknown_argument_is_refused_by_name(maker):
    with pytest.raises(TypeError, match="wingspan"):
        if maker == "make":
            gym.make(ENV_ID, wingspan=1.4)
        else:
            WingDeployEnv(wingspan=1.4)


@pytest.mark.parametrize(
    "kwargs, names",
    [
        ({"configuration": "XD"}, ["configuration", "'XD'", "LD", "UD"]),
        ({"stiffness": 50.0}, ["stiffness", "50", "100"]),
        ({"stiffness": "soft"}, ["stiffness", "'soft'", "rigid"]),
        ({"stiffness": math.nan}, ["stiffness", "nan", "100"]),
        ({"observation": "full"}, ["observation", "'full'", "sensors", "privileged"]),
        ({"deadline": 0.0}, ["deadline", "0.0", "0.05", "10"]),
        ({"deadline": math.inf}, ["deadline", "inf"]),
        ({"control_dt": 1.0}, ["control_dt", "1.0", "0.05"]),
        ({"roll_limit_deg": 0.0}, ["roll_limit_deg", "0.0", "180"]),
        ({"launch_speed": -5.0}, ["launch_speed", "-5.0", "60"]),
        ({"randomize": ["mass"]}, ["'mass'", "launch_speed"]),
        ({"randomize": {"air_density": (0.1, 1.0)}}, ["air_density", "0.1", "0.3"]),
        ({"reward_weights": {"speed": 1.0}}, ["speed", "time"]),
        ({"reward_weights": {"time": -1.0}}, ["time", "-1.0", "1e6"]),
        ({"wind": {"sidewind": (-100.0, 100.0)}}, ["sidewind", "-100", "60"]),
        ({"wind": {"gust_probability": 2.0}}, ["gust_probability", "2.0", "1"]),
        ({"render_mode": "human"}, ["render_mode", "'human'", "rgb_array"]),
    ],
)
def test_bad_argument_value_names_the_value_and_the_allowed_range(kwargs, names):
    with pytest.raises((ValueError, TypeError)) as exc:
        WingDeployEnv(**kwargs)
    for name in names:
        assert name in str(exc.value), f"{name!r} not in {str(exc.value)!r}"


# ---------------------------------------------------------------------------- spaces
@pytest.mark.parametrize("observation, dim", [("sensors", 13), ("privileged", 27)])
def test_spaces(observation, dim):
    e = WingDeployEnv(observation=observation)
    assert e.action_space == spaces.Discrete(2)
    box = e.observation_space
    assert isinstance(box, spaces.Box)
    assert box.shape == (dim,) and box.dtype == np.float32
    assert np.all(np.isfinite(box.low)) and np.all(np.isfinite(box.high))
    assert np.all(box.low < box.high)
    obs, _ = e.reset(seed=0)
    assert obs.shape == (dim,) and obs.dtype == np.float32


def test_observations_are_in_the_space_and_new_arrays_every_step(env):
    obs, rewards, terms, truncs, infos = run_episode(env, seed=4, rng=np.random.default_rng(0))
    copies = [o.copy() for o in obs]
    assert len(obs) > 10
    for a, b in zip(obs[:-1], obs[1:], strict=True):
        assert a is not b and not np.shares_memory(a, b)
    for o in obs:
        assert o in env.observation_space, o
    env.reset(seed=5)
    env.step(0)
    # nothing handed out before was changed afterwards (by later steps or the next reset)
    for o, c in zip(obs, copies, strict=True):
        np.testing.assert_array_equal(o, c)
    # the observation is not a view of internal state either: writing to it changes nothing
    env.reset(seed=5)
    o, *_ = env.step(0)
    o[:] = 7.0
    env.reset(seed=5)
    o2, *_ = env.step(0)
    assert not np.any(o2 == 7.0)


def test_observation_matches_info_and_the_documented_table(env):
    gamma0 = env.config.params.gamma0
    deadline = env.config.deadline
    obs, rewards, terms, truncs, infos = run_episode(env, seed=2, rng=np.random.default_rng(2))
    for o, info in zip(obs, infos, strict=True):
        np.testing.assert_allclose(o[0:2], info["hinge_angle"] / gamma0, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(o[2:4], info["hinge_rate"] / 20.0, rtol=1e-6, atol=1e-6)
        assert o[7] * 180.0 == pytest.approx(info["roll_deg"], abs=1e-3)
        assert o[9] == float(info["transmission_engaged"])
        np.testing.assert_array_equal(o[10:12], info["locked"].astype(np.float32))
        assert o[12] == pytest.approx(info["time"] / deadline, abs=1e-6)


def test_action_sets_the_transmission_at_the_start_of_each_interval(env):
    env.reset(seed=0, options=CALM)
    dt = env.config.control_dt
    for k, a in enumerate([1, 1, 0, 0, 1, 0]):
        obs, _, term, _, info = env.step(a)
        assert not term
        assert info["transmission_engaged"] is bool(a)
        assert obs[9] == a
        assert info["time"] == pytest.approx((k + 1) * dt, abs=1e-12)


# ---------------------------------------------------------------------------- reset options
def test_pinned_wind_fixes_the_episode_whatever_the_seed(penv):
    wind = [3.0, -7.5, 1.0]
    a = run_episode(penv, seed=1, options={"wind": wind}, policy=lambda k: k % 2)
    b = run_episode(penv, seed=99, options={"wind": wind}, policy=lambda k: k % 2)
    np.testing.assert_allclose(a[0][0][13:16] * 20.0, wind, rtol=1e-6)
    np.testing.assert_array_equal(a[4][-1]["scenario"]["wind"], wind)
    assert len(a[0]) == len(b[0])
    for oa, ob in zip(a[0], b[0], strict=True):
        np.testing.assert_array_equal(oa, ob)
    assert a[1] == b[1]
    # while unpinned, the seeds draw different winds
    _, i1 = penv.reset(seed=1)
    _, i2 = penv.reset(seed=99)
    assert not np.array_equal(i1["scenario"]["wind"], i2["scenario"]["wind"])


@pytest.mark.parametrize("config", ["default", "elastic", "avionics", "all"])
def test_step_info_from_the_kernel_row_is_the_batch_step_info(config):
    """The single env reads its step info from the kernel's output row (with the outcome, in
    one call): key for key, type for type and bit for bit the batch's ``step_info(0)``, which
    computes it from the state arrays; its arrays are the info's own."""
    env = gym.make(ENV_ID, **CONFIGS[config]).unwrapped
    rng = np.random.default_rng(5)
    env.reset(seed=11)
    ended = 0
    for _ in range(300):
        *_, terminated, truncated, info = env.step(int(rng.integers(2)))
        ref = env._batch.step_info(0)
        assert list(info)[: len(STEP_KEYS)] == list(ref) == list(STEP_KEYS)
        for key in STEP_KEYS:
            got, want = info[key], ref[key]
            assert type(got) is type(want), key
            if isinstance(want, np.ndarray):
                assert (got.dtype, got.shape) == (want.dtype, want.shape), key
                assert got.tobytes() == want.tobytes(), key
                assert not np.shares_memory(got, env._batch.X), key
            else:
                assert got == want, key
        assert not np.shares_memory(info["hinge_angle"], info["hinge_rate"])
        if terminated or truncated:
            ended += 1
            env.reset()
    assert ended >= 2


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_a_copy_steps_as_the_original_and_apart_from_it(how):
    """A deep copy (or a pickled and loaded env) continues the episode exactly as the original
    does, and stepping one leaves the other alone."""
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=3)
    for _ in range(5):
        env.step(1)
    twin = copy.deepcopy(env) if how == "deepcopy" else pickle.loads(pickle.dumps(env))
    start = env.state
    for k in range(8):
        got, want = twin.step(k % 2), env.step(k % 2)
        assert got[0].tobytes() == want[0].tobytes() and got[1] == want[1]
        assert twin.state.tobytes() == env.state.tobytes()
    before = env.state
    twin.step(1)
    assert env.state.tobytes() == before.tobytes() and not np.array_equal(env.state, start)


def test_reset_info_reports_the_scenario(env):
    _, info = env.reset(seed=0, options={"wind": [1.0, 2.0, 3.0], "launch_speed": 31.0})
    assert tuple(info) == STEP_KEYS + ("scenario",)  # the declared keys, in order
    _, _, _, _, step = env.step(0)
    assert tuple(step) == STEP_KEYS
    scen = info["scenario"]
    assert set(SCENARIO_KEYS) <= set(scen)
    np.testing.assert_array_equal(scen["wind"], [1.0, 2.0, 3.0])
    assert scen["launch_speed"] == 31.0
    assert scen["gust"] is None and scen["turbulence"] is None
    assert scen["stiffness"] == "rigid"


@pytest.mark.parametrize(
    "name, value, other",
    [
        ("launch_speed", 25.0, 35.0),
        ("air_density", 0.95, 1.2),
        ("spring_preload", 0.6, 1.4),
        ("stiffness", 300.0, 3000.0),
    ],
)
def test_pinned_quantities_reach_the_scenario_and_the_physics(penv, name, value, other):
    opts = dict(CALM, **{name: value})
    a = run_episode(penv, seed=0, options=opts, policy=lambda k: 0)
    b = run_episode(penv, seed=0, options=dict(CALM, **{name: other}), policy=lambda k: 0)
    assert a[4][0]["scenario"][name] == value
    assert a[4][-1]["scenario"][name] == value
    assert b[4][-1]["scenario"][name] == other
    # a different value gives a different deployment (same seed, same actions)
    n = min(len(a[0]), len(b[0]))
    assert any(not np.array_equal(a[0][k], b[0][k]) for k in range(1, n))
    if name == "launch_speed":  # no wind: the airspeed along a1 is the launch speed
        assert a[0][0][16] * 40.0 == pytest.approx(value, rel=1e-6)
    # the next reset without options goes back to the environment's own values
    _, info = penv.reset(seed=0)
    assert (
        info["scenario"][name]
        == {
            "launch_speed": 30.0,
            "air_density": 1.225,
            "spring_preload": 1.0,
            "stiffness": 500.0,
        }[name]
    )


def test_pinned_gust_blows_at_the_aircraft(penv):
    gust = {"peak": [0.0, 10.0, 0.0], "start": 0.5, "half_length": 2.0}
    obs, _, _, _, infos = run_episode(
        penv, seed=0, options=dict(CALM, gust=gust), policy=lambda k: 0
    )
    east = np.array([o[14] * 20.0 for o in obs])
    assert east[0] == 0.0
    assert east.max() == pytest.approx(10.0, abs=0.5)
    scen = infos[-1]["scenario"]
    np.testing.assert_array_equal(scen["gust"]["peak"], gust["peak"])
    assert (scen["gust"]["start"], scen["gust"]["half_length"]) == (0.5, 2.0)
    # gust=None switches off a gust that the distribution would draw
    e = WingDeployEnv(observation="privileged", wind={"gust": True})
    _, info = e.reset(seed=0)
    assert info["scenario"]["gust"] is not None
    obs, _, _, _, infos = run_episode(e, seed=0, options={"gust": None}, policy=lambda k: 0)
    assert infos[-1]["scenario"]["gust"] is None


def test_pinned_turbulence_makes_the_wind_fluctuate(penv):
    turb = {"w20": 15.0, "altitude": 50.0}
    obs, _, _, _, infos = run_episode(
        penv, seed=0, options=dict(CALM, turbulence=turb), policy=lambda k: 0
    )
    w = np.array([o[13:16] * 20.0 for o in obs])
    assert np.all(w.std(axis=0) > 0.05)
    assert infos[-1]["scenario"]["turbulence"] == turb
    calm = run_episode(penv, seed=0, options=CALM, policy=lambda k: 0)[0]
    assert np.all(np.array([o[13:16] for o in calm]) == 0.0)


def test_randomize_draws_within_the_documented_ranges_and_options_override_it():
    e = WingDeployEnv(stiffness=500, randomize=True)
    seen = {name: set() for name in task.RANDOMIZE_DEFAULTS}
    for s in range(8):
        _, info = e.reset(seed=s)
        for name, (lo, hi) in task.RANDOMIZE_DEFAULTS.items():
            v = info["scenario"][name]
            assert lo <= v <= hi, (name, v)
            seen[name].add(v)
    assert all(len(v) == 8 for v in seen.values())
    _, info = e.reset(seed=0, options={"air_density": 1.0, "stiffness": 800.0})
    assert info["scenario"]["air_density"] == 1.0 and info["scenario"]["stiffness"] == 800.0


def test_unknown_reset_option_is_refused_by_name(env):
    with pytest.raises(ValueError, match="mass"):
        env.reset(seed=0, options={"mass": 2.0})
    with pytest.raises(ValueError, match="options must be None or a dict"):
        env.reset(seed=0, options=[("wind", [0, 0, 0])])


@pytest.mark.parametrize(
    "options, names",
    [
        ({"launch_speed": math.nan}, ["launch_speed", "nan", "[0, 60]"]),
        ({"launch_speed": math.inf}, ["launch_speed", "inf", "[0, 60]"]),
        ({"launch_speed": -1.0}, ["launch_speed", "-1.0", "[0, 60]"]),
        ({"launch_speed": 61.0}, ["launch_speed", "61.0", "[0, 60]"]),
        ({"launch_speed": "fast"}, ["launch_speed", "'fast'", "[0, 60]"]),
        ({"air_density": 0.1}, ["air_density", "0.1", "[0.3, 1.5]"]),
        ({"air_density": -math.inf}, ["air_density", "-inf", "[0.3, 1.5]"]),
        ({"spring_preload": -0.5}, ["spring_preload", "-0.5", "[0, 5]"]),
        ({"stiffness": 50.0}, ["stiffness", "50.0", "[100, 100000]"]),
        ({"stiffness": math.nan}, ["stiffness", "nan", "[100, 100000]"]),
        ({"wind": [math.nan, 0.0, 0.0]}, ["wind", "nan", "60"]),
        ({"wind": [0.0, 0.0, 61.0]}, ["wind", "61.0", "60"]),
        ({"wind": [0.0, 1.0]}, ["wind", "[0.0, 1.0]", "(3,)"]),
        ({"wind": "north"}, ["wind", "'north'", "(3,)"]),
        (
            {"gust": {"peak": [0.0, 100.0, 0.0], "start": 0.0, "half_length": 5.0}},
            ["gust", "100.0", "60"],
        ),
        (
            {"gust": {"peak": [0.0, 1.0, 0.0], "start": 0.0, "half_length": -5.0}},
            ["half_length", "-5.0", "> 0"],
        ),
        (
            {"gust": {"peak": [0.0, 1.0, 0.0], "start": math.nan, "half_length": 5.0}},
            ["start", "nan"],
        ),
        ({"gust": {"peak": [0.0, 1.0, 0.0]}}, ["gust", "start", "half_length"]),
        ({"turbulence": {"w20": -1.0}}, ["w20", "-1.0", "[0, 60]"]),
        ({"turbulence": {"w20": math.nan}}, ["w20", "nan", "[0, 60]"]),
        ({"turbulence": {"w20": 5.0, "altitude": 1000.0}}, ["altitude", "1000.0", "304.8"]),
    ],
)
def test_bad_reset_option_names_the_value_and_the_allowed_range(penv, options, names):
    with pytest.raises(ValueError) as exc:
        penv.reset(seed=0, options=options)
    for name in names:
        assert name in str(exc.value), f"{name!r} not in {str(exc.value)!r}"


def test_stiffness_option_needs_elastic_wings(env):
    with pytest.raises(ValueError, match="stiffness"):
        env.reset(seed=0, options={"stiffness": 500.0})


# ---------------------------------------------------------------------------- episode end
def check_final_info(info, success):
    for key in STEP_KEYS + FINAL_KEYS:
        assert key in info, key
    assert info["success"] is success
    assert set(SCENARIO_KEYS) <= set(info["scenario"])
    for key in ("t_B", "t_C", "I_B", "I_C", "transmission_impulse", "peak_roll_deg"):
        assert isinstance(info[key], float), key
    for key in ("slip_time", "slip_energy"):
        assert isinstance(info[key], float) and info[key] >= 0.0, key


def test_success_when_both_wings_lock(env):
    obs, rewards, terms, truncs, infos = run_episode(env, seed=0, options=CALM, policy=lambda k: 1)
    info = infos[-1]
    assert terms[-1] is True and truncs[-1] is False
    assert not any(terms[:-1]) and not any(truncs)
    check_final_info(info, True)
    assert info["failure"] is None
    assert info["locked"].tolist() == [True, True]
    np.testing.assert_array_equal(obs[-1][10:12], [1.0, 1.0])
    assert 0.0 < info["t_B"] <= info["time"] and 0.0 < info["t_C"] <= info["time"]
    assert info["completion_time"] == max(info["t_B"], info["t_C"])
    # the lock impulses stop the wings: negative (note Eqs. 14-15)
    assert info["I_B"] < 0.0 and info["I_C"] < 0.0
    assert rewards[-1] > 5.0  # the success bonus (10) on the last step
    # no step before the end carried the final info
    for i in infos[1:-1]:
        assert "success" not in i and "failure" not in i


def test_deadline_failure():
    e = gym.make(ENV_ID, deadline=0.05)
    obs, rewards, terms, truncs, infos = run_episode(e, seed=0, policy=lambda k: 0)
    assert len(rewards) == 10 and terms[-1] is True and truncs[-1] is False
    check_final_info(infos[-1], False)
    assert infos[-1]["failure"] == "deadline"
    assert infos[-1]["completion_time"] == -1.0
    assert infos[-1]["t_B"] == -1.0 and infos[-1]["t_C"] == -1.0
    assert rewards[-1] < -9.0  # the failure penalty (10)


@functools.cache
def never_locking_wind() -> tuple:
    e = WingDeployEnv()
    for wind in NEVER_LOCKING:
        *_, infos = run_episode(e, seed=0, options={"wind": wind}, policy=lambda k: 0)
        if infos[-1]["failure"] == "deadline":
            return tuple(wind)
    raise AssertionError(f"released wings locked in every wind of {NEVER_LOCKING}")


def test_default_deadline_ends_the_episode_after_1_5_s():
    wind = list(never_locking_wind())
    e = gym.make(ENV_ID)
    obs, rewards, terms, truncs, infos = run_episode(
        e, seed=0, options={"wind": wind}, policy=lambda k: 0
    )
    info = infos[-1]
    check_final_info(info, False)
    assert info["failure"] == "deadline"
    assert not info["locked"].all()
    for wing in "BC":
        assert (info["t_" + wing] > 0.0) == bool(info["locked"]["BC".index(wing)])
        if info["t_" + wing] < 0.0:
            assert info["t_" + wing] == -1.0
    assert len(rewards) == 300 and info["time"] == pytest.approx(1.5)
    assert terms[-1] is True and truncs[-1] is False
    assert not any(terms[:-1])


def test_sidewind_from_the_other_side_mirrors_the_deployment(env):
    a = run_episode(env, seed=0, options={"wind": [0.0, 15.0, 0.0]}, policy=lambda k: 0)
    b = run_episode(env, seed=0, options={"wind": [0.0, -15.0, 0.0]}, policy=lambda k: 0)
    assert len(a[1]) == len(b[1])
    for oa, ob in zip(a[0], b[0], strict=True):
        np.testing.assert_allclose(oa[[1, 0, 3, 2]], ob[[0, 1, 2, 3]], atol=1e-5)
        assert oa[7] == pytest.approx(-ob[7], abs=1e-5)  # roll
    assert a[4][-1]["t_B"] == pytest.approx(b[4][-1]["t_C"], abs=1e-9)


@pytest.mark.parametrize("observation", ["sensors", "avionics", "privileged"])
def test_mirror_image_of_the_observation_is_the_mirrored_deployments(observation):
    """observation.mirror_image maps every entry of every set (B <-> C, the a2 components,
    roll, sideslip, torque) onto the observation of the deployment in the mirrored sidewind,
    along a policy that engages and releases (the transmission's torque is nonzero)."""
    from deploy_env.envs.observation import mirror_image

    e = WingDeployEnv(observation=observation, sensor_noise=False)
    index, sign = mirror_image(observation)
    assert np.array_equal(index[index], np.arange(index.size))  # an involution

    def engage_then_release(k):
        return int(k < 30)

    wind = [-4.0, 14.0, 1.0]
    a = run_episode(e, seed=3, options={"wind": wind}, policy=engage_then_release)
    b = run_episode(
        e, seed=3, options={"wind": [wind[0], -wind[1], wind[2]]}, policy=engage_then_release
    )
    oa, ob = np.array(a[0]), np.array(b[0])
    assert oa.shape == ob.shape and np.abs(oa[:, 0] - oa[:, 1]).max() > 0.05
    np.testing.assert_allclose(oa[:, index] * sign, ob, atol=2e-5)
    moving = np.abs(oa).max(axis=0) > 1e-3  # entries that do not stay at 0 (the check bites)
    flipped = sign < 0
    assert (moving & flipped).sum() >= (3 if observation == "sensors" else 5)


def test_roll_limit_failure():
    e = gym.make(ENV_ID, roll_limit_deg=2.0)
    obs, rewards, terms, truncs, infos = run_episode(
        e, seed=0, options={"wind": [0.0, 15.0, 0.0]}, policy=lambda k: 0
    )
    info = infos[-1]
    check_final_info(info, False)
    assert info["failure"] == "roll_limit"
    assert info["peak_roll_deg"] > 2.0
    assert terms[-1] is True and rewards[-1] < -9.0


@pytest.mark.parametrize(
    "index, value",
    [(STATE.U + SPEED.W, 250.0), (STATE.U + SPEED.W + 2, -250.0), (STATE.U + SPEED.U9, 300.0)],
    ids=["roll_rate", "yaw_rate", "hinge_rate_B"],
)
def test_state_out_of_range_failure_with_a_bounded_observation(index, value):
    """A tumbling aircraft (state pushed beyond the observation bounds) ends the episode."""
    e = WingDeployEnv()
    e.reset(seed=0, options=CALM)
    for _ in range(3):
        e.step(1)
    e._batch.X[0, index] = value  # white box: no public way to make the aircraft tumble
    obs, reward, term, trunc, info = e.step(1)
    assert term is True and trunc is False
    assert info["failure"] == "state_out_of_range" and info["success"] is False
    assert obs in e.observation_space and np.all(np.isfinite(obs))
    assert math.isfinite(reward) and reward < -9.0
    all_finite(info)


@pytest.mark.parametrize(
    "index, value",
    [(STATE.U + SPEED.W, 1e200), (STATE.U + SPEED.U9, 1e200), (STATE.U, 1e300), (3, 1e200)],
    ids=["roll_rate", "hinge_rate_B", "velocity", "quaternion"],
)
def test_diverging_integration_ends_the_episode_instead_of_raising(index, value):
    """A finite state from which the integration overflows (a blow-up within the step) must
    end the episode with failure="state_out_of_range" (task.py checks for non-finite
    states), not raise from inside the compiled physics; no NaN may reach the agent."""
    e = WingDeployEnv()
    e.reset(seed=0, options=CALM)
    for _ in range(3):
        e.step(1)
    e._batch.X[0, index] = value  # white box: finite, but the dynamics overflow from here
    obs, reward, term, trunc, info = e.step(1)
    assert term is True and info["failure"] == "state_out_of_range"
    assert np.all(np.isfinite(obs)) and obs in e.observation_space
    assert math.isfinite(reward)
    all_finite(info)


def test_step_before_reset_and_after_the_end_raise():
    e = WingDeployEnv()
    with pytest.raises(RuntimeError, match="reset"):
        e.step(0)
    e = gym.make(ENV_ID, deadline=0.05)
    with pytest.raises(gym.error.ResetNeeded):
        e.step(0)
    run_episode(e, seed=0, policy=lambda k: 0)
    with pytest.raises(RuntimeError, match="reset"):
        e.step(0)
    with pytest.raises(RuntimeError, match="reset"):
        e.step(1)
    e.reset()
    e.step(0)  # fine again


@pytest.mark.parametrize(
    "kwargs, steps",
    [
        ({}, 300),
        ({"deadline": 2.0, "roll_limit_deg": 180.0}, 400),
        ({"control_dt": 0.002}, 750),
        ({"deadline": 0.31}, 62),
    ],
)
def test_episode_length_follows_deadline_over_control_dt(kwargs, steps):
    # the step limit is derived from the config: the deadline ends the episode, with its info
    e = gym.make(ENV_ID, **kwargs)
    assert e.unwrapped.max_episode_steps == steps + 10
    wind = list(never_locking_wind())
    obs, rewards, terms, truncs, infos = run_episode(
        e, seed=0, options={"wind": wind}, policy=lambda k: 0, max_steps=steps + 20
    )
    assert terms[-1] is True and truncs[-1] is False
    assert len(rewards) == steps
    assert infos[-1]["failure"] == "deadline"
    assert infos[-1]["time"] == pytest.approx(e.unwrapped.config.deadline)
    e.close()


def test_no_control_interval_outlasts_the_deadline():
    """The argument ranges themselves keep control_dt <= deadline (no check of the pair is
    needed): the longest control interval over the shortest deadline is one step."""
    from deploy_env.envs.config import ARGUMENT_RANGES

    longest_dt, shortest_deadline = ARGUMENT_RANGES["control_dt"][1], ARGUMENT_RANGES["deadline"][0]
    assert longest_dt <= shortest_deadline
    e = gym.make(ENV_ID, control_dt=longest_dt, deadline=shortest_deadline)
    assert e.unwrapped.config.max_steps == 1
    e.close()


def test_make_time_limit_still_truncates():
    e = gym.make(ENV_ID, max_episode_steps=40)
    obs, rewards, terms, truncs, infos = run_episode(e, seed=0, options=CALM, policy=lambda k: 0)
    assert len(rewards) == 40 and truncs[-1] is True and "failure" not in infos[-1]


def test_params_argument_is_respected():
    from deploy_env.physics.params import AircraftParams

    p = AircraftParams(configuration="UD", wing_stiffness=500.0, spring_preload=1.1)
    e = gym.make(ENV_ID, params=p)
    assert e.unwrapped.config.params == p
    assert e.observation_space.shape == (13,)
    _, info = e.reset(seed=0)
    assert info["scenario"]["stiffness"] == 500.0 and info["scenario"]["spring_preload"] == 1.1
    # agreeing shorthands are fine, conflicting ones are refused
    assert WingDeployEnv(params=p, configuration="UD", stiffness=500.0).config.params == p
    with pytest.raises(ValueError, match="conflicts with params.configuration"):
        WingDeployEnv(params=p, configuration="LD")
    with pytest.raises(ValueError, match="conflicts with params.wing_stiffness"):
        WingDeployEnv(params=p, stiffness="rigid")


def test_types_of_the_step_results(env):
    obs, rewards, terms, truncs, infos = run_episode(env, seed=3, rng=np.random.default_rng(3))
    for r, te, tr, info in zip(rewards, terms, truncs, infos[1:], strict=True):
        assert type(r) is float
        assert type(te) is bool and type(tr) is bool
        assert type(info["time"]) is float and type(info["roll_deg"]) is float
        assert type(info["transmission_engaged"]) is bool
        assert info["hinge_angle"].shape == (2,) and info["hinge_rate"].shape == (2,)
        assert info["locked"].shape == (2,) and info["locked"].dtype == np.bool_
    assert type(infos[-1]["success"]) is bool


def test_rewards_add_up_to_the_documented_weights():
    w = {
        "success_bonus": 7.0,
        "failure_penalty": 3.0,
        "time": 2.0,
        "lock_impulse": 1.5,
        "transmission_impulse": 4.0,
        "peak_roll": 0.1,
    }
    e = WingDeployEnv(reward_weights=w)
    rng = np.random.default_rng(7)
    outcomes = set()
    for seed in range(12):
        obs, rewards, terms, truncs, infos = run_episode(e, seed=seed, rng=rng)
        info = infos[-1]
        locks = sum(abs(info[k]) for k in ("I_B", "I_C") if info["t_" + k[-1]] >= 0.0)
        expected = (
            -w["time"] * e.config.control_dt * len(rewards)
            - w["lock_impulse"] * locks
            - w["transmission_impulse"] * info["transmission_impulse"]
            - w["peak_roll"] * info["peak_roll_deg"]
            + (w["success_bonus"] if info["success"] else -w["failure_penalty"])
        )
        assert sum(rewards) == pytest.approx(expected, rel=1e-9, abs=1e-9)
        outcomes.add(info["success"])
    # a sure failure: uncoupled in a 20 m/s sidewind (the uncoupled limit is 14.75 m/s)
    obs, rewards, terms, truncs, infos = run_episode(
        e, seed=0, options={"wind": (0.0, 20.0, 0.0)}, policy=lambda k: 0
    )
    info = infos[-1]
    locks = sum(abs(info[k]) for k in ("I_B", "I_C") if info["t_" + k[-1]] >= 0.0)
    expected = (
        -w["time"] * e.config.control_dt * len(rewards)
        - w["lock_impulse"] * locks
        - w["peak_roll"] * info["peak_roll_deg"]
        - w["failure_penalty"]
    )
    assert not info["success"] and info["failure"] == "deadline"
    assert sum(rewards) == pytest.approx(expected, rel=1e-9, abs=1e-9)
    outcomes.add(info["success"])
    assert outcomes == {True, False}, "want both successes and failures among the episodes"


# ---------------------------------------------------------------------------- bad actions
@pytest.mark.parametrize(
    "action, shown",
    [
        (2, "2"),
        (-1, "-1"),
        (0.5, "0.5"),
        (1.0, "1.0"),
        (np.float32(1.0), "1.0"),
        (True, "True"),
        ("1", "'1'"),
        (None, "None"),
        (np.array([1]), "(1,)"),
        (np.array([0, 1]), "(2,)"),
        (np.array(1.0), "float64"),
        (np.int64(5), "5"),
    ],
)
def test_action_outside_the_space_names_the_value_and_the_range(env, action, shown):
    env.reset(seed=0)
    with pytest.raises(ValueError) as exc:
        env.step(action)
    msg = str(exc.value)
    assert shown in msg, msg
    assert re.search(r"\{0, (\.\.\., )?1\}", msg), msg
    env.step(0)  # the failed step did not end or break the episode


@pytest.mark.parametrize("action", [0, 1, np.int64(1), np.int32(0), np.array(1), np.uint8(1)])
def test_valid_action_types(env, action):
    env.reset(seed=0)
    env.step(action)


# ---------------------------------------------------------------------------- no NaN
@settings(
    max_examples=12,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    wind=st.tuples(*[st.floats(-60.0, 60.0)] * 3),
    launch_speed=st.floats(0.0, 60.0),
    air_density=st.floats(0.3, 1.5),
    spring_preload=st.floats(0.0, 5.0),
    stiffness=st.floats(100.0, 1e5),
    gust=st.none() | st.tuples(st.floats(-60.0, 60.0), st.floats(0.0, 20.0), st.floats(0.5, 30)),
    w20=st.none() | st.floats(0.0, 60.0),
    seed=st.integers(0, 2**31 - 1),
)
def test_no_nan_ever_reaches_obs_reward_or_info(
    penv, wind, launch_speed, air_density, spring_preload, stiffness, gust, w20, seed
):
    options = {
        "wind": list(wind),
        "launch_speed": launch_speed,
        "air_density": air_density,
        "spring_preload": spring_preload,
        "stiffness": stiffness,
        "gust": None
        if gust is None
        else {"peak": [0.0, gust[0], 0.0], "start": gust[1], "half_length": gust[2]},
        "turbulence": None if w20 is None else {"w20": w20, "altitude": 50.0},
    }
    obs, rewards, terms, truncs, infos = run_episode(
        penv, seed=seed, options=options, rng=np.random.default_rng(seed)
    )
    for o in obs:
        assert np.all(np.isfinite(o)) and o in penv.observation_space
    assert all(math.isfinite(r) for r in rewards)
    for info in infos:
        all_finite(info)
    assert infos[-1]["failure"] in (None, *task.FAILURES)


# ---------------------------------------------------------------------------- determinism
@pytest.mark.parametrize("config", ["default", "all", "avionics"])
def test_same_seed_same_episodes_bit_for_bit(config):
    kwargs = CONFIGS[config]
    d1 = episode_digest(WingDeployEnv(**kwargs), [11, None, None])
    d2 = episode_digest(WingDeployEnv(**kwargs), [11, None, None])
    assert d1 == d2
    # the seed matters
    assert episode_digest(WingDeployEnv(**kwargs), [12, None, None]) != d1


def test_reset_with_a_seed_restarts_the_random_stream(env):
    _, a = env.reset(seed=5)
    _, b = env.reset()
    _, c = env.reset(seed=5)
    _, d = env.reset()
    np.testing.assert_array_equal(a["scenario"]["wind"], c["scenario"]["wind"])
    np.testing.assert_array_equal(b["scenario"]["wind"], d["scenario"]["wind"])
    assert not np.array_equal(a["scenario"]["wind"], b["scenario"]["wind"])


def test_unseeded_environments_differ():
    _, a = WingDeployEnv().reset()
    _, b = WingDeployEnv().reset()
    assert not np.array_equal(a["scenario"]["wind"], b["scenario"]["wind"])


def vector_digest(kwargs, seed=31, n=3, steps=120) -> str:
    """sha256 over everything a WingDeployVectorEnv hands out in ``steps`` random steps."""
    from deploy_env.envs.vector import WingDeployVectorEnv

    envs = WingDeployVectorEnv(num_envs=n, **kwargs)
    rng = np.random.default_rng(seed)
    h = hashlib.sha256()
    obs, info = envs.reset(seed=seed)
    h.update(obs.tobytes())
    for _ in range(steps):
        obs, rew, term, trunc, info = envs.step(rng.integers(0, 2, n))
        for a in (obs, rew, term, trunc, info["time"], info["hinge_angle"]):
            h.update(np.ascontiguousarray(a).tobytes())
        h.update(repr(sorted(info)).encode())
    return h.hexdigest()


SUBPROCESS = """
import sys
sys.path[:0] = [{package_root!r}, {tests!r}]
from test_env import CONFIGS, episode_digest, vector_digest
from deploy_env.envs.wing_deploy import WingDeployEnv
print(episode_digest(WingDeployEnv(**CONFIGS[{config!r}]), [21, None]))
print(vector_digest(CONFIGS[{config!r}]))
"""


@pytest.mark.slow
@pytest.mark.parametrize("config", ["default", "all", "avionics"])
def test_same_seed_same_episode_in_another_process(config):
    here = [
        episode_digest(WingDeployEnv(**CONFIGS[config]), [21, None]),
        vector_digest(CONFIGS[config]),
    ]
    assert vector_digest(CONFIGS[config]) == here[1]  # and in this process, again
    # the child imports the same deploy_env as this process
    package_root = str(Path(deploy_env.__file__).resolve().parents[1])
    code = SUBPROCESS.format(package_root=package_root, tests=str(ROOT / "tests"), config=config)
    out = subprocess.run(
        [sys.executable, "-c", code],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert out.stdout.strip().splitlines()[-2:] == here


# ---------------------------------------------------------------------------- render
def test_render_rgb_array():
    e = gym.make(ENV_ID, render_mode="rgb_array")
    e.reset(seed=0)
    frames = [e.render()]
    for _ in range(20):
        e.step(1)
    frames.append(e.render())
    for f in frames:
        assert isinstance(f, np.ndarray) and f.dtype == np.uint8
        assert f.ndim == 3 and f.shape[2] == 3 and f.shape[0] > 16 and f.shape[1] > 16
        assert f.min() < f.max()  # not a blank frame
    assert frames[0].shape == frames[1].shape
    assert not np.array_equal(frames[0], frames[1])  # the wings moved
    e.close()


def test_render_without_render_mode_warns_and_returns_none():
    e = WingDeployEnv()
    e.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert e.render() is None


# ---------------------------------------------------------------------------- checkers
@pytest.mark.parametrize("config", list(CONFIGS))
def test_gymnasium_and_sb3_env_checkers_pass_without_warnings(config):
    from gymnasium.utils.env_checker import check_env as gym_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(gym.make(ENV_ID, **CONFIGS[config]).unwrapped)
        # through make: the checker needs the spec to try the render modes
        gym_check_env(gym.make(ENV_ID, render_mode="rgb_array", **CONFIGS[config]).unwrapped)
        sb3_check_env(WingDeployEnv(**CONFIGS[config]), warn=True)
        sb3_check_env(WingDeployEnv(render_mode="rgb_array", **CONFIGS[config]), warn=True)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("config", ["default", "all"])
def test_made_env_runs_episodes_without_warnings(config):
    """gym.make adds the passive checker, which warns on any contract violation it sees."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        e = gym.make(ENV_ID, render_mode="rgb_array", **CONFIGS[config])
        rng = np.random.default_rng(0)
        for s in range(3):
            run_episode(e, seed=s, rng=rng)
        e.render()
        e.close()
    assert [str(w.message) for w in caught] == []


# ---------------------------------------------------------------------------- observation table
def test_docstring_observation_table_is_the_generated_one():
    from deploy_env.envs.observation import observation_markdown

    doc = "\n".join(line.strip() for line in WingDeployEnv.__doc__.splitlines())
    assert observation_markdown() in doc


def test_observation_table_gives_indices_names_and_sizes():
    from deploy_env.envs import observation as ob

    assert ob.observation_set_of_size(13) == "sensors"
    assert ob.observation_set_of_size(np.int64(27)) == "privileged"
    assert ob.observation_set_of_size(20) == "avionics"
    for bad in (12, 13.0, True, "13"):
        with pytest.raises(ValueError, match=r"observation size must be one of \[13, 20, 27\]"):
            ob.observation_set_of_size(bad)
    names = ob.observation_names("privileged")
    assert [getattr(ob.OBS, n.upper()) for n in names] == list(range(27))
    assert tuple(r[0] for r in ob.OBS_SENSORS) == ob.observation_names("sensors")
    # the indices address the env's observation: q9 / gamma0 at OBS.HINGE_ANGLE_B, time last
    e = WingDeployEnv(observation="privileged")
    obs, _ = e.reset(seed=0, options=CALM)
    for _ in range(20):
        obs, *_ = e.step(1)
    x = e.state
    g0 = e.config.params.gamma0
    assert obs[ob.OBS.HINGE_ANGLE_B] == pytest.approx(x[STATE.Q9] / g0, rel=1e-6)
    assert obs[ob.OBS.TIME] == pytest.approx(20 * 0.005 / 1.5, rel=1e-6)
    np.testing.assert_allclose(obs[ob.OBS.QUAT_W : ob.OBS.QUAT_Z + 1], x[3:7], rtol=1e-6)
    # calm air: the airspeed in A is the velocity in A
    np.testing.assert_allclose(
        obs[ob.OBS.AIRSPEED_A1 : ob.OBS.AIRSPEED_A3 + 1],
        x[STATE.U : STATE.U + 3] / 40.0,
        rtol=1e-6,
        atol=1e-7,
    )


def test_readme_and_environment_page_observation_tables_are_the_generated_ones():
    """The README's observation table (the sensors rows) and docs/environment.md's (every set
    and the noise sources) are the generated ones."""
    from deploy_env.envs.observation import observation_markdown

    for path, table in (
        ("README.md", observation_markdown(("sensors",), noise_table=False)),
        ("docs/environment.md", observation_markdown()),
    ):
        text = (ROOT / path).read_text()
        m = re.search(
            r"<!-- observation-table:start -->\n(.*?)\n<!-- observation-table:end -->", text, re.S
        )
        assert m is not None, f"{path} has no generated observation table between its markers"
        assert m.group(1) == table, path


def test_the_observation_sets_are_named_once():
    """The environment's choices of ``observation`` are the sets of the observation table, in
    its order: a new set is its rows and its name in OBSERVATION_SETS (and its entries in the
    compiled observe_one, with the task flag it reads), as the README's Extending says."""
    from deploy_env.envs.config import OBSERVATIONS
    from deploy_env.envs.observation import OBSERVATION_SETS, observation_names

    assert OBSERVATIONS == tuple(OBSERVATION_SETS)
    for name, rows in OBSERVATION_SETS.items():
        assert (
            task.make_config(observation=name).obs_dim == len(rows) == len(observation_names(name))
        )


@pytest.mark.parametrize("release_step", [0, 17, None])
def test_final_info_release_deg_is_the_mean_hinge_angle_at_the_first_release(release_step):
    """``release_deg`` of the end info: the mean of the two hinge angles the step info showed
    just before the first step whose action released an engaged transmission (deg), -1 when the
    transmission was never released; a later engage-release does not move it; the evaluation
    loop's record carries the same number."""
    from agents import evaluate
    from agents.policies.fixed_gamma import FixedGamma

    env = WingDeployEnv()
    _, info = env.reset(seed=4)
    expected, done, t = -1.0, False, 0
    while not done:
        if release_step is None:
            a = 1
        else:
            a = 0 if t == release_step or t == release_step + 20 else 1
            if t == 0 and release_step == 0:
                a = 0  # never engaged before: not a release
        engaged = info["transmission_engaged"]
        if engaged and a == 0 and expected < 0.0:
            expected = math.degrees(0.5 * (info["hinge_angle"][0] + info["hinge_angle"][1]))
        _, _, terminated, truncated, info = env.step(a)
        done = terminated or truncated
        t += 1
    if release_step == 0:
        assert expected >= 0.0  # released again at step 20, after engaging at step 1
    assert info["release_deg"] == pytest.approx(expected, abs=1e-12)
    rec = evaluate(FixedGamma(50), [{"seed": 4}])[0]
    info_g = _final_info_of(FixedGamma(50), seed=4)
    assert rec["release_deg"] == info_g["release_deg"]
    assert rec["release_deg"] == pytest.approx(50.0, abs=3.0)


def _final_info_of(policy, seed):
    env = WingDeployEnv()
    obs, _ = env.reset(seed=seed)
    done, info, start = False, {}, True
    while not done:
        a, _ = policy.predict(obs[None], episode_start=np.array([start]))
        start = False
        obs, _, terminated, truncated, info = env.step(int(np.asarray(a).reshape(-1)[0]))
        done = terminated or truncated
    return info
