"""Property tests (hypothesis) over the whole randomization range of WingDeploy-v2.

For any valid arguments, scenario and action sequence: observations, rewards and numeric
info are finite; hinge angles stay in [0, gamma0]; a locked wing stays locked (q = gamma0,
u = 0); the transmission constraint u9 = u10 holds while engaged and its clutch sticks, and a
slipping clutch slips the way its state says; episodes end by the deadline.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from deploy_env.envs.wing_deploy import WingDeployEnv
from deploy_env.physics.constraints import MODE_ENGAGED, TRANS_SLIP_POS, TRANS_STICK, slip_sign

GAMMA0 = math.radians(120.0)

env_kwargs = st.fixed_dictionaries(
    {
        "configuration": st.sampled_from(["LD", "UD"]),
        "stiffness": st.one_of(st.just("rigid"), st.floats(100.0, 5000.0)),
        "observation": st.sampled_from(["sensors", "privileged"]),
        "deadline": st.floats(0.2, 1.5),
    }
)
wind_component = st.floats(-60.0, 60.0, allow_nan=False)
options = st.fixed_dictionaries(
    {
        "wind": st.tuples(wind_component, wind_component, st.floats(-20.0, 20.0)),
        "launch_speed": st.floats(0.0, 60.0),
        "air_density": st.floats(0.3, 1.5),
        "spring_preload": st.floats(0.0, 5.0),
    },
    optional={
        "gust": st.fixed_dictionaries(
            {
                "peak": st.tuples(st.floats(-20, 20), st.floats(-20, 20), st.floats(-10, 10)),
                "start": st.floats(0.0, 30.0),
                "half_length": st.floats(1.0, 40.0),
            }
        ),
        "turbulence": st.fixed_dictionaries(
            {"w20": st.floats(0.0, 25.0), "altitude": st.floats(5.0, 300.0)}
        ),
    },
)


def _finite_info(info: dict) -> None:
    for key, value in info.items():
        if key == "scenario":
            for v in value.values():
                if isinstance(v, float | np.ndarray):
                    assert np.all(np.isfinite(v)), (key, v)
        elif isinstance(value, float | np.ndarray | int):
            assert np.all(np.isfinite(value)), (key, value)


@settings(
    max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(kwargs=env_kwargs, opts=options, seed=st.integers(0, 2**31 - 1), p_engage=st.floats(0, 1))
# a random draw found q9 = -1.64e-7: a wing dipped through its stop inside one sub-step while the
# clutch slipped against the stopped partner (tests/test_events.py, "recrossed"); the case below
# is the same trigger (q9 = -4.0e-6 at step 81 before the fix)
@example(
    kwargs={"configuration": "UD", "stiffness": "rigid", "observation": "sensors", "deadline": 1.5},
    opts={
        "wind": (45.0, 0.0, 0.0),
        "launch_speed": 0.0,
        "air_density": 1.328,
        "spring_preload": 0.0,
        "turbulence": {"w20": 0.0156, "altitude": 5.0},
    },
    seed=122,
    p_engage=0.5,
)
def test_episode_invariants(kwargs, opts, seed, p_engage):
    env = WingDeployEnv(**kwargs)
    obs, info = env.reset(seed=seed, options=opts)
    assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
    rng = np.random.default_rng(seed)
    locked_before = np.zeros(2, dtype=bool)
    deadline_steps = math.ceil(kwargs["deadline"] / env.config.control_dt - 1e-9)
    n_steps = 0
    for _ in range(deadline_steps + 1):
        n_steps += 1
        action = int(rng.random() < p_engage)
        obs, reward, terminated, truncated, info = env.step(action)
        x = env.state
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
        assert math.isfinite(reward)
        _finite_info(info)
        q = x[9:11]
        assert np.all(q >= -1e-12) and np.all(q <= GAMMA0 + 1e-12), q
        locked = np.asarray(info["locked"])
        assert np.all(locked[locked_before]), "a locked wing unlocked"
        for i in np.flatnonzero(locked):
            assert q[i] == GAMMA0 and x[19 + i] == 0.0
        clutch = env._batch.MODE[0].copy()  # white box: stick or slip is not in the info
        assert info["transmission_engaged"] == (clutch[MODE_ENGAGED] != 0)
        if clutch[MODE_ENGAGED] == TRANS_STICK and not locked.any():
            assert abs(x[19] - x[20]) < 1e-12
        elif clutch[MODE_ENGAGED] >= TRANS_SLIP_POS:
            assert slip_sign(clutch) * (x[19] - x[20]) >= 0.0
        locked_before = locked
        if terminated or truncated:
            assert not truncated, "the deadline must end the episode before the time limit"
            assert info["success"] or info["failure"] in (
                "deadline",
                "roll_limit",
                "state_out_of_range",
            )
            break
    else:
        raise AssertionError("episode did not end by the deadline")
    assert n_steps <= deadline_steps
