"""The registered task variants: one id each, differing only in their wind distribution.

==========================  =======================================================================
id                          winds of an episode (:class:`~deploy_env.wind.distribution.WindDistribution`)
==========================  =======================================================================
``WingDeploy-v2``           backwind U(-15, 15), sidewind U(-18, 18) m/s (the default distribution)
``WingDeployStrong-v2``     backwind U(-18, 18), sidewind U(-25, 25) m/s
``WingDeployGusty-v2``      the default mean winds plus a 1-cosine gust (peak 0-8 m/s, horizontal,
                            start 0-20 m, half-length 5-30 m) and Dryden turbulence (W20 0-15 m/s
                            at 50 m) during the deployment
==========================  =======================================================================

Why the default is as wide as it is: under the v1 default (backwind +-12, sidewind +-15 m/s)
every wind completed with one constant gamma (113 deg), and the open-loop oracle (the best
gamma per scenario) was only 0.16 % of the return above it (300 test scenarios), so the task
``python train.py`` trains on left a learned policy next to nothing to find.  With sidewinds to
18 m/s (the note's uncoupled limit is 13 m/s, coupling raises it to 17-18 m/s in this model)
and backwinds to 15 m/s, about 5 % of the deployments fail under the best constant gamma, a
choice of gamma per scenario saves some of them and shortens the others: the oracle's margin
is about 5 % of the return (3 of 300 scenarios saved; 0.44 % among those both complete).
``scripts/headroom.py`` measures the margins of every variant (best constant, open-loop oracle,
clairvoyant closed-loop planner).

All variants share the dynamics, observation, reward and episode end of
:class:`~deploy_env.envs.wing_deploy.WingDeployEnv`; ``gym.make(id, wind=...)`` still replaces
the distribution.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from deploy_env.wind.distribution import WindDistribution

VERSION = 2
NAMESPACE = "deploy_env"


@dataclass(frozen=True)
class Variant:
    """A registered task: its name (the id without namespace and version), its winds and
    one line on what it is for."""

    name: str
    wind: WindDistribution
    text: str

    @property
    def id(self) -> str:
        return f"{NAMESPACE}/{self.name}-v{VERSION}"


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
    )
}
ENV_ID = VARIANTS["WingDeploy"].id


def variant_kwargs(variant: Variant) -> dict:
    """The registered keyword arguments of a variant (none for the default winds)."""
    if variant.wind == DEFAULT_WIND:
        return {}
    return {"wind": asdict(variant.wind)}
