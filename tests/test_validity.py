"""The physical validity check (physics/validity.py) on every path, issue 25.

A deployment whose state leaves the physically possible, or whose integrator diverged, ends as
a failure with its reason (env, vector env, SB3 VecEnv: ``state_out_of_range``; simulate:
``Result.invalid``), never as a success; the parameter ranges refuse the wings lighter than
their apparent mass, which the 5 ms step cannot integrate; the default model is unchanged.
"""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from deploy_env.envs.sb3 import WingDeploySB3VecEnv
from deploy_env.envs.vector import WingDeployVectorEnv
from deploy_env.envs.wing_deploy import WingDeployEnv
from deploy_env.physics.integrator import METRIC, default_substep
from deploy_env.physics.params import AircraftParams, wing_apparent_mass
from deploy_env.physics.simulate import Schedule, initial_state, simulate
from deploy_env.physics.validity import (
    REASONS,
    VB,
    impulse_bound,
    state_is_physical,
    validity_bounds,
    wind_speed_bound,
)
from deploy_env.wind.field import wind_vector

ENV_ID = "deploy_env/WingDeploy-v2"
REFERENCE = Path(__file__).parent / "data" / "default_model.npz"


def _unvalidated(**fields) -> AircraftParams:
    """AircraftParams with fields set past the validation: the aircraft of issue 25, which the
    ranges now refuse, to show that the check itself catches it."""
    p = AircraftParams()
    for name, value in fields.items():
        object.__setattr__(p, name, value)
    return p


ISSUE25 = {"wing_mass": 0.001, "spring_preload": 10.0}


# ------------------------------------------------------------------------- the example of issue 25
def test_issue25_aircraft_is_refused_by_the_ranges():
    with pytest.raises(ValueError, match=r"wing_mass must be >= 0.0102 kg, the apparent mass"):
        AircraftParams(**ISSUE25)
    assert AircraftParams().wing_mass > 20 * wing_apparent_mass(0.1, 0.65)


def test_issue25_example_env_ends_as_a_failure_with_a_valid_observation():
    """Before: success=True after one step, obs 5.6e26, I_B 225 N m s, reward -1171."""
    env = gym.make(ENV_ID, params=_unvalidated(**ISSUE25))
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(0)
    assert terminated and not truncated
    assert info["success"] is False and info["failure"] == "state_out_of_range"
    assert env.observation_space.contains(obs) and np.all(np.isfinite(obs))
    assert abs(info["I_B"]) < 1.0 and abs(info["I_C"]) < 1.0  # the last valid state: unlocked
    assert reward == pytest.approx(-10.025)  # the time step and the failure penalty, no lock
    env.close()


@pytest.mark.parametrize(
    "schedule, wind", [(Schedule(), (0.0, 0.0, 0.0)), (Schedule.fixed_gamma(70.0), (0, 13, 0))]
)
def test_issue25_example_simulate_is_invalid(schedule, wind):
    """Before: success with I_C 10.8 N m s (true value 0.012 N m s at a 0.2 ms step), or a
    ZeroDivisionError from the diverged core."""
    p = _unvalidated(**ISSUE25)
    r = simulate(p, schedule, wind=wind)
    assert r.success is False and r.failure == "state_out_of_range"
    assert r.invalid is not None and r.invalid.split(" (")[0].split(" at t")[0] in REASONS
    assert np.all(np.isfinite(r.states)) and np.all(np.isfinite(r.metrics))
    bound = impulse_bound(validity_bounds(p, r.states[0], wind_speed_bound(wind_vector())), 0.0)
    assert abs(r.I_B) <= bound and abs(r.I_C) <= bound
    # at a step that resolves its hinge mode, the same aircraft deploys, physically
    fine = simulate(p, schedule, wind=wind, dt=2e-4)
    assert fine.success and fine.invalid is None and abs(fine.I_C) < 0.02


@pytest.mark.parametrize("kind", ["vector", "sb3"])
def test_issue25_example_vector_envs_end_as_failures(kind):
    p = _unvalidated(**ISSUE25)
    if kind == "vector":
        envs = WingDeployVectorEnv(num_envs=2, params=p)
        envs.reset(seed=0)
        obs, _, terminated, _, info = envs.step(np.zeros(2, dtype=np.int64))
        assert terminated.all() and not info["success"].any()
        assert list(info["failure"]) == ["state_out_of_range"] * 2
    else:
        envs = WingDeploySB3VecEnv(num_envs=2, params=p)
        envs.seed(0)
        envs.reset()
        envs.step_async(np.zeros(2, dtype=np.int64))
        obs, _, done, infos = envs.step_wait()
        assert done.all()
        assert [i["failure"] for i in infos] == ["state_out_of_range"] * 2
        assert not any(i["success"] for i in infos)
        obs = np.stack([i["terminal_observation"] for i in infos])
    assert np.all(np.abs(obs) <= 10.0)
    envs.close()


def test_success_with_an_out_of_box_observation_is_a_failure():
    """reward_and_end: an observation beyond OBS_BOUND ends the episode as state_out_of_range
    even when both wings have locked (before, the success path handed it out unchecked)."""
    from deploy_env.envs.config import make_config
    from deploy_env.envs.reward import FAIL_RANGE, NPREV, reward_and_end, task_constants
    from deploy_env.physics.constraints import LOCK
    from deploy_env.physics.integrator import new_metrics

    K = task_constants(make_config())
    x = np.zeros(21)
    mode = np.array([LOCK, LOCK, 0], dtype=np.int64)
    o = np.zeros(13)
    o[2] = 12.5  # a hinge rate of 250 rad/s
    r, success, failure = reward_and_end(x, mode, new_metrics(), 0.1, K, np.zeros(NPREV), o, False)
    assert not success and failure == FAIL_RANGE and np.all(np.abs(o) <= 10.0)


# ------------------------------------------------------------------------- the default model
def default_runs() -> dict:
    """The runs recorded in tests/data/default_model.npz: simulate (rigid, elastic k = 500,
    clutch 0.5 N m), a 400-step env rollout and a 200-step vector-env rollout, random
    actions."""
    out = {}
    r = simulate(AircraftParams(), Schedule.fixed_gamma(70), wind=(0, 13, 0))
    out["sim_states"], out["sim_time"], out["sim_met"] = r.states, r.time, r.metrics
    r = simulate(AircraftParams(wing_stiffness=500.0), Schedule.fixed_gamma(70), wind=(0, 13, 0))
    out["el_states"], out["el_met"] = r.states, r.metrics
    r = simulate(AircraftParams(transmission_torque_capacity=0.5), Schedule(), wind=(0, 8, 0))
    out["cl_states"] = r.states
    env = gym.make(ENV_ID)
    env.action_space.seed(1)
    obs, _ = env.reset(seed=3)
    O, R, E = [obs], [], []
    for k in range(400):
        o, rew, term, trunc, info = env.step(env.action_space.sample())
        O.append(o)
        R.append(rew)
        if term or trunc:
            E.append((k, info["success"], str(info["failure"]), info["I_B"], info["I_C"]))
            o, _ = env.reset()
            O.append(o)
    out["env_obs"], out["env_rew"] = np.array(O), np.array(R)
    out["env_end"] = np.array(E, dtype=object).astype(str)
    venv = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    venv.action_space.seed(2)
    o, _ = venv.reset(seed=5)
    VO, VR = [o], []
    for _ in range(200):
        o, rew, *_ = venv.step(venv.action_space.sample())
        VO.append(o)
        VR.append(rew)
    out["vec_obs"], out["vec_rew"] = np.array(VO), np.array(VR)
    return out


def test_default_model_unchanged_bit_for_bit():
    """The check never fires on the default model and changes none of its numbers: the same
    arrays, bit for bit, as recorded (on the development machine; the physics is LAPACK-free,
    so other x86-64 machines give the same bits).  A deliberate change of the physics
    regenerates them with default_runs() and states the change's size where it is described
    (docs/speed.md for the changes of the event location)."""
    assert default_substep(AircraftParams()) == 5e-3
    ref = np.load(REFERENCE)
    now = default_runs()
    assert sorted(now) == sorted(ref.files)
    for name in ref.files:
        assert np.array_equal(now[name], ref[name]), name


def test_packed_parameters_and_bounds_are_computed_once_and_never_shared():
    """pack() is computed once per (frozen) instance but hands out copies: writing into one
    changes neither the next nor the instance; replace() packs its own values; the cached
    inertia part of the validity bounds is the one of the parameters asked for."""
    p = AircraftParams()
    a = p.pack()
    a[:] = np.nan
    b = p.pack()
    assert np.isfinite(b).all() and b is not p.pack()
    assert np.array_equal(b, AircraftParams().pack())
    q = p.replace(wing_mass=2.0 * p.wing_mass, configuration="UD")
    fresh = AircraftParams(wing_mass=2.0 * p.wing_mass, configuration="UD")
    assert np.array_equal(q.pack(), fresh.pack()) and not np.array_equal(q.pack(), b)
    x0 = initial_state(p, 30.0)
    bp, bq = validity_bounds(p, x0, 10.0), validity_bounds(q, x0, 10.0)
    assert np.array_equal(bq, validity_bounds(fresh, x0, 10.0))
    assert bq[VB.I_HINGE] != bp[VB.I_HINGE]


# ------------------------------------------------------------------------- property test
@st.composite
def aircraft(draw) -> AircraftParams:
    """AircraftParams across the validated ranges: wing geometry and mass (from its apparent
    mass up), fuselage mass and inertia, spring preload and rate, stiffness (rigid or 10 to
    1e5 N m/rad), clutch capacity (rigid or 0.05 to 50 N m)."""
    chord = draw(st.floats(0.03, 0.3))
    span = draw(st.floats(0.2, 1.5))
    m_min = wing_apparent_mass(chord, span)  # the least wing_mass: light wings drawn often
    fields = {
        "configuration": draw(st.sampled_from(["LD", "UD"])),
        "wing_chord": chord,
        "wing_semispan": span,
        "wing_mass": min(100.0, m_min * math.exp(draw(st.floats(0.0, math.log(300.0))))),
        "fuselage_mass": math.exp(draw(st.floats(math.log(0.5), math.log(50.0)))),
        "spring_preload": draw(st.floats(0.0, 100.0)),
        "spring_rate": draw(st.floats(0.0, 100.0)),
        "wing_stiffness": draw(
            st.one_of(st.just(math.inf), st.floats(math.log(10.0), math.log(1e5)).map(math.exp))
        ),
        "transmission_torque_capacity": draw(st.one_of(st.just(math.inf), st.floats(0.05, 50.0))),
        "tube_preload": False,
    }
    roll = math.exp(draw(st.floats(math.log(1e-3), math.log(1.0))))
    pitch = math.exp(draw(st.floats(math.log(0.05), math.log(5.0))))
    fields["fuselage_inertia"] = (min(roll, 2.0 * pitch), pitch, pitch)
    return AircraftParams(**fields)


@settings(
    max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(
    p=aircraft(),
    seed=st.integers(0, 2**31 - 1),
    sidewind=st.floats(-20.0, 20.0),
    gamma=st.floats(0.0, 120.0),
)
def test_no_success_is_unphysical(p, seed, sidewind, gamma):
    """Across the validated ranges (masses, inertias, spring preload and rate, stiffness incl.
    rigid, clutch capacity, wing geometry): no deployment reports success with a non-finite or
    out-of-Box observation, or a lock impulse beyond the angular momentum bound of
    physics/validity.py (2 I_hinge (u_hinge,max + omega_max)), in the env and in simulate."""
    # the env (rigid wings in the env cap the elastic sub-step's cost with a short deadline)
    env = WingDeployEnv(params=p, deadline=0.3)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    while True:
        obs, reward, terminated, truncated, info = env.step(int(rng.random() < 0.5))
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
        assert math.isfinite(reward)
        if terminated or truncated:
            break
    if info["success"]:
        B = env._batch.VBND[0]
        bound = impulse_bound(B, info["time"])
        assert abs(info["I_B"]) <= bound and abs(info["I_C"]) <= bound
        assert state_is_physical(env.state, env._batch.MET[0], info["time"], B, 2, 3) == 0
    else:
        assert info["failure"] in ("deadline", "roll_limit", "state_out_of_range")
    # simulate
    wind = (0.0, sidewind, 0.0)
    r = simulate(p, Schedule.fixed_gamma(gamma), wind=wind, t_final=0.3)
    assert np.all(np.isfinite(r.states)) and np.all(np.isfinite(r.metrics))
    if r.success:
        assert r.invalid is None
        B = validity_bounds(p, r.states[0], abs(wind[1]))
        bound = impulse_bound(B, r.time[-1])
        assert abs(r.I_B) <= bound and abs(r.I_C) <= bound
    else:
        assert r.failure in ("deadline", "state_out_of_range")
        assert (r.failure == "state_out_of_range") == (r.invalid is not None)
    assert METRIC.I_B == 2 and METRIC.I_C == 3
