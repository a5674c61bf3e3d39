"""The registered task variants: one id each, differing in their wind distribution or in a few
aircraft parameters.

==========================  =======================================================================
id                          what differs from ``WingDeploy-v2``
==========================  =======================================================================
``WingDeploy-v2``           nothing: backwind U(-15, 15), sidewind U(-18, 18) m/s (the default
                            :class:`~deploy_env.wind.distribution.WindDistribution`), the default
                            :class:`~deploy_env.physics.params.AircraftParams`
``WingDeployStrong-v2``     winds: backwind U(-18, 18), sidewind U(-25, 25) m/s
``WingDeployGusty-v2``      winds: the default mean winds plus a 1-cosine gust (peak 0-8 m/s,
                            horizontal, start 0-20 m, half-length 5-30 m) and Dryden turbulence
                            (W20 0-15 m/s at 50 m) during the deployment
``WingDeployNote-v2``       the note's free-stream strip model: ``crossflow_wake_velocity_ratio =
                            1`` (no leeward wake: the wing strips see the free stream outside the
                            fuselage's potential flow); the default winds
==========================  =======================================================================

How a variant's parameter changes (``Variant.params``) reach the aircraft: its id is registered
with the environment argument ``variant=<name>`` (:func:`variant_kwargs`), and
:func:`deploy_env.envs.config.make_config` applies them in one place, as the defaults of the
aircraft's fields:

* ``configuration`` and ``stiffness`` (the shorthands) apply on top of the variant's aircraft
  (``gym.make("deploy_env/WingDeployNote-v2", stiffness=500)``: the wake off, k = 500);
* ``params`` as a dict of :class:`~deploy_env.physics.params.AircraftParams` fields changes those
  fields and keeps the variant's others (``params={"spring_preload": 1.2}``: the wake still off);
* ``params`` as an ``AircraftParams`` is the whole aircraft: it replaces the variant's changes
  (give them in it, ``AircraftParams(crossflow_wake_velocity_ratio=1.0, ...)``, to keep them).

The argument works on any id (``gym.make("deploy_env/WingDeploy-v2", variant="WingDeployNote")``
is the note's task) and sets the variant's winds too, unless ``wind`` is given.

The note's variant: the leeward cross-flow wake is what removes the interior maximum of the
note's Fig. 4 from the full model (docs/findings.md); with it off, the slip clutch alone gives it
(v* at 60-70 deg above full synchronization's), the best constant gamma is a partial
synchronization and the best gamma depends on the wind: the task the note describes, with the
most room for a policy that chooses gamma per scenario.

Why the default is as wide as it is: under the v1 default (backwind +-12, sidewind +-15 m/s)
every wind completed with one constant gamma (113 deg), and the open-loop oracle (the best
gamma per scenario) was only 0.16 % of the return above it (300 test scenarios), so the task
``python train.py`` trains on left a learned policy next to nothing to find.  With sidewinds to
18 m/s (the note's uncoupled limit is 13 m/s, coupling raises it to 17-18 m/s in this model)
and backwinds to 15 m/s, about 5 % of the deployments fail under the best constant gamma, a
choice of gamma per scenario saves some of them and shortens the others: the oracle's margin
is about 5 % of the return (3 of 300 scenarios saved; 0.44 % among those both complete).
``python -m agents.benchmark.headroom`` measures the margins of every variant (best constant,
open-loop oracle, clairvoyant closed-loop planner).

All variants share the observation, reward and episode end of
:class:`~deploy_env.envs.wing_deploy.WingDeployEnv`, and all but the note's the dynamics;
``gym.make(id, wind=...)`` still replaces the distribution.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from deploy_env.physics.params import AircraftParams
from deploy_env.wind.distribution import WindDistribution

VERSION = 2
NAMESPACE = "deploy_env"


@dataclass(frozen=True)
class Variant:
    """A registered task: its name (the id without namespace and version), its winds, one
    line on what it is for, and its parameter changes: ``params``, a dict of
    :class:`~deploy_env.physics.params.AircraftParams` fields and their values, the defaults of
    the variant's aircraft (empty: the default aircraft; see the module docstring for how a
    user's ``params`` combine with them)."""

    name: str
    wind: WindDistribution
    text: str
    params: dict = field(default_factory=dict)

    def __post_init__(self):
        self.aircraft()  # the changes name fields and are in range (ValueError / TypeError)

    @property
    def id(self) -> str:
        return f"{NAMESPACE}/{self.name}-v{VERSION}"

    def aircraft(self, **changes) -> AircraftParams:
        """The variant's aircraft: ``AircraftParams()`` with ``params``, then ``changes``."""
        return AircraftParams().replace(**{**self.params, **changes})


DEFAULT_WIND = WindDistribution()
STRONG_WIND = WindDistribution(backwind=(-18.0, 18.0), sidewind=(-25.0, 25.0))
GUSTY_WIND = WindDistribution(gust=True, turbulence=True)

VARIANTS: dict[str, Variant] = {
    v.name: v
    for v in (
        Variant(
            "WingDeploy",
            DEFAULT_WIND,
            "backwind +-15, sidewind +-18 m/s (the default WindDistribution); no gust, no "
            "turbulence",
        ),
        Variant(
            "WingDeployStrong",
            STRONG_WIND,
            "backwind +-18, sidewind +-25 m/s; no gust, no turbulence: beyond the winds in which "
            "every deployment can complete",
        ),
        Variant(
            "WingDeployGusty",
            GUSTY_WIND,
            "the default mean winds plus 1-cosine gusts (peak 0-8 m/s, horizontal) and Dryden "
            "turbulence (W20 0-15 m/s, 50 m) during the deployment",
        ),
        Variant(
            "WingDeployNote",
            DEFAULT_WIND,
            "the note's free-stream strip model (no leeward cross-flow wake: "
            "crossflow_wake_velocity_ratio = 1); the default winds",
            params={"crossflow_wake_velocity_ratio": 1.0},
        ),
    )
}
ENV_ID = VARIANTS["WingDeploy"].id


def variant_kwargs(variant: Variant) -> dict:
    """The registered keyword arguments of a variant: ``wind`` (its fields) unless the default
    winds, ``variant`` (its name) if it changes parameters; none for the default."""
    kw = {}
    if variant.wind != DEFAULT_WIND:
        kw["wind"] = asdict(variant.wind)
    if variant.params:
        kw["variant"] = variant.name
    return kw


def find_variant(name) -> Variant:
    """The variant of the environment argument ``variant``: a name of ``VARIANTS``
    (``"WingDeployNote"``) or its id (``"deploy_env/WingDeployNote-v2"``); None is the default."""
    if name is None:
        return VARIANTS["WingDeploy"]
    if isinstance(name, str):
        if name in VARIANTS:
            return VARIANTS[name]
        for v in VARIANTS.values():
            if name == v.id:
                return v
    raise ValueError(
        f"variant must be None or one of {list(VARIANTS)} (or their ids), got {name!r}"
    )
