"""The task's configuration: the environment arguments and the reset options, validated.

:func:`make_config` turns the keyword arguments of ``gym.make("deploy_env/WingDeploy-v2", ...)``
(and of the vector envs) into a frozen :class:`TaskConfig`; :func:`validate_options` checks
``reset(options=...)``.  Every number goes through :mod:`deploy_env.checks` (a bool or a string
is not a number; numpy scalars are), so each error is a ``ValueError`` that names the argument,
its range and its unit.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from deploy_env import checks
from deploy_env.envs.variants import Variant, find_variant
from deploy_env.physics.params import AircraftParams
from deploy_env.wind.distribution import WindDistribution, gust_spec, validate_wind_vector

__all__ = [
    "ARGUMENTS",
    "RANDOMIZE_DEFAULTS",
    "OPTION_RANGES",
    "RESET_OPTIONS",
    "RewardWeights",
    "TaskConfig",
    "make_config",
    "validate_options",
    "safety_steps",
]

RANDOMIZE_DEFAULTS = {
    "launch_speed": (25.0, 35.0),  # m/s, tube exit speed spread
    "air_density": (0.909, 1.225),  # kg/m^3, ISA 3000 m .. sea level
    "spring_preload": (0.8, 1.2),  # N m, +-20 % spring tolerance
    "stiffness": (200.0, 2000.0),  # N m/rad, elastic wings only
}
OPTION_RANGES = {
    "launch_speed": (0.0, 60.0, "m/s"),
    "air_density": (0.3, 1.5, "kg/m^3"),
    "spring_preload": (0.0, 5.0, "N m"),
    "stiffness": (100.0, 1e5, "N m/rad"),
}
RESET_OPTIONS = (
    "wind",
    "launch_speed",
    "gust",
    "turbulence",
    "air_density",
    "spring_preload",
    "stiffness",
)
# the ranges of the scalar environment arguments: name -> (lo, hi, lo_open, unit); control_dt's
# upper bound is the deadline's lower one, so that no control interval outlasts the deadline
ARGUMENT_RANGES = {
    "deadline": (0.05, 10.0, False, "s"),
    "control_dt": (1e-3, 0.05, False, "s"),
    "roll_limit_deg": (1.0, 180.0, False, "deg"),
    "launch_speed": (0.0, 60.0, False, "m/s"),
}
ARGUMENTS = (
    "configuration",
    "stiffness",
    "wind",
    "observation",
    "reward_weights",
    "deadline",
    "control_dt",
    "roll_limit_deg",
    "launch_speed",
    "randomize",
    "params",
    "sensor_noise",
    "variant",
)
OBSERVATIONS = ("sensors", "privileged", "avionics")
SENSOR_NOISE_MAX = 10.0  # times the documented noise levels of the "avionics" set
REWARD_WEIGHT_MAX = 1e6
SAFETY_MARGIN_STEPS = 10  # the truncation safety net lies this many steps beyond the deadline


@dataclass(frozen=True)
class RewardWeights:
    """Reward = success_bonus [on success] - failure_penalty [on failure]
    - time * (control interval, each step) - lock_impulse * |I| (at each lock)
    - transmission_impulse * |J9| (at each impulsive engagement or clamp)
    - peak_roll * (increase of the running peak |roll|, deg).

    The transmission-impulse term acts only with a rigid transmission
    (``transmission_torque_capacity = inf``): the default slip clutch of finite capacity
    engages and clamps without an impulse (it slips instead), so with it J9 is 0 and the term
    is 0 (``tests/test_clutch.py``); it is kept for the rigid model of the note.

    Defaults: completion dominates (a success is worth 2 x 10 against a failure); a typical
    0.3 s deployment costs 1.5, two locks of 0.3 N m s 3, a 40 deg roll 0.8, so the three
    secondary goals of the note (sooner, smaller impacts, less roll) weigh about alike.
    Each weight is a number in [0, 1e6] (numpy scalars accepted, bools and strings refused).
    """

    success_bonus: float = 10.0
    failure_penalty: float = 10.0
    time: float = 5.0  # per s
    lock_impulse: float = 5.0  # per N m s
    transmission_impulse: float = 5.0  # per N m s
    peak_roll: float = 0.02  # per deg

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = checks.number(
                f"reward weight {f.name}", getattr(self, f.name), 0.0, REWARD_WEIGHT_MAX
            )
            object.__setattr__(self, f.name, v)


@dataclass(frozen=True)
class TaskConfig:
    """Everything that defines the task; built and validated from the environment arguments."""

    params: AircraftParams = field(default_factory=AircraftParams)
    wind: WindDistribution = field(default_factory=WindDistribution)
    randomize: dict = field(default_factory=dict)
    observation: str = "sensors"
    reward: RewardWeights = field(default_factory=RewardWeights)
    deadline: float = 1.5
    control_dt: float = 0.005
    roll_limit_deg: float = 90.0
    launch_speed: float = 30.0
    turbulence_dt: float = 0.01
    sensor_noise: float = 1.0  # scale of the "avionics" set's noise (observation.NOISE_ROWS)

    @property
    def obs_names(self) -> tuple[str, ...]:
        from deploy_env.envs.observation import observation_names

        return observation_names(self.observation)

    @property
    def obs_dim(self) -> int:
        return len(self.obs_names)

    @property
    def max_steps(self) -> int:
        """Control intervals until the deadline: ``ceil(deadline / control_dt)``."""
        return int(math.ceil(self.deadline / self.control_dt - 1e-9))


def safety_steps(config: TaskConfig, max_episode_steps=None) -> int:
    """The truncation safety net of an env: ``max_episode_steps`` if given (an integer >= 1),
    else ``deadline / control_dt`` plus a margin (the deadline ends every episode first)."""
    if max_episode_steps is None:
        return config.max_steps + SAFETY_MARGIN_STEPS
    return checks.integer("max_episode_steps", max_episode_steps, 1, None)


def _stiffness(value) -> float:
    """``"rigid"`` (math.inf) or a number in [100, 1e5] N m/rad."""
    if isinstance(value, str) and value == "rigid":
        return math.inf
    lo, hi, unit = OPTION_RANGES["stiffness"]
    try:
        return checks.number("stiffness", value, lo, hi, unit=unit)
    except ValueError:
        raise ValueError(
            f"stiffness must be 'rigid' or a finite number in [{lo:g}, {hi:g}] {unit}, "
            f"got {value!r}"
        ) from None


def _params(params, configuration, stiffness, variant: Variant) -> AircraftParams:
    """The aircraft: the variant's (``AircraftParams()`` with its ``params``), changed by
    ``params`` (a dict of fields; an ``AircraftParams`` is the whole aircraft instead) and by
    the shorthands ``configuration`` and ``stiffness``; a shorthand must agree with a value
    ``params`` gives for the same field."""
    if isinstance(params, AircraftParams):
        base, given = params, {}
    elif params is None or isinstance(params, dict):
        given = dict(params or {})
        names = {f.name for f in dataclasses.fields(AircraftParams)}
        unknown = sorted(map(repr, set(given) - names))
        if unknown:
            raise ValueError(
                f"unknown AircraftParams field(s) [{', '.join(unknown)}] in params; known: "
                f"{sorted(names)}"
            )
        base = None
    else:
        raise ValueError(
            f"params must be an AircraftParams or a dict of its fields, got {params!r}"
        )
    if configuration is not None:
        checks.choice("configuration", configuration, ("LD", "UD"))
    k = None if stiffness is None else _stiffness(stiffness)
    if base is not None:  # the whole aircraft: the shorthands may only repeat it
        if configuration is not None and configuration != base.configuration:
            raise ValueError(
                f"configuration={configuration!r} conflicts with params.configuration="
                f"{base.configuration!r}; give the configuration in one place"
            )
        if k is not None and k != base.wing_stiffness:
            raise ValueError(
                f"stiffness={stiffness!r} conflicts with params.wing_stiffness="
                f"{base.wing_stiffness!r}; give the stiffness in one place"
            )
        return base
    for name, field_name, value in (
        ("configuration", "configuration", configuration),
        ("stiffness", "wing_stiffness", k),
    ):
        if value is None:
            continue
        if field_name in given and given[field_name] != value:
            raise ValueError(
                f"{name}={value!r} conflicts with params[{field_name!r}]="
                f"{given[field_name]!r}; give the {name} in one place"
            )
        given[field_name] = value
    try:
        return variant.aircraft(**given)
    except TypeError as e:  # e.g. a field of the wrong type
        raise ValueError(f"params: {e}") from None


def _wind(wind, variant: Variant) -> WindDistribution:
    if wind is None:
        return variant.wind
    if isinstance(wind, WindDistribution):
        return wind
    if isinstance(wind, dict):
        names = {f.name for f in dataclasses.fields(WindDistribution)}
        unknown = sorted(set(map(str, wind)) - names)
        if unknown:
            raise ValueError(f"unknown wind field(s) {unknown}; known: {sorted(names)}")
        return WindDistribution(**wind)
    raise ValueError(f"wind must be a WindDistribution or a dict of its fields, got {wind!r}")


def _reward(reward_weights) -> RewardWeights:
    if reward_weights is None:
        return RewardWeights()
    if isinstance(reward_weights, RewardWeights):
        return reward_weights
    if isinstance(reward_weights, dict):
        names = [f.name for f in dataclasses.fields(RewardWeights)]
        unknown = sorted(map(repr, set(reward_weights) - set(names)))
        if unknown:
            raise ValueError(
                f"unknown reward weight(s) [{', '.join(unknown)}]; known: {sorted(names)}"
            )
        return RewardWeights(**reward_weights)
    raise ValueError(f"reward_weights must be a RewardWeights or a dict, got {reward_weights!r}")


def _randomize(randomize, rigid: bool) -> dict:
    """``randomize``: None/False (nothing), True (every quantity that applies), a list of
    names, or a dict name -> None (its default range) or (lo, hi)."""
    usage = (
        f"randomize must be True, False, None, a list of names from {list(RANDOMIZE_DEFAULTS)} "
        "or a dict name -> (lo, hi)"
    )
    if randomize is None or randomize is False:
        return {}
    if randomize is True:
        return {n: r for n, r in RANDOMIZE_DEFAULTS.items() if n != "stiffness" or not rigid}
    if isinstance(randomize, dict):
        items = list(randomize.items())
    elif isinstance(randomize, list | tuple | set | frozenset):
        items = [(n, None) for n in randomize]
    else:
        raise ValueError(f"{usage}, got {randomize!r}")
    out = {}
    for name, rng in items:
        if not isinstance(name, str) or name not in RANDOMIZE_DEFAULTS:
            raise ValueError(
                f"randomize: unknown quantity {name!r}; known: {sorted(RANDOMIZE_DEFAULTS)}"
            )
        olo, ohi, unit = OPTION_RANGES[name]
        if rng is None:
            rng = RANDOMIZE_DEFAULTS[name]
        lo, hi = checks.vector(f"randomize[{name!r}] (lo, hi)", rng, 2, olo, ohi, unit=unit)
        if lo > hi:
            raise ValueError(f"randomize[{name!r}] must have lo <= hi, got {rng!r}")
        if name == "stiffness" and rigid:
            raise ValueError("randomize['stiffness'] needs elastic wings (stiffness=<number>)")
        out[name] = (float(lo), float(hi))
    return out


def known_arguments(kwargs: dict) -> dict:
    """``kwargs`` if every key is an environment argument (``ARGUMENTS``), else a TypeError
    naming the unknown ones (as a Python call with an unexpected keyword does)."""
    unknown = set(kwargs) - set(ARGUMENTS)
    if unknown:
        raise TypeError(
            f"unknown argument(s) {sorted(unknown)}; WingDeploy-v2 takes {list(ARGUMENTS)}"
        )
    return kwargs


def make_config(
    configuration=None,
    stiffness=None,
    wind=None,
    observation="sensors",
    reward_weights=None,
    deadline=1.5,
    control_dt=0.005,
    roll_limit_deg=90.0,
    launch_speed=30.0,
    randomize=None,
    params=None,
    sensor_noise=True,
    variant=None,
) -> TaskConfig:
    """Validate the environment arguments (errors name the argument and its allowed range).

    ``variant`` (None: the default task; else the name or id of a registered variant,
    :mod:`deploy_env.envs.variants`) sets the defaults: its winds unless ``wind`` is given, and
    its aircraft (``AircraftParams()`` with the variant's ``params``).  The aircraft is then
    changed, in this one place, by ``params`` and the shorthands:

    * ``configuration`` ("LD" default) and ``stiffness`` ("rigid" default) set those two
      fields of the variant's aircraft;
    * ``params`` as a dict of ``AircraftParams`` fields sets those fields and keeps the
      variant's others (the variant sets the defaults of the fields the user does not give);
    * ``params`` as an ``AircraftParams`` is the whole aircraft: it replaces the variant's
      changes whole.  With it, leave the shorthands out (or give the values it has).

    A shorthand that conflicts with a value of ``params`` is refused, never resolved in
    silence.  ``sensor_noise``: True (the documented levels), False (none) or a factor in
    [0, 10] on them; it acts on ``observation="avionics"`` only.
    """
    spec = find_variant(variant)
    params = _params(params, configuration, stiffness, spec)
    number = {
        name: checks.number(name, value, lo, hi, lo_open=lo_open, unit=unit)
        for name, value, (lo, hi, lo_open, unit) in (
            (n, v, ARGUMENT_RANGES[n])
            for n, v in (
                ("deadline", deadline),
                ("control_dt", control_dt),
                ("roll_limit_deg", roll_limit_deg),
                ("launch_speed", launch_speed),
            )
        )
    }
    return TaskConfig(
        params=params,
        wind=_wind(wind, spec),
        randomize=_randomize(randomize, params.rigid),
        observation=checks.choice("observation", observation, OBSERVATIONS),
        reward=_reward(reward_weights),
        deadline=number["deadline"],
        control_dt=number["control_dt"],
        roll_limit_deg=number["roll_limit_deg"],
        launch_speed=number["launch_speed"],
        sensor_noise=_sensor_noise(sensor_noise),
    )


def _sensor_noise(value) -> float:
    """True (1), False (0) or a factor in [0, SENSOR_NOISE_MAX] on the documented levels."""
    if isinstance(value, bool | np.bool_):
        return 1.0 if value else 0.0
    name = "sensor_noise (True, False or a factor on the documented levels)"
    return checks.number(name, value, 0.0, SENSOR_NOISE_MAX)


def _turbulence_option(value):
    if value is None:
        return None
    if isinstance(value, dict) and set(value) <= {"w20", "altitude"} and "w20" in value:
        w20 = checks.number("turbulence['w20']", value["w20"], 0.0, 60.0, unit="m/s")
        alt = checks.number(
            "turbulence['altitude']", value.get("altitude", 50.0), 3.048, 304.8, unit="m"
        )
        return {"w20": w20, "altitude": alt}
    raise ValueError(
        f"turbulence must be None or a dict with keys w20 (m/s), altitude (m), got {value!r}"
    )


def _gust_option(value):
    if value is None:
        return None
    if isinstance(value, dict) and set(value) == {"peak", "start", "half_length"}:
        peak, start, half_length = gust_spec(value["peak"], value["start"], value["half_length"])
        return {"peak": peak, "start": start, "half_length": half_length}
    raise ValueError(
        "gust must be None or a dict with keys peak (3,), start (m), half_length (m), "
        f"got {value!r}"
    )


def validate_options(options, config: TaskConfig) -> dict:
    """Check ``reset(options=...)``: unknown keys and out-of-range values raise by name."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"options must be None or a dict, got {options!r}")
    unknown = sorted(map(repr, set(options) - set(RESET_OPTIONS)))
    if unknown:
        raise ValueError(
            f"unknown reset option(s) [{', '.join(unknown)}]; known: {list(RESET_OPTIONS)}"
        )
    out = {}
    for name, value in options.items():
        if name == "wind":
            out[name] = validate_wind_vector(value)
        elif name == "gust":
            out[name] = _gust_option(value)
        elif name == "turbulence":
            out[name] = _turbulence_option(value)
        elif name == "stiffness" and config.params.rigid:
            raise ValueError(
                "option stiffness needs an environment made with elastic wings (stiffness=<number>)"
            )
        else:
            lo, hi, unit = OPTION_RANGES[name]
            out[name] = checks.number(name, value, lo, hi, unit=unit)
    return out


def public_scenario(scen: dict) -> dict:
    """A copy of a scenario dict (arrays copied, nested dicts too) for an info."""
    out = {}
    for k, v in scen.items():
        if isinstance(v, np.ndarray):
            out[k] = v.copy()
        elif isinstance(v, dict):
            out[k] = {kk: (vv.copy() if isinstance(vv, np.ndarray) else vv) for kk, vv in v.items()}
        else:
            out[k] = v
    return out
