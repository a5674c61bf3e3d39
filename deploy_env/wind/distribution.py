"""The per-episode wind: pluggable random components, the distribution, and the packing.

Each random part of an episode's wind is a :class:`WindComponent` (the mean wind, the 1-cosine
gust of :mod:`deploy_env.wind.gust`, the Dryden turbulence of :mod:`deploy_env.wind.dryden`),
registered with :func:`wind_component`.  Each draws from its *own* child generator: an episode
draws one 63-bit entropy from its generator (the env's ``np_random``), and component k draws
from child k of ``numpy.random.SeedSequence(entropy)`` (``SeedSequence.spawn``'s k-th child),
k being the component's fixed ``stream`` number.  So adding a component (with the next free
stream number) shifts no existing component's numbers, and switching the gust or turbulence on
or off changes no mean wind.  The turbulence samples and the env's ``randomize`` draws have
streams of their own too (``STREAM_TURBULENCE_NOISE``, ``STREAM_RANDOMIZE``): every child
stream that is not a component is numbered in :mod:`deploy_env.streams`, with
:class:`EpisodeStreams` (re-exported here).

Adding a wind component: one class here (its ``key`` in the scenario, its ``stream``, the
``WindDistribution`` fields it reads with their ranges, and :meth:`WindComponent.draw`), its
fields on :class:`WindDistribution`, and, if it changes the air velocity, its term in the
compiled :func:`deploy_env.wind.field.wind_at` (with its slot in ``WIND_ROWS``) and in
:func:`build_wind`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from deploy_env import checks
from deploy_env.streams import RESERVED_STREAMS, STREAM_TURBULENCE_NOISE, EpisodeStreams
from deploy_env.wind import dryden
from deploy_env.wind.dryden import (  # noqa: F401  (re-exported: the model's public names)
    ALTITUDE_MAX,
    ALTITUDE_MIN,
    W20_LIGHT,
    W20_MODERATE,
    W20_SEVERE,
    WIND_LIMIT,
    DiscreteFilter,
    DrydenScales,
    discrete_dryden_filter,
    dryden_autocorrelation,
    dryden_psd,
    dryden_scales,
    dryden_series,
    integral_length_scale,
)
from deploy_env.wind.field import NW_BASE, WIND, wind_vector
from deploy_env.wind.gust import DISTANCE_LIMIT, gust_spec, gust_velocity  # noqa: F401

__all__ = [
    *dryden.__all__,  # the Dryden model's public names, re-exported
    "gust_spec",
    "gust_velocity",
    "EpisodeStreams",
    "WindComponent",
    "WIND_COMPONENTS",
    "wind_component",
    "WindDistribution",
    "turbulence_samples",
    "wind_width",
    "build_wind",
    "validate_wind_vector",
]


def _streams(rng) -> EpisodeStreams:
    return rng if isinstance(rng, EpisodeStreams) else EpisodeStreams(rng)


def _range(name: str, value, lo_bound: float, hi_bound: float, unit: str, strict_lo=False):
    """Validate a (lo, hi) range within the allowed bounds; returns a tuple of floats."""
    op = "<" if strict_lo else "<="
    allowed = f"{lo_bound:g} {op} lo <= hi <= {hi_bound:g} {unit}"
    msg = (
        f"WindDistribution.{name} must satisfy {allowed} (a pair of finite numbers), got {value!r}"
    )
    try:
        lo, hi = checks.vector(f"WindDistribution.{name}", value, 2, lo_bound, hi_bound)
    except ValueError:
        raise ValueError(msg) from None
    if lo > hi or (strict_lo and lo <= lo_bound):
        raise ValueError(msg)
    return (float(lo), float(hi))


def _uniform(rng: np.random.Generator, r) -> float:
    return float(r[0] + (r[1] - r[0]) * rng.random())


# ---- components --------------------------------------------------------------------------------


class WindComponent:
    """One random part of an episode's wind.

    ``key``: its entry in the scenario dict; ``stream``: its child stream number (fixed for
    ever); ``ranges``: the ``(lo, hi)`` fields of :class:`WindDistribution` it reads, name ->
    (lower bound, upper bound, unit, lower bound open); ``flags``: its bool fields;
    ``numbers``: its scalar fields, name -> (lo, hi).
    """

    key: str = ""
    stream: int = -1
    ranges: dict = {}
    flags: tuple = ()
    numbers: dict = {}

    def active(self, dist: WindDistribution) -> bool:
        """Whether ``dist`` switches the component on (off: None, and no generator is made)."""
        return True

    def draw(self, dist: WindDistribution, rng: np.random.Generator):
        """The component's value for one episode (None: absent), from its own ``rng``."""
        raise NotImplementedError


WIND_COMPONENTS: list[WindComponent] = []


def wind_component(cls):
    """Class decorator: register a :class:`WindComponent` (unique key and stream number)."""
    inst = cls()
    taken = {c.stream: c.key for c in WIND_COMPONENTS} | RESERVED_STREAMS
    if not inst.key or any(c.key == inst.key for c in WIND_COMPONENTS):
        raise ValueError(f"wind component key {inst.key!r} is empty or taken")
    if not (isinstance(inst.stream, int) and inst.stream >= 0) or inst.stream in taken:
        raise ValueError(
            f"wind component {inst.key!r}: stream {inst.stream!r} is not a free integer >= 0 "
            f"(taken: {taken})"
        )
    WIND_COMPONENTS.append(inst)
    return cls


L, D = WIND_LIMIT, DISTANCE_LIMIT


@wind_component
class MeanWind(WindComponent):
    """The constant wind of the episode (north, east, down), each component uniform."""

    key = "wind"
    stream = 0
    ranges = {
        "backwind": (-L, L, "m/s", False),
        "sidewind": (-L, L, "m/s", False),
        "vertical": (-L, L, "m/s", False),
    }

    def draw(self, dist, rng):
        u = rng.random(3)
        r = (dist.backwind, dist.sidewind, dist.vertical)
        return np.array([r[j][0] + (r[j][1] - r[j][0]) * u[j] for j in range(3)])


@wind_component
class Gust(WindComponent):
    """A 1-cosine gust (:mod:`deploy_env.wind.gust`), present with ``gust_probability``."""

    key = "gust"
    stream = 1
    ranges = {
        "gust_peak": (0.0, L, "m/s", False),
        "gust_start": (-D, D, "m", False),
        "gust_half_length": (0.0, D, "m", True),
    }
    flags = ("gust",)
    numbers = {"gust_probability": (0.0, 1.0)}

    def active(self, dist):
        return dist.gust

    def draw(self, dist, rng):
        if rng.random() >= dist.gust_probability:
            return None
        magnitude = _uniform(rng, dist.gust_peak)
        heading = 2.0 * math.pi * rng.random()
        return {
            "peak": np.array([magnitude * math.cos(heading), magnitude * math.sin(heading), 0.0]),
            "start": _uniform(rng, dist.gust_start),
            "half_length": _uniform(rng, dist.gust_half_length),
        }


@wind_component
class Turbulence(WindComponent):
    """Dryden turbulence (:mod:`deploy_env.wind.dryden`): its W20 and altitude; the samples
    themselves come from ``STREAM_TURBULENCE_NOISE`` when the wind is packed."""

    key = "turbulence"
    stream = 2
    ranges = {
        "turbulence_w20": (0.0, L, "m/s", False),
        "turbulence_altitude": (ALTITUDE_MIN, ALTITUDE_MAX, "m", False),
    }
    flags = ("turbulence",)

    def active(self, dist):
        return dist.turbulence

    def draw(self, dist, rng):
        return {
            "w20": _uniform(rng, dist.turbulence_w20),
            "altitude": _uniform(rng, dist.turbulence_altitude),
        }


# ---- the distribution --------------------------------------------------------------------------


@dataclass(frozen=True)
class WindDistribution:
    """Per-episode wind randomisation; :meth:`sample` draws one scenario.

    Ranges are ``(lo, hi)``, drawn uniformly (``lo == hi`` fixes the value).

    * ``backwind``: north component of the mean wind (m/s; + from behind, the launch being toward
      north, - a headwind), default (-15, 15).
    * ``sidewind``: east component (m/s; + from the port side), default (-18, 18).  (Until
      ``WingDeploy-v1`` the defaults were +-12 and +-15 m/s: a constant gamma was then nearly
      optimal for every wind; see :mod:`deploy_env.envs.variants`.)
    * ``vertical``: down component (m/s; + a downdraft), default (0, 0).
    * ``gust``: whether to draw a 1-cosine gust (default False); if on, it is present with
      probability ``gust_probability`` (default 1), its peak magnitude is uniform in
      ``gust_peak`` (default (0, 8) m/s) in a horizontal direction uniform in [0, 2 pi), its start
      (distance flown north) uniform in ``gust_start`` (default (0, 20) m) and its half-length
      ``d_m`` uniform in ``gust_half_length`` (default (5, 30) m).
    * ``turbulence``: whether to add Dryden turbulence (default False); if on, ``W20`` is uniform
      in ``turbulence_w20`` (default (0, 15) m/s, light to about moderate: ``W20_MODERATE`` =
      15.4 m/s) and the altitude uniform in ``turbulence_altitude`` (default (50, 50) m: the
      deployment happens just after the launch, low over the ground, and 50 m gives
      L_w = 50 m, L_u = L_v = 202 m, scales large against the 1.4 m span, as the uniform field of
      :mod:`deploy_env.wind.field` assumes; at W20 = 15 m/s, sigma_w = 1.5, sigma_u = 2.4 m/s).

    The mean wind and W20 are drawn independently (W20 is a turbulence-severity parameter here,
    not tied to the mean wind).  Each component draws from its own child stream
    (:class:`EpisodeStreams`), so switching gust or turbulence on or off, or adding a component,
    does not change the others' draws.  The fields are validated from the components'
    declarations (``WindComponent.ranges``, ``flags``, ``numbers``).
    """

    backwind: tuple[float, float] = (-15.0, 15.0)
    sidewind: tuple[float, float] = (-18.0, 18.0)
    vertical: tuple[float, float] = (0.0, 0.0)
    gust: bool = False
    gust_probability: float = 1.0
    gust_peak: tuple[float, float] = (0.0, 8.0)
    gust_start: tuple[float, float] = (0.0, 20.0)
    gust_half_length: tuple[float, float] = (5.0, 30.0)
    turbulence: bool = False
    turbulence_w20: tuple[float, float] = (0.0, 15.0)
    turbulence_altitude: tuple[float, float] = (50.0, 50.0)

    def __post_init__(self):
        for comp in WIND_COMPONENTS:
            for name, (lo, hi, unit, strict) in comp.ranges.items():
                value = _range(name, getattr(self, name), lo, hi, unit, strict)
                object.__setattr__(self, name, value)
            for name in comp.flags:
                flag = checks.flag(f"WindDistribution.{name}", getattr(self, name))
                object.__setattr__(self, name, flag)
            for name, (lo, hi) in comp.numbers.items():
                value = checks.number(f"WindDistribution.{name}", getattr(self, name), lo, hi)
                object.__setattr__(self, name, value)

    def sample(self, rng: np.random.Generator | EpisodeStreams) -> dict:
        """One scenario: ``{'wind': (3,) array, 'gust': None | dict, 'turbulence': None | dict}``
        (one entry per registered component, in order).

        ``gust``: ``{'peak': (3,) array (m/s, horizontal), 'start': m, 'half_length': m}``;
        ``turbulence``: ``{'w20': m/s, 'altitude': m}``.  Deterministic given ``rng`` (a
        generator, from which one episode entropy is drawn, or the :class:`EpisodeStreams`
        of the episode).
        """
        streams = _streams(rng)
        return {
            c.key: c.draw(self, streams.generator(c.stream)) if c.active(self) else None
            for c in WIND_COMPONENTS
        }


# ---- packing -----------------------------------------------------------------------------------


def turbulence_samples(duration: float, dt_turb: float) -> int:
    """Number of turbulence samples covering ``[0, duration]``: ``ceil(duration / dt_turb) + 2``.

    (A relative tolerance of 1e-9 on the ratio keeps e.g. 0.3 / 0.1 from counting one extra.)
    """
    duration = checks.number("duration", duration, 0.0, unit="s")
    dt_turb = checks.number("dt_turb", dt_turb, 0.0, lo_open=True, unit="s")
    ratio = duration / dt_turb
    if ratio > 1e7:
        raise ValueError(
            f"duration / dt_turb must be <= 1e7 samples, got {duration!r} / {dt_turb!r}"
        )
    return int(math.ceil(ratio * (1.0 - 1e-9))) + 2


def wind_width(duration: float, dt_turb: float) -> int:
    """Length of every ``W`` that :func:`build_wind` returns for this duration and interval."""
    return NW_BASE + 3 * turbulence_samples(duration, dt_turb)


def validate_wind_vector(wind) -> np.ndarray:
    """A user-given mean wind (north, east, down): shape (3,), finite, each within +-60 m/s."""
    try:
        return checks.vector("wind", wind, 3, -WIND_LIMIT, WIND_LIMIT, unit="m/s")
    except ValueError:
        raise ValueError(
            "wind must be a (north, east, down) sequence of 3 finite numbers (shape (3,)) in "
            f"[-{WIND_LIMIT:g}, {WIND_LIMIT:g}] m/s, got {wind!r}"
        ) from None


def build_wind(
    scenario: dict,
    rng: np.random.Generator | EpisodeStreams,
    duration: float,
    dt_turb: float,
    airspeed: float,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """The packed ``W`` of a scenario (from :meth:`WindDistribution.sample` or hand-written).

    ``rng`` draws the turbulence samples: a generator, or the episode's :class:`EpisodeStreams`
    (then its ``STREAM_TURBULENCE_NOISE`` child).

    Always ``wind_width(duration, dt_turb)`` long, so that the W of many episodes stack into one
    2-D array.  With turbulence, ``n = turbulence_samples(duration, dt_turb)`` Dryden samples at
    ``t = k dt_turb`` (airspeed ``airspeed`` m/s for the frozen-turbulence time scale) are drawn
    from ``rng``; without, the sample region is zero padding with interval 0 and count 0, which
    :func:`deploy_env.wind.field.wind_at` ignores.  Keys other than 'wind', 'gust' and
    'turbulence' are ignored; 'gust' and 'turbulence' may be missing (None).  ``out``: a float64
    array of that length to write ``W`` into (a batch's row; only once the wind is valid) and
    return, instead of a new one.
    """
    n = turbulence_samples(duration, dt_turb)
    airspeed = checks.number("airspeed", airspeed, 0.0, lo_open=True, unit="m/s")
    mean = validate_wind_vector(scenario["wind"])
    g = scenario.get("gust")
    gust = None if g is None else gust_spec(g["peak"], g["start"], g["half_length"])
    turb = scenario.get("turbulence")
    width = NW_BASE + 3 * n
    if out is not None and (out.shape != (width,) or out.dtype != np.float64):
        raise ValueError(f"out must be a float64 array of shape ({width},), got {out!r}")
    if turb is None:
        base = wind_vector(mean, gust)
        W = np.zeros(width) if out is None else out
        W[:NW_BASE] = base
        W[NW_BASE:] = 0.0
    else:
        if isinstance(rng, EpisodeStreams):
            rng = rng.generator(STREAM_TURBULENCE_NOISE)
        samples = dryden_series(rng, n, dt_turb, airspeed, turb["altitude"], turb["w20"])
        W = wind_vector(mean, gust, (dt_turb, samples))
        if out is not None:
            out[:] = W
            W = out
    assert W.shape[0] == NW_BASE + 3 * n and WIND.TURB == NW_BASE
    return W
