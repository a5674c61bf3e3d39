"""Mirror-invariant learned policies: the deployment's left-right symmetry built into the network.

A sidewind from the other side gives the exact mirror image of a deployment (wings B and C
exchanged, the a2 components negated: :func:`deploy_env.envs.observation.mirror_image`, tested
against the mirrored deployment in ``tests/test_env.py``), and the transmission's action acts on
both wings alike, so an optimal policy takes the same action on an observation and on its mirror
image.  A network learns that only approximately, and separately for each side of the wind.
Here it holds by construction:

* :class:`MirrorInvariant`, an SB3 features extractor: ``f(z) = tanh(W z + b) + tanh(W M z + b)``
  (``M`` the mirror map of the observation set, found from the observation's size); everything
  after it (SB3's actor and critic MLPs) sees only ``f``, so the action distribution and the
  value of ``z`` and ``M z`` are equal, bit for bit (addition commutes, ``M M z = z``).
* :class:`MirrorVecNormalize`, VecNormalize with mirror-symmetric statistics (the mean and
  variance averaged with their mirror images), so that the normalization commutes with ``M``
  bit for bit too: ``normalize(M x) = M normalize(x)``.  The running statistics themselves are
  SB3's; only their use is symmetrized.

In a YAML (RL Zoo syntax), as train.py's default ``agents/hyperparams/ppo.yml`` has it:
``policy_kwargs: "dict(net_arch=[64], features_extractor_class=MirrorInvariant)"`` with
``normalize: "{'norm_obs': True, 'norm_reward': False, 'mirror': True}"`` (``mirror`` selects
:class:`MirrorVecNormalize`; a MirrorInvariant policy on normalized observations without it is
refused).  A saved run loads like any other (:func:`agents.policies.learned.load_policy`).
"""

from __future__ import annotations

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.vec_env import VecNormalize
from torch import nn

from deploy_env import checks
from deploy_env.envs.observation import mirror_image, observation_set_of_size

__all__ = ["MirrorInvariant", "MirrorVecNormalize", "mirror_map_of"]


def mirror_map_of(space: spaces.Space) -> tuple[np.ndarray, np.ndarray]:
    """``(index, sign)`` of the mirror image for a flat observation space of one of the
    environment's observation sets (ValueError naming the shape otherwise)."""
    shape = getattr(space, "shape", None)
    if shape is None or len(shape) != 1:
        raise ValueError(f"a mirror-invariant policy needs a flat observation, got shape {shape}")
    return mirror_image(observation_set_of_size(int(shape[0])))


class MirrorInvariant(BaseFeaturesExtractor):
    """``f(z) = tanh(W z + b) + tanh(W M z + b)``: features equal on an observation and on its
    mirror image.  ``features_dim``: the width of the layer (64)."""

    def __init__(self, observation_space: spaces.Box, features_dim: int = 64):
        features_dim = checks.integer("features_dim", features_dim, 1)
        index, sign = mirror_map_of(observation_space)
        super().__init__(observation_space, features_dim)
        self.register_buffer("index", torch.as_tensor(index))
        self.register_buffer("sign", torch.as_tensor(sign))
        self.layer = nn.Sequential(nn.Linear(index.size, features_dim), nn.Tanh())

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        mirrored = observations[:, self.index] * self.sign
        return self.layer(observations) + self.layer(mirrored)


class MirrorVecNormalize(VecNormalize):
    """VecNormalize whose normalization uses mirror-symmetric statistics: the mean averaged
    with its mirror image (``0.5 (mean + sign mean[index])``, exactly 0 for the entries that
    change sign) and the variance with its (``0.5 (var + var[index])``)."""

    def _normalize_obs(self, obs: np.ndarray, obs_rms) -> np.ndarray:
        index, sign = mirror_map_of(self.observation_space)
        sign = sign.astype(np.float64)
        mean = 0.5 * (obs_rms.mean + sign * obs_rms.mean[index])
        var = 0.5 * (obs_rms.var + obs_rms.var[index])
        return np.clip((obs - mean) / np.sqrt(var + self.epsilon), -self.clip_obs, self.clip_obs)
