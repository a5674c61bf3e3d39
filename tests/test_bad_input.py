"""Bad input is refused with a message that names the value and the allowed range.

``BAD_INPUT_CASES`` is also the source of the table in docs/bad_input.md
(``python scripts/bad_input_table.py`` regenerates it from the real messages).
"""

from __future__ import annotations

import math
import re

import gymnasium as gym
import numpy as np
import pytest

import deploy_env  # noqa: F401  (registers the environment)
from agents import FixedGamma
from deploy_env.envs import observation
from deploy_env.envs.vector import WingDeployVectorEnv
from deploy_env.envs.wing_deploy import WingDeployEnv
from deploy_env.physics.params import AircraftParams
from deploy_env.physics.simulate import initial_state
from deploy_env.wind import distribution as wind_distribution
from deploy_env.wind import dryden, gust

ID = "deploy_env/WingDeploy-v2"


def _reset(**options):
    WingDeployEnv().reset(seed=0, options=options)


def _elastic_reset(**options):
    WingDeployEnv(stiffness=500.0).reset(seed=0, options=options)


def _step(action):
    env = WingDeployEnv()
    env.reset(seed=0)
    env.step(action)


def _vector_step(action):
    venv = WingDeployVectorEnv(num_envs=4)
    venv.reset(seed=0)
    venv.step(action)


def _step_before_reset():
    WingDeployEnv().step(0)


def _step_after_end():
    env = WingDeployEnv()
    env.reset(seed=0, options={"wind": (0.0, 0.0, 0.0)})
    while not env.step(1)[2]:
        pass
    env.step(1)


# (what, call, exception type, regex the message must match: the value and the range)
BAD_INPUT_CASES = [
    (
        "wind not finite",
        lambda: _reset(wind=(math.nan, 0, 0)),
        ValueError,
        r"wind.*\[-60, 60\] m/s.*nan",
    ),
    ("wind beyond +-60 m/s", lambda: _reset(wind=(0, 70, 0)), ValueError, r"wind.*\[-60, 60\].*70"),
    ("wind of wrong shape", lambda: _reset(wind=(1, 2)), ValueError, r"wind.*shape \(3,\)"),
    (
        "launch speed out of range",
        lambda: _reset(launch_speed=80),
        ValueError,
        r"launch_speed.*\[0, 60\] m/s.*80",
    ),
    (
        "launch speed not finite",
        lambda: _reset(launch_speed=math.inf),
        ValueError,
        r"launch_speed.*\[0, 60\].*inf",
    ),
    (
        "air density out of range",
        lambda: _reset(air_density=-1.0),
        ValueError,
        r"air_density.*\[0.3, 1.5\].*-1",
    ),
    (
        "stiffness out of range",
        lambda: _elastic_reset(stiffness=10.0),
        ValueError,
        r"stiffness.*\[100, 100000\].*10",
    ),
    (
        "stiffness on a rigid-wing env",
        lambda: _reset(stiffness=500.0),
        ValueError,
        r"stiffness.*elastic",
    ),
    (
        "spring preload out of range",
        lambda: _reset(spring_preload=9.0),
        ValueError,
        r"spring_preload.*\[0, 5\] N m.*9",
    ),
    ("gamma out of range", lambda: FixedGamma(200), ValueError, r"gamma_deg.*\[0, 180\].*200"),
    ("gamma not finite", lambda: FixedGamma(math.nan), ValueError, r"gamma_deg.*\[0, 180\].*nan"),
    ("action outside the space", lambda: _step(2), ValueError, r"action.*\{0, \.\.\., 1\}.*2"),
    ("float action", lambda: _step(0.5), ValueError, r"action.*integer.*0.5"),
    ("float action 1.0", lambda: _step(1.0), ValueError, r"action.*integer.*1.0"),
    (
        "vector actions of wrong shape",
        lambda: _vector_step(np.ones(3, dtype=np.int64)),
        ValueError,
        r"shape \(4,\).*\(3,\)",
    ),
    (
        "vector actions as floats",
        lambda: _vector_step(np.ones(4)),
        ValueError,
        r"integers in \{0, 1\}.*float64",
    ),
    (
        "vector action out of range",
        lambda: _vector_step(np.array([0, 1, 2, 0])),
        ValueError,
        r"\{0, 1\}.*2",
    ),
    ("step before reset", _step_before_reset, RuntimeError, r"before reset\(\)"),
    ("step after termination", _step_after_end, RuntimeError, r"after the episode ended"),
    ("unknown make argument", lambda: gym.make(ID, windd=3), TypeError, r"unknown argument.*windd"),
    (
        "unknown reset option",
        lambda: _reset(gusts=None),
        ValueError,
        r"unknown reset option.*gusts",
    ),
    (
        "unknown configuration",
        lambda: gym.make(ID, configuration="XD"),
        ValueError,
        r"configuration.*\['LD', 'UD'\].*XD",
    ),
    (
        "wing seating not a bool",
        lambda: AircraftParams(wing_seating=1),
        ValueError,
        r"wing_seating must be True or False, got 1",
    ),
    (
        "elastic wing too soft for the tube preload",
        lambda: initial_state(AircraftParams(wing_stiffness=10.0), 30.0),
        ValueError,
        r"wing_stiffness must be >= 16.4 N m/rad with tube_preload=True.*got 10.0",
    ),
    (
        "negative inertia",
        lambda: AircraftParams(fuselage_inertia=(-1.0, 0.37, 0.37)),
        ValueError,
        r"fuselage_inertia.*positive definite.*-1",
    ),
    (
        "inertia violating the triangle inequality",
        lambda: AircraftParams(fuselage_inertia=(0.01, 0.01, 0.37)),
        ValueError,
        r"fuselage_inertia.*triangle",
    ),
    (
        "negative wing mass",
        lambda: AircraftParams(wing_mass=-0.25),
        ValueError,
        r"wing_mass.*\(0.0001, 100\].*-0.25",
    ),
    (
        "wing lighter than its apparent mass (too stiff for the 5 ms step)",
        lambda: AircraftParams(wing_mass=0.001, spring_preload=10.0),
        ValueError,
        r"wing_mass must be >= 0.0102 kg, the apparent mass.*got 0.001",
    ),
    (
        "gamma0 out of (0, 180)",
        lambda: AircraftParams(gamma0_deg=180.0),
        ValueError,
        r"gamma0_deg.*\(0, 180\).*180",
    ),
    (
        "non-finite parameter",
        lambda: AircraftParams(spring_preload=math.nan),
        ValueError,
        r"spring_preload.*finite number in \[0, 100\] N m.*nan",
    ),
    (
        "unknown AircraftParams field",
        lambda: AircraftParams().replace(wingspan=2),
        TypeError,
        r"unknown AircraftParams field.*wingspan",
    ),
]


def _make(**kwargs):
    WingDeployEnv(**kwargs)


# environment arguments: a bool or a string is not a number, containers are checked by kind
BAD_INPUT_CASES += [
    (
        "deadline as a string",
        lambda: _make(deadline="1"),
        ValueError,
        r"deadline.*\[0.05, 10\] s.*'1'",
    ),
    (
        "deadline as a bool",
        lambda: _make(deadline=True),
        ValueError,
        r"deadline.*\[0.05, 10\] s.*True",
    ),
    (
        "launch speed as a bool",
        lambda: _make(launch_speed=True),
        ValueError,
        r"launch_speed.*\[0, 60\] m/s.*True",
    ),
    (
        "control_dt as a string",
        lambda: _make(control_dt="0.005"),
        ValueError,
        r"control_dt.*s.*'0.005'",
    ),
    (
        "control_dt longer than the shortest deadline",
        lambda: _make(deadline=0.05, control_dt=0.05 + 1e-3),
        ValueError,
        r"control_dt.*\[0.001, 0.05\] s.*0.051",
    ),
    (
        "roll limit None",
        lambda: _make(roll_limit_deg=None),
        ValueError,
        r"roll_limit_deg.*deg.*None",
    ),
    (
        "observation not a string",
        lambda: _make(observation=1),
        ValueError,
        r"observation.*sensors.*1",
    ),
    (
        "sensor_noise negative",
        lambda: _make(observation="avionics", sensor_noise=-0.5),
        ValueError,
        r"sensor_noise \(True, False or a factor.*\) must be a finite number in \[0, 10\], got -0.5",
    ),
    (
        "sensor_noise NaN",
        lambda: _make(observation="avionics", sensor_noise=float("nan")),
        ValueError,
        r"sensor_noise.*\[0, 10\], got nan",
    ),
    (
        "sensor_noise a string",
        lambda: _make(observation="avionics", sensor_noise="1"),
        ValueError,
        r"sensor_noise.*\[0, 10\], got '1'",
    ),
    (
        "sensor_noise above the range",
        lambda: _make(sensor_noise=11),
        ValueError,
        r"sensor_noise.*\[0, 10\], got 11",
    ),
    (
        "reward weight as a bool",
        lambda: _make(reward_weights={"time": True}),
        ValueError,
        r"reward weight time.*\[0, 1e6\].*True",
    ),
    (
        "reward weight as a string",
        lambda: _make(reward_weights={"time": "5"}),
        ValueError,
        r"reward weight time.*'5'",
    ),
    (
        "reward_weights a list",
        lambda: _make(reward_weights=[1.0]),
        ValueError,
        r"reward_weights.*dict",
    ),
    (
        "randomize=1",
        lambda: _make(randomize=1),
        ValueError,
        r"randomize must be True, False.*got 1",
    ),
    (
        "randomize a string",
        lambda: _make(randomize="launch_speed"),
        ValueError,
        r"randomize must be",
    ),
    (
        "randomize range a number",
        lambda: _make(randomize={"launch_speed": 5}),
        ValueError,
        r"randomize\['launch_speed'\].*2 finite numbers in \[0, 60\] m/s.*5",
    ),
    (
        "randomize range reversed",
        lambda: _make(randomize={"launch_speed": (35, 25)}),
        ValueError,
        r"randomize\['launch_speed'\].*lo <= hi",
    ),
    (
        "randomize unknown key",
        lambda: _make(randomize={"mass": (1, 2)}),
        ValueError,
        r"randomize: unknown quantity 'mass'",
    ),
    (
        "randomize stiffness on rigid wings",
        lambda: _make(randomize=["stiffness"]),
        ValueError,
        r"randomize\['stiffness'\] needs elastic wings",
    ),
    (
        "wind distribution field as strings",
        lambda: _make(wind={"sidewind": ("1", "2")}),
        ValueError,
        r"WindDistribution.sidewind must satisfy",
    ),
    (
        "wind distribution unknown field",
        lambda: _make(wind={"side": (0, 1)}),
        ValueError,
        r"unknown wind field.*side",
    ),
    (
        "wind distribution a list",
        lambda: _make(wind=[0, 1]),
        ValueError,
        r"wind must be a WindDistribution",
    ),
    (
        "stiffness as a bool",
        lambda: _make(stiffness=True),
        ValueError,
        r"stiffness must be 'rigid' or.*True",
    ),
    (
        "params not AircraftParams",
        lambda: _make(params="LD"),
        ValueError,
        r"params must be an AircraftParams",
    ),
    (
        "params conflicting with configuration",
        lambda: _make(configuration="LD", params=AircraftParams(configuration="UD")),
        ValueError,
        r"configuration='LD' conflicts with params.configuration='UD'",
    ),
    (
        "params conflicting with stiffness",
        lambda: _make(stiffness="rigid", params=AircraftParams(wing_stiffness=500.0)),
        ValueError,
        r"stiffness='rigid' conflicts with params.wing_stiffness=500.0",
    ),
]
# reset options
BAD_INPUT_CASES += [
    (
        "wind option as strings",
        lambda: _reset(wind=("1", "2", "3")),
        ValueError,
        r"wind.*\[-60, 60\] m/s.*'1'",
    ),
    ("wind option with a bool", lambda: _reset(wind=(True, 0, 0)), ValueError, r"wind.*True"),
    ("wind option 2-D", lambda: _reset(wind=np.zeros((1, 3))), ValueError, r"wind.*shape \(3,\)"),
    (
        "launch speed option a bool",
        lambda: _reset(launch_speed=True),
        ValueError,
        r"launch_speed.*True",
    ),
    (
        "air density option a string",
        lambda: _reset(air_density="1.0"),
        ValueError,
        r"air_density.*'1.0'",
    ),
    (
        "turbulence option with a bool",
        lambda: _reset(turbulence={"w20": True}),
        ValueError,
        r"turbulence\['w20'\].*\[0, 60\] m/s.*True",
    ),
    (
        "gust option with strings",
        lambda: _reset(gust={"peak": ["0", "1", "0"], "start": 0.0, "half_length": 5.0}),
        ValueError,
        r"gust peak.*\[-60, 60\] m/s",
    ),
    (
        "options not a dict",
        lambda: WingDeployEnv().reset(seed=0, options=[("wind", (0, 0, 0))]),
        ValueError,
        r"options must be None or a dict",
    ),
]


def _vreset(**kw):
    WingDeployVectorEnv(num_envs=3).reset(**kw)


def _sb3(**kw):
    from deploy_env.envs.sb3 import WingDeploySB3VecEnv

    return WingDeploySB3VecEnv(**kw)


def _sb3_ready(n=3):
    venv = _sb3(num_envs=n)
    venv.reset()
    return venv


def _sb3_seed(seed):
    _sb3(num_envs=2).seed(seed)


def _video(path, fps=30):
    from deploy_env.render.frame import write_video

    write_video([np.zeros((64, 96, 3), np.uint8)], path, fps=fps)


def _frame(params=None, x=None, **kw):
    from deploy_env.physics.simulate import initial_state
    from deploy_env.render.frame import render_frame

    params = AircraftParams() if params is None else params
    render_frame(params, initial_state(AircraftParams()) if x is None else x, **kw)


def _simulate(**kw):
    from deploy_env.physics.simulate import simulate

    simulate(**({"t_final": 0.01} | kw))


# vector envs, the SB3 VecEnv, seeds and the step limit
BAD_INPUT_CASES += [
    (
        "reset seed a bool",
        lambda: WingDeployEnv().reset(seed=True),
        ValueError,
        r"seed.*integer in \[0, inf\).*True",
    ),
    (
        "reset seed a float",
        lambda: WingDeployEnv().reset(seed=1.5),
        ValueError,
        r"seed.*integer.*1.5",
    ),
    ("vector reset seed a float", lambda: _vreset(seed=1.5), ValueError, r"seed.*integer.*1.5"),
    ("vector reset seed a bool", lambda: _vreset(seed=True), ValueError, r"seed.*integer.*True"),
    ("vector reset seed negative", lambda: _vreset(seed=-5), ValueError, r"seed.*\[0, inf\).*-5"),
    (
        "vector seed list too short",
        lambda: _vreset(seed=[1, 2]),
        ValueError,
        r"seed.*list of 3.*got a list of 2",
    ),
    (
        "vector seed list with a float",
        lambda: _vreset(seed=[1, 2, 3.5]),
        ValueError,
        r"seed\[2\].*3.5",
    ),
    (
        "vector render_mode human",
        lambda: WingDeployVectorEnv(num_envs=2, render_mode="human"),
        ValueError,
        r"render_mode must be None or one of \['rgb_array'\].*'human'",
    ),
    (
        "vector num_envs 0",
        lambda: WingDeployVectorEnv(num_envs=0),
        ValueError,
        r"num_envs.*integer in \[1, .*0",
    ),
    (
        "vector num_envs a float",
        lambda: WingDeployVectorEnv(num_envs=2.0),
        ValueError,
        r"num_envs.*2.0",
    ),
    (
        "vector num_envs a string",
        lambda: WingDeployVectorEnv(num_envs="3"),
        ValueError,
        r"num_envs.*'3'",
    ),
    (
        "vector autoreset_mode unknown",
        lambda: WingDeployVectorEnv(num_envs=2, autoreset_mode="Sometimes"),
        ValueError,
        r"autoreset_mode must be one of.*NextStep.*SameStep.*Sometimes",
    ),
    (
        "vector autoreset_mode Disabled",
        lambda: WingDeployVectorEnv(num_envs=2, autoreset_mode="Disabled"),
        ValueError,
        r"autoreset_mode must be one of",
    ),
    (
        "vector parallel a string",
        lambda: WingDeployVectorEnv(num_envs=2, parallel="yes"),
        ValueError,
        r"parallel must be True or False",
    ),
    (
        "vector max_episode_steps 0",
        lambda: WingDeployVectorEnv(num_envs=2, max_episode_steps=0),
        ValueError,
        r"max_episode_steps must be an integer in \[1, inf\).*0",
    ),
    (
        "vector max_episode_steps negative",
        lambda: WingDeployVectorEnv(max_episode_steps=-3),
        ValueError,
        r"max_episode_steps.*-3",
    ),
    (
        "vector max_episode_steps a float",
        lambda: WingDeployVectorEnv(max_episode_steps=1.5),
        ValueError,
        r"max_episode_steps.*1.5",
    ),
    (
        "SB3 max_episode_steps 0",
        lambda: _sb3(max_episode_steps=0),
        ValueError,
        r"max_episode_steps.*\[1, inf\).*0",
    ),
    ("SB3 num_envs True", lambda: _sb3(num_envs=True), ValueError, r"num_envs.*True"),
    (
        "SB3 step before reset",
        lambda: _sb3(num_envs=2).step(np.zeros(2, dtype=np.int64)),
        RuntimeError,
        r"step_async\(\) called before reset\(\)",
    ),
    (
        "SB3 get_attr index out of range",
        lambda: _sb3_ready().get_attr("state", indices=[5]),
        ValueError,
        r"indices\[0\] must be an integer in \[0, 2\] \(of 3 sub-environments\), got 5",
    ),
    (
        "SB3 get_attr index negative",
        lambda: _sb3_ready().get_attr("state", indices=-1),
        ValueError,
        r"indices.*\[0, 2\].*-1",
    ),
    (
        "SB3 get_attr index a float",
        lambda: _sb3_ready().get_attr("state", indices=1.0),
        ValueError,
        r"indices.*1.0",
    ),
    (
        "SB3 env_method index out of range",
        lambda: _sb3_ready().env_method("render", indices=[7]),
        ValueError,
        r"indices\[0\].*7",
    ),
    (
        "SB3 get_attr unknown attribute",
        lambda: _sb3_ready().get_attr("mass"),
        AttributeError,
        r"no attribute 'mass'.*state",
    ),
    (
        "SB3 env_method unknown",
        lambda: _sb3_ready().env_method("fly"),
        AttributeError,
        r"no method 'fly'",
    ),
    ("SB3 seed a float", lambda: _sb3_seed(1.5), ValueError, r"seed.*integer.*1.5"),
    ("SB3 seed a bool", lambda: _sb3_seed(True), ValueError, r"seed.*True"),
    (
        "SB3 actions of wrong shape",
        lambda: _sb3_ready().step(np.zeros(4, dtype=np.int64)),
        ValueError,
        r"shape \(3,\).*\(4,\)",
    ),
    (
        "SB3 actions as floats",
        lambda: _sb3_ready().step(np.zeros(3)),
        ValueError,
        r"integers in \{0, 1\}.*float64",
    ),
]
# simulate(), Schedule, render and video writers
BAD_INPUT_CASES += [
    (
        "render before reset",
        lambda: WingDeployEnv(render_mode="rgb_array").render(),
        RuntimeError,
        r"render\(\) called before reset\(\)",
    ),
    (
        "vector render before reset",
        lambda: WingDeployVectorEnv(num_envs=2, render_mode="rgb_array").render(),
        RuntimeError,
        r"render\(\) called before reset\(\)",
    ),
    (
        "SB3 get_images before reset",
        lambda: _sb3(num_envs=2).get_images(),
        RuntimeError,
        r"get_images\(\) called before reset\(\)",
    ),
    (
        "simulate params a string",
        lambda: _simulate(params="LD"),
        ValueError,
        r"params must be an AircraftParams",
    ),
    (
        "simulate schedule a string",
        lambda: _simulate(schedule="fixed"),
        ValueError,
        r"schedule must be a Schedule",
    ),
    (
        "simulate wind as strings",
        lambda: _simulate(wind=("1", "2", "3")),
        ValueError,
        r"wind.*\[-60, 60\] m/s.*'1'",
    ),
    (
        "simulate wind of 2 numbers",
        lambda: _simulate(wind=(1.0, 2.0)),
        ValueError,
        r"wind.*3 finite numbers",
    ),
    (
        "simulate launch_speed a bool",
        lambda: _simulate(launch_speed=True),
        ValueError,
        r"launch_speed.*\[0, 100\] m/s.*True",
    ),
    (
        "simulate t_final NaN",
        lambda: _simulate(t_final=math.nan),
        ValueError,
        r"t_final.*\(0, 1000\] s.*nan",
    ),
    ("simulate t_final negative", lambda: _simulate(t_final=-1.0), ValueError, r"t_final.*-1"),
    (
        "simulate dt 0 (would never end)",
        lambda: _simulate(dt=0.0),
        ValueError,
        r"dt.*\[1e-07, 0.01\] s.*0.0",
    ),
    (
        "simulate record_interval 0",
        lambda: _simulate(record_interval=0.0),
        ValueError,
        r"record_interval.*\(0, 1000\] s",
    ),
    (
        "simulate method unknown",
        lambda: _simulate(method="euler"),
        ValueError,
        r"method must be one of \['rk4', 'reference'\]",
    ),
    ("simulate x0 of wrong length", lambda: _simulate(x0=np.zeros(3)), ValueError, r"x0.*21"),
    (
        "simulate x0 zero quaternion",
        lambda: _simulate(x0=np.zeros(21)),
        ValueError,
        r"quaternion.*non-zero",
    ),
    (
        "simulate stop_when_locked a string",
        lambda: _simulate(stop_when_locked="no"),
        ValueError,
        r"stop_when_locked must be True or False",
    ),
    (
        "Schedule release angle a string",
        lambda: __import__("deploy_env").Schedule(release_deg="30"),
        ValueError,
        r"Schedule.release_deg.*\[0, 180\] deg.*'30'",
    ),
    (
        "Schedule engaged_at_launch 1",
        lambda: __import__("deploy_env").Schedule(engaged_at_launch=1),
        ValueError,
        r"engaged_at_launch must be True or False",
    ),
    (
        "fixed gamma a bool",
        lambda: __import__("deploy_env").Schedule.fixed_gamma(True),
        ValueError,
        r"gamma_deg.*True",
    ),
    (
        "render_frame params a string",
        lambda: _frame(params="LD"),
        ValueError,
        r"params must be an AircraftParams",
    ),
    (
        "render_frame state of wrong shape",
        lambda: _frame(x=np.zeros(5)),
        ValueError,
        r"state x.*21",
    ),
    (
        "render_frame width a string",
        lambda: _frame(width="640"),
        ValueError,
        r"width must be an integer in \[96, 8192\] pixels.*'640'",
    ),
    (
        "render_frame supersample 2.5",
        lambda: _frame(supersample=2.5),
        ValueError,
        r"supersample must be an integer in \[1, 4\]",
    ),
    (
        "render_frame info a list",
        lambda: _frame(info=[1]),
        ValueError,
        r"info must be None or a mapping",
    ),
    (
        "video fps a string",
        lambda: _video("/tmp/deploy_env_bad_input.gif", fps="30"),
        ValueError,
        r"fps.*\(0, 1000\] frames/s.*'30'",
    ),
    ("video to a directory", lambda: _video("/tmp"), ValueError, r"video /tmp: is a directory"),
    (
        "video over a device node",
        lambda: _video("/dev/null"),
        ValueError,
        r"video /dev/null: is a character device",
    ),
]


def _plot(history, path=None):
    from deploy_env.render.plots import plot_episode

    plot_episode(history, path)


_HISTORY = {"time": [0.0, 0.1], "q9": [0, 1], "q10": [0, 1], "roll_deg": [0, 0], "engaged": [0, 1]}


# the wind layer, the observation table and the episode plots
BAD_INPUT_CASES += [
    (
        "WindDistribution range not a pair",
        lambda: deploy_env.WindDistribution(sidewind=5.0),
        ValueError,
        r"WindDistribution.sidewind must satisfy -60 <= lo <= hi <= 60 m/s.*5.0",
    ),
    (
        "WindDistribution range reversed",
        lambda: deploy_env.WindDistribution(backwind=(5.0, -5.0)),
        ValueError,
        r"WindDistribution.backwind.*\(5.0, -5.0\)",
    ),
    (
        "WindDistribution gust flag 1",
        lambda: deploy_env.WindDistribution(gust=1),
        ValueError,
        r"WindDistribution.gust must be True or False, got 1",
    ),
    (
        "WindDistribution gust probability 2",
        lambda: deploy_env.WindDistribution(gust_probability=2.0),
        ValueError,
        r"gust_probability must be a finite number in \[0, 1\], got 2.0",
    ),
    (
        "WindDistribution altitude outside the Dryden model",
        lambda: deploy_env.WindDistribution(turbulence_altitude=(1.0, 50.0)),
        ValueError,
        r"turbulence_altitude must satisfy 3.048 <= lo <= hi <= 304.8 m",
    ),
    (
        "WindDistribution.sample without a generator",
        lambda: deploy_env.WindDistribution().sample(7),
        ValueError,
        r"rng must be a numpy.random.Generator, got 7",
    ),
    (
        "Dryden series of 0 samples",
        lambda: dryden.dryden_series(np.random.default_rng(0), 0, 0.01, 25.0, 50.0, 5.0),
        ValueError,
        r"n must be an integer in \[1, inf\)",
    ),
    (
        "Dryden series W20 a string",
        lambda: dryden.dryden_series(np.random.default_rng(0), 10, 0.01, 25.0, 50.0, "5"),
        ValueError,
        r"w20 must be a finite number in \[0, 60\] m/s, got '5'",
    ),
    (
        "Dryden altitude 1000 m",
        lambda: dryden.dryden_scales(1000.0, 5.0),
        ValueError,
        r"altitude_m.*\[3.048, 304.8\] m, got 1000.0",
    ),
    (
        "gust half-length 0",
        lambda: gust.gust_spec((0.0, 5.0, 0.0), 0.0, 0.0),
        ValueError,
        r"gust half_length.*\(0, 1000\] m, got 0.0",
    ),
    (
        "turbulence samples with dt 0",
        lambda: wind_distribution.turbulence_samples(1.0, 0.0),
        ValueError,
        r"dt_turb must be a finite number in \(0, inf\) s",
    ),
    (
        "build_wind airspeed 0",
        lambda: wind_distribution.build_wind(
            {"wind": (0, 0, 0)}, np.random.default_rng(0), 1.0, 0.01, 0.0
        ),
        ValueError,
        r"airspeed must be a finite number in \(0, inf\) m/s",
    ),
    (
        "observation set of size 21",
        lambda: observation.observation_set_of_size(21),
        ValueError,
        r"observation size must be one of \[13, 20, 27\], got 21",
    ),
    (
        "episode plot without keys",
        lambda: _plot({"time": [0.0, 1.0]}),
        KeyError,
        r"history lacks \['q9'",
    ),
    (
        "episode plot to a directory",
        lambda: _plot(_HISTORY, "/tmp"),
        ValueError,
        r"plot /tmp: is a directory",
    ),
    (
        "episode plot over a device",
        lambda: _plot(_HISTORY, "/dev/null"),
        ValueError,
        r"plot /dev/null: is a character device",
    ),
]


@pytest.mark.parametrize(
    "what,call,exc,pattern", BAD_INPUT_CASES, ids=[c[0] for c in BAD_INPUT_CASES]
)
def test_bad_input_is_refused_by_name(what, call, exc, pattern):
    with pytest.raises(exc) as err:
        call()
    assert re.search(pattern, str(err.value)), (
        f"{what}: message {str(err.value)!r} lacks {pattern!r}"
    )


def test_numpy_scalars_are_numbers_everywhere():
    """numpy floats and ints pass wherever a number is taken (the validation layer's rule)."""
    env = WingDeployEnv(
        reward_weights={"time": np.float32(1.0), "peak_roll": np.float64(0.5)},
        deadline=np.float64(1.0),
        launch_speed=np.int64(30),
        randomize={"air_density": (np.float32(1.0), np.float32(1.2))},
        wind={"sidewind": (np.float32(-1.0), np.float32(1.0))},
    )
    assert env.config.reward.time == 1.0 and type(env.config.reward.time) is float
    _, info = env.reset(seed=0, options={"wind": np.array([0.0, 1.0, 0.0], np.float32)})
    assert info["scenario"]["wind"].tolist() == [0.0, 1.0, 0.0]
    assert AircraftParams(n_strips=np.int32(8), wing_mass=np.float32(0.25)).n_strips == 8


def test_every_row_is_in_the_generated_table():
    """docs/bad_input.md lists every row of every BAD_INPUT_CASES (regenerate it with
    ``python scripts/bad_input_table.py`` after adding one)."""
    from pathlib import Path

    import test_cli
    import test_cli_bad_input

    doc = (Path(__file__).resolve().parents[1] / "docs" / "bad_input.md").read_text()
    for cases in (BAD_INPUT_CASES, test_cli.BAD_INPUT_CASES, test_cli_bad_input.BAD_INPUT_CASES):
        for what, *_ in cases:
            assert f"| {' '.join(what.split())} |" in doc, f"{what!r} missing: regenerate the table"
