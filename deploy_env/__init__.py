"""deploy-env: Gymnasium environment of the synchronized deployment of folding wings.

Importing the package registers ``deploy_env/WingDeploy-v2`` and its variants
``WingDeployStrong-v2``, ``WingDeployGusty-v2`` and ``WingDeployNote-v2``
(:mod:`deploy_env.envs.variants`; single and vector entry points).  The physics layer (``params``, ``dynamics``, ``constraints``, ``integrator``,
``simulate``) does not depend on Gymnasium.
"""

from gymnasium.envs.registration import register

from deploy_env import _numba_cache  # noqa: F401  (first: numba cache keyed by the source)
from deploy_env.envs.variants import ENV_ID, VARIANTS, variant_kwargs
from deploy_env.physics.params import AircraftParams
from deploy_env.physics.simulate import Result, Schedule, simulate
from deploy_env.wind.distribution import WindDistribution

__all__ = [
    "AircraftParams",
    "Schedule",
    "Result",
    "simulate",
    "WindDistribution",
    "ENV_ID",
    "VARIANTS",
]
__version__ = "0.1.0"

for _variant in VARIANTS.values():
    register(
        id=_variant.id,
        entry_point="deploy_env.envs.wing_deploy:WingDeployEnv",
        vector_entry_point="deploy_env.envs.vector:WingDeployVectorEnv",
        # no registered TimeLimit: every env ends its episodes itself at its own deadline
        # (deadline / control_dt steps) and truncates, as a safety net, 10 steps beyond it
        max_episode_steps=None,
        kwargs=variant_kwargs(_variant),
    )
