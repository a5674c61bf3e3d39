"""``WingDeployEnv``: Gymnasium environment of the synchronized deployment of folding wings."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from deploy_env import checks
from deploy_env.envs.batch import DeploymentBatch
from deploy_env.envs.config import known_arguments, make_config, safety_steps, validate_options
from deploy_env.envs.episodes import step_first_episode
from deploy_env.envs.observation import OBS_BOUND, OBS_PRIVILEGED, OBS_SENSORS


def check_discrete_action(action, n: int = 2) -> int:
    """A valid Discrete(n) action as int; anything else raises, naming the value and the range."""
    if type(action) is int and 0 <= action < n:  # the common case first (a bool is no int here)
        return action
    if isinstance(action, bool | np.bool_):
        raise ValueError(
            f"action must be an integer in {{0, ..., {n - 1}}}, got the bool {action!r}"
        )
    if isinstance(action, np.ndarray):
        if action.shape != () or not np.issubdtype(action.dtype, np.integer):
            raise ValueError(
                f"action must be an integer in {{0, ..., {n - 1}}} (scalar), got array "
                f"of shape {action.shape} and dtype {action.dtype}"
            )
        action = action.item()
    if not isinstance(action, int | np.integer):
        raise ValueError(
            f"action must be an integer in {{0, ..., {n - 1}}}, got {action!r} ({type(action).__name__})"
        )
    if not 0 <= int(action) < n:
        raise ValueError(f"action must be in {{0, ..., {n - 1}}}, got {int(action)}")
    return int(action)


def check_seed(seed, name: str = "seed"):
    """None or an integer >= 0 (not a bool, not a float): what ``reset(seed=...)`` takes."""
    return None if seed is None else checks.integer(f"{name} (or None)", seed, 0)


def check_render_mode(render_mode, modes=("rgb_array",)):
    """None or one of ``modes``."""
    if render_mode is None or (isinstance(render_mode, str) and render_mode in modes):
        return render_mode
    raise ValueError(f"render_mode must be None or one of {list(modes)}, got {render_mode!r}")


class WingDeployEnv(gym.Env):
    """Deployment of the two folding wings of a tube-launched aircraft in a wind.

    ## Description
    After launch, springs push the two wings of the aircraft into the airstream; the air then
    sweeps each wing through gamma0 = 120 deg about a tilted revolute hinge until it locks
    (Djerassi & Viderman, "Aircraft with Synchronically Deployed Wings", J. Aircraft 1996).
    A transmission can couple the wings so that they move together (u10 = u9, note Eq. 3) and
    release them again.  In a sidewind uncoupled wings deploy unevenly and one may never lock;
    coupling them up to an angle gamma and then releasing ("partially synchronized
    deployment") completes in stronger winds, sooner, with smaller lock impacts and less roll.
    The agent decides, every control interval, whether the transmission is engaged.  The
    dynamics are the note's 10-degree-of-freedom model (fuselage, two wings with flapwise
    elasticity, two hinges) with strip-theory aerodynamics; see ``docs/MODEL.md``.

    ## Action space
    ``Discrete(2)``: 0 = transmission released, 1 = engaged, applied at the start of each
    control interval (``control_dt``, 5 ms).  The transmission is a slip clutch of finite
    torque (``transmission_torque_capacity``, 2.0 N m): engaged while u9 != u10 it slips at its
    kinetic torque until the hinge rates meet, then sticks (u10 = u9) while the torque it must
    carry stays within its capacity; engaged after one wing has locked, it holds the other wing
    (up to its capacity) until released.  Only a rigid transmission (an infinite capacity)
    engages impulsively (transmission impulse J9 = -J10, penalised).

    ## Observation space
    ``Box(-10, 10, (13,), float32)`` for ``observation="sensors"`` (what on-board sensors
    give: rows 0-12 below), ``Box(-10, 10, (27,), float32)`` for ``"privileged"`` (rows 0-26
    of sets sensors and privileged: also the air velocity at the aircraft, the airspeed
    vector, the attitude quaternion and the wing elasticity), ``Box(-10, 10, (20,), float32)``
    for ``"avionics"`` (what a real aircraft carries: rows 0-12 and the rows of set avionics,
    13-19).  Each entry is ``quantity / scale`` (the table is generated from
    :mod:`deploy_env.envs.observation`, and ``tests/test_env.py`` checks that this copy of it
    is the same).

    "avionics": A is the body frame, a1 forward along the fuselage (the note's longitudinal
    axis), a2 to starboard (wing B), a3 down.  Air data from a probe on the nose (a1 =
    fuselage_length / 2): V = v + omega x r_probe - w (the air velocity w taken at the
    probe), airspeed abs(V), alpha = atan2(V3, V1), beta = asin(V2 / abs(V)).  The torque
    sensor reads the torque the transmission applies to hinge B (C gets -T): sticking with a
    wing free, the Lagrange multiplier of u10 = u9 (the wings' asymmetric load while coupled;
    with one wing locked or on its stop, the torque that holds the other); slipping, the
    clutch's kinetic torque -T_k sgn(u9 - u10) (1.6 N m by default); 0 when released and when
    both wings are held (the transmission is then redundant with the locks).  The
    accelerometer at A* reads the specific force a - g in A (u' from the integrator's
    dynamics in the current mode at the end of the interval; in free fall it reads 0, at
    rest on a ground it would read -g along a3, i.e. g upward).  ``sensor_noise`` (True,
    False or a factor in [0, 10]) scales additive white Gaussian noise on the rows with a
    sigma below; each episode's noise comes from its own random stream
    (``STREAM_SENSOR_NOISE``), so seeded runs are reproducible and the dynamics untouched.
    Values are not clipped while the episode runs: beyond +-10 it ends as
    ``state_out_of_range``, and only that last observation is bounded to +-10 (a non-finite
    entry reads 0).

    | idx | name | value | unit | set | noise sigma (avionics) | meaning |
    |---:|---|---|---|---|---|---|
    | 0 | `hinge_angle_B` | q9 / gamma0 | rad | sensors | 0.00105 rad | hinge angle of wing B over the lock angle |
    | 1 | `hinge_angle_C` | q10 / gamma0 | rad | sensors | 0.00105 rad | hinge angle of wing C over the lock angle |
    | 2 | `hinge_rate_B` | u9 / 20 | rad/s | sensors | 0.296 rad/s | hinge rate of wing B |
    | 3 | `hinge_rate_C` | u10 / 20 | rad/s | sensors | 0.296 rad/s | hinge rate of wing C |
    | 4 | `roll_rate` | u4 / 20 | rad/s | sensors | 0.00244 rad/s | body rate p about a1 |
    | 5 | `pitch_rate` | u5 / 20 | rad/s | sensors | 0.00244 rad/s | body rate q about a2 |
    | 6 | `yaw_rate` | u6 / 20 | rad/s | sensors | 0.00244 rad/s | body rate r about a3 |
    | 7 | `roll` | phi / pi | rad | sensors | - | 3-2-1 roll of the fuselage |
    | 8 | `pitch` | theta / (pi/2) | rad | sensors | - | 3-2-1 pitch of the fuselage |
    | 9 | `transmission_engaged` | 0 or 1 | - | sensors | - | the transmission couples the wings |
    | 10 | `locked_B` | 0 or 1 | - | sensors | - | wing B has locked |
    | 11 | `locked_C` | 0 or 1 | - | sensors | - | wing C has locked |
    | 12 | `time` | t / deadline | s | sensors | - | time since launch over the deadline |
    | 13 | `wind_north` | w . n1 / 20 | m/s | privileged | - | air velocity at the aircraft in N, north |
    | 14 | `wind_east` | w . n2 / 20 | m/s | privileged | - | air velocity at the aircraft in N, east |
    | 15 | `wind_down` | w . n3 / 20 | m/s | privileged | - | air velocity at the aircraft in N, down |
    | 16 | `airspeed_a1` | (v - w) . a1 / 40 | m/s | privileged | - | airspeed vector in A, along a1 |
    | 17 | `airspeed_a2` | (v - w) . a2 / 40 | m/s | privileged | - | airspeed vector in A, along a2 |
    | 18 | `airspeed_a3` | (v - w) . a3 / 40 | m/s | privileged | - | airspeed vector in A, along a3 |
    | 19 | `quat_w` | q_w | - | privileged | - | attitude quaternion of A in N, scalar part |
    | 20 | `quat_x` | q_x | - | privileged | - | attitude quaternion, x |
    | 21 | `quat_y` | q_y | - | privileged | - | attitude quaternion, y |
    | 22 | `quat_z` | q_z | - | privileged | - | attitude quaternion, z |
    | 23 | `elastic_B` | q7 / 0.5 | rad | privileged | - | flapwise elastic angle of wing B |
    | 24 | `elastic_C` | q8 / 0.5 | rad | privileged | - | flapwise elastic angle of wing C |
    | 25 | `elastic_rate_B` | u7 / 50 | rad/s | privileged | - | flapwise elastic rate of wing B |
    | 26 | `elastic_rate_C` | u8 / 50 | rad/s | privileged | - | flapwise elastic rate of wing C |
    | 13 | `airspeed` | abs(V) / 40 | m/s | avionics | 1 m/s | true airspeed at the nose probe at a1 = fuselage_length / 2 from A* |
    | 14 | `alpha` | atan2(V . a3, V . a1) / pi | rad | avionics | 0.00873 rad | angle of attack of the fuselage |
    | 15 | `beta` | asin(V . a2 / abs(V)) / (pi/2) | rad | avionics | 0.00873 rad | sideslip angle of the fuselage |
    | 16 | `transmission_torque` | T / 5 | N m | avionics | 0.05 N m | torque of the transmission on hinge B (C: -T) |
    | 17 | `accel_a1` | (a - g) . a1 / 19.6133 | m/s^2 | avionics | 0.0118 m/s^2 | specific force at A*, along a1 |
    | 18 | `accel_a2` | (a - g) . a2 / 19.6133 | m/s^2 | avionics | 0.0118 m/s^2 | specific force at A*, along a2 |
    | 19 | `accel_a3` | (a - g) . a3 / 19.6133 | m/s^2 | avionics | 0.0118 m/s^2 | specific force at A*, along a3 |

    | noisy row | sigma at control_dt = 5 ms | with control_dt | source |
    |---|---|---|---|
    | `hinge_angle_B` | 0.00105 rad | fixed | ams AS5048A datasheet: sensor output noise 0.06 deg rms (14 bit) |
    | `hinge_angle_C` | 0.00105 rad | fixed | ams AS5048A datasheet: sensor output noise 0.06 deg rms (14 bit) |
    | `hinge_rate_B` | 0.296 rad/s | 1 / control_dt | two AS5048A readings one control interval apart: sqrt(2) 0.06 deg / control_dt |
    | `hinge_rate_C` | 0.296 rad/s | 1 / control_dt | two AS5048A readings one control interval apart: sqrt(2) 0.06 deg / control_dt |
    | `roll_rate` | 0.00244 rad/s | sqrt(1 / control_dt) | Bosch BMG160 (BMI055 class): 0.014 deg/s/sqrt(Hz) x sqrt(1 / (2 control_dt)) |
    | `pitch_rate` | 0.00244 rad/s | sqrt(1 / control_dt) | Bosch BMG160 (BMI055 class): 0.014 deg/s/sqrt(Hz) x sqrt(1 / (2 control_dt)) |
    | `yaw_rate` | 0.00244 rad/s | sqrt(1 / control_dt) | Bosch BMG160 (BMI055 class): 0.014 deg/s/sqrt(Hz) x sqrt(1 / (2 control_dt)) |
    | `airspeed` | 1 m/s | fixed | 9 g multihole probe, wind-tunnel MAE 0.44 m/s, 0.16 deg (Stuber et al. 2025, arXiv:2505.03331), about doubled for flight outside its 3-27 m/s, +-35 deg calibration |
    | `alpha` | 0.00873 rad | fixed | 9 g multihole probe, wind-tunnel MAE 0.44 m/s, 0.16 deg (Stuber et al. 2025, arXiv:2505.03331), about doubled for flight outside its 3-27 m/s, +-35 deg calibration |
    | `beta` | 0.00873 rad | fixed | 9 g multihole probe, wind-tunnel MAE 0.44 m/s, 0.16 deg (Stuber et al. 2025, arXiv:2505.03331), about doubled for flight outside its 3-27 m/s, +-35 deg calibration |
    | `transmission_torque` | 0.05 N m | fixed | 1 % of a +-5 N m strain-gauge torque cell's range (an assumed total error) |
    | `accel_a1` | 0.0118 m/s^2 | sqrt(1 / control_dt) | Bosch BMA280 (BMI055 class): 120 ug/sqrt(Hz) x sqrt(1 / (2 control_dt)) |
    | `accel_a2` | 0.0118 m/s^2 | sqrt(1 / control_dt) | Bosch BMA280 (BMI055 class): 120 ug/sqrt(Hz) x sqrt(1 / (2 control_dt)) |
    | `accel_a3` | 0.0118 m/s^2 | sqrt(1 / control_dt) | Bosch BMA280 (BMI055 class): 120 ug/sqrt(Hz) x sqrt(1 / (2 control_dt)) |

    If the state ever leaves the bounds (a tumbling aircraft) the episode ends with
    ``failure="state_out_of_range"``: observations are never clipped in silence.

    ## Rewards
    ``+success_bonus`` (10) when both wings have locked; ``-failure_penalty`` (10) on failure;
    each step ``-time * control_dt`` (5 per s); at each lock ``-lock_impulse * |I|`` (5 per
    N m s, I from note Eqs. 14-15); ``-transmission_impulse * |J9|`` (5 per N m s) at each
    impulsive engagement; ``-peak_roll`` (0.02 per deg) times the increase of the peak |roll|.
    Weights: ``reward_weights`` (dict or :class:`~deploy_env.envs.batch.RewardWeights`).

    ## Starting state
    Launch: level, heading north at ``launch_speed`` (30 m/s relative to the ground), wings
    stowed and at rest, transmission released until the first action.  The wind of the episode
    is drawn from ``wind`` (default: sidewind uniform in +-18 m/s, head/backwind in +-15 m/s;
    the registered variants ``WingDeployStrong-v2`` and ``WingDeployGusty-v2`` differ only in
    it, ``WingDeployNote-v2``, the note's free-stream strip model, only in the aircraft: no
    leeward cross-flow wake, ``crossflow_wake_velocity_ratio = 1``, registered as the argument
    ``variant="WingDeployNote"``, under a user's ``params`` dict and shorthands; see
    :mod:`deploy_env.envs.variants`);
    ``randomize`` adds launch speed, air density, spring preload and stiffness.

    ## Episode end
    Terminated on success (both wings locked) or failure: ``"deadline"`` (``deadline`` s, 1.5,
    passed), ``"roll_limit"`` (|roll| beyond ``roll_limit_deg``, 90), ``"state_out_of_range"``
    (an observation beyond +-10, or a state that fails the physical validity check of
    ``deploy_env/physics/validity.py``: non-finite, a rate, angle or lock impulse beyond its
    bound, docs/MODEL.md 3.1; the episode then ends with the last valid state and its
    observation).  ``"state_out_of_range"`` ends the episode even where both wings have locked:
    it is never a success.
    The env ends every episode itself at its deadline, after ``ceil(deadline / control_dt)``
    steps (300 by default); no ``TimeLimit`` is registered.  As a safety net it truncates 10
    steps beyond that (``max_episode_steps``), with the end info.  ``gym.make(...,
    max_episode_steps=n)`` still adds Gymnasium's ``TimeLimit`` of n steps.

    ## Info
    Every step: ``time`` (s), ``hinge_angle`` (q9, q10 rad), ``hinge_rate`` (rad/s),
    ``transmission_engaged``, ``locked`` (two bools), ``roll_deg``; ``reset`` gives these and
    ``scenario``.  At the end also
    ``success``, ``failure`` (None or a name above), ``t_B``, ``t_C`` (lock times, s; -1 for a
    wing that never locked), ``I_B``, ``I_C`` (lock impulses J9, J10 of Eqs. 14-15, N m s,
    negative: they stop the wing), ``transmission_impulse`` (sum |J9|, N m s),
    ``peak_roll_deg``, ``slip_time`` (s) and ``slip_energy`` (J) of the transmission's slip
    clutch, ``completion_time`` (-1 on failure), ``release_deg`` (the mean hinge angle at the
    first release of the transmission, deg; -1 if it was never released) and ``scenario`` (wind, gust,
    turbulence, launch speed, air density, spring preload, stiffness).

    ## Arguments
    ``configuration`` ("LD" | "UD"), ``stiffness`` ("rigid" or N m/rad in [100, 1e5]),
    ``wind`` (:class:`~deploy_env.wind.distribution.WindDistribution` or dict of its fields),
    ``observation`` ("sensors" | "privileged" | "avionics"), ``sensor_noise`` (True, False or
    a factor in [0, 10]; "avionics" only), ``reward_weights``, ``deadline`` (s),
    ``control_dt`` (s), ``roll_limit_deg``, ``launch_speed`` (m/s), ``randomize`` (True, a list
    of names, or a dict name -> (lo, hi)), ``params`` (an
    :class:`~deploy_env.physics.params.AircraftParams`, or a dict of its fields),
    ``variant`` (the name or id of a registered variant, :mod:`deploy_env.envs.variants`: its
    winds and aircraft as the defaults; the variants' ids pass it), ``render_mode`` ("rgb_array"),
    ``source`` (where each episode's winds come from, a
    :class:`~deploy_env.envs.sources.ScenarioSource`; default the ``wind`` distribution).
    Numbers are checked by :mod:`deploy_env.checks`: a bool or a string is not a number.

    ``params`` as an ``AircraftParams`` is the whole aircraft; as a dict it changes those fields
    of the default (or the variant's) aircraft.  ``configuration`` and ``stiffness`` are
    shorthands for two of its fields: given with ``params`` they must agree with it, and a
    conflict (``params=AircraftParams(configuration="UD"), configuration="LD"``) is refused.
    ``reset(options=...)`` pins ``wind`` (north, east, down m/s), ``launch_speed``, ``gust``,
    ``turbulence``, ``air_density``, ``spring_preload``, ``stiffness``.

    ## Version History
    * v2: wider default winds (backwind +-15, sidewind +-18 m/s, from +-12 and +-15: under
      v1's a constant gamma was within 0.16 % of the per-scenario best, so the default task left
      a policy nothing to learn); the variants ``WingDeployStrong-v2`` (backwind +-18, sidewind
      +-25 m/s), ``WingDeployGusty-v2`` (gusts and turbulence) and ``WingDeployNote-v2`` (the
      note's free-stream strip model: no leeward wake) registered as ids.  The dynamics are
      v1's.
    * v1: the dynamics of the note's trade-off (docs/MODEL.md, docs/findings.md): the
      transmission is a slip clutch of finite torque (2.0 N m; ``slip_time`` and
      ``slip_energy`` in the final info; with it an engagement slips instead of jumping, so
      ``transmission_impulse`` is 0 unless the capacity is infinite); a lock or a fold-back stop
      seats an elastic wing (its lock impulse tends to the rigid one as k grows) and elastic
      wings leave the tube preloaded; the wing strips see the fuselage's cross-flow
      (slender-body potential flow, the leeward separated wake) and the body carries its Munk
      loads with real 0.02 m^2 fins.  The step limit follows ``deadline / control_dt``; numbers
      are validated strictly (a bool or a string is not a number); each random wind component
      draws from its own child generator, so seeded scenarios differ from v0's.
    * v0: initial version (rigid transmission, hinge-only locks, free-stream strips, a net
      0.008 m^2 tail).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, render_mode: str | None = None, source=None, **kwargs: Any):
        self.config = make_config(**known_arguments(kwargs))
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self.action_space = spaces.Discrete(2)
        dim = self.config.obs_dim
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (dim,), dtype=np.float32)
        self._batch = DeploymentBatch(self.config, 1, parallel=False, source=source)
        self.max_episode_steps = safety_steps(self.config)
        self._needs_reset = True
        self._ended = False
        self._active = np.ones(1, dtype=bool)
        self._action = np.zeros(1, dtype=np.int64)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=check_seed(seed))
        opts = validate_options(options, self.config)
        self._batch.reset_one(0, self.np_random, opts)
        self._needs_reset = False
        self._ended = False
        return self._batch.observe()[0], self._batch.reset_info(0)

    def step(self, action):
        if self._needs_reset:
            when = "after the episode ended" if self._ended else "before reset()"
            raise RuntimeError(f"step() called {when}; call reset() first")
        self._action[0] = check_discrete_action(action)
        obs, reward, done, truncated, info = step_first_episode(
            self._batch, self._action, self._active, self.max_episode_steps
        )
        if done or truncated:
            self._needs_reset = True
            self._ended = True
        return obs, reward, done, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without render_mode; make the env with render_mode='rgb_array'"
            )
            return None
        if self._needs_reset and not self._ended:
            raise RuntimeError("render() called before reset(); call reset() first")
        from deploy_env.render.frame import render_frame

        return render_frame(self.config.params, self._batch.X[0], self._batch.step_info(0))

    @property
    def state(self) -> np.ndarray:
        """The full physical state x (21,) of docs/MODEL.md (a copy)."""
        return self._batch.X[0].copy()


OBSERVATION_TABLE = OBS_SENSORS + OBS_PRIVILEGED
