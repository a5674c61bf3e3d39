"""The one-decision environment of the release-option policy: a contextual bandit.

``ReleaseDecisionEnv``: ``reset`` draws a scenario from a pool (seeded by ``reset(seed=)``),
runs the deployment ``k`` control steps with the transmission engaged and returns the
observations of ``feature_steps`` (concatenated, optionally standardised); the single ``step``
takes the index of a release angle in ``grid_deg`` and runs the deployment to the end under
the option's latch rule (:class:`agents.policies.release_option.ReleaseOption`); its reward is
the episode's return (all of its per-step rewards, the first ``k`` included), and it terminates.

``table`` (``(n, len(grid_deg))`` returns, with ``features``): a memo of the same outcomes from a
cached sweep (:mod:`agents.training.release_option.data`), used by fast training; the tests
check that it agrees with the simulation.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from agents.evaluation import scenario_options
from agents.policies.release_option import GAMMA0_DEG, OBS_Q9, OBS_Q10, check_feature_steps
from deploy_env.envs.batch import DeploymentBatch, make_config, validate_options
from deploy_env.envs.config import safety_steps
from deploy_env.envs.episodes import step_episodes
from deploy_env.seed_sequence import seed_generator

ONE = np.ones(1, dtype=bool)  # the one deployment of the batch, always stepped


class ReleaseDecisionEnv(gym.Env):
    """One step per episode: observe the first ``k`` engaged steps, choose gamma, deploy."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenarios,
        grid_deg,
        k: int = 2,
        feature_steps=None,
        env_kwargs: dict | None = None,
        *,
        table=None,
        features=None,
        standardize=None,
        probabilities=None,
    ):
        self.scenarios = list(scenarios)
        if not self.scenarios:
            raise ValueError("scenarios must not be empty")
        self.grid_deg = np.asarray(grid_deg, dtype=np.float64)
        self.k = int(k)
        self.feature_steps = check_feature_steps((k,) if feature_steps is None else feature_steps)
        if self.feature_steps[-1] > self.k:
            raise ValueError(f"feature_steps must be <= k = {k}")
        self.config = make_config(**(env_kwargs or {}))
        d = self.config.obs_dim
        self.table = None if table is None else np.asarray(table, dtype=np.float64)
        self.features = None if features is None else np.asarray(features, dtype=np.float64)
        n = len(self.scenarios)
        if self.table is not None and (
            self.features is None or self.table.shape != (n, self.grid_deg.size)
        ):
            raise ValueError(f"table must have shape ({n}, {self.grid_deg.size}) with features")
        self.standardize = (
            None if standardize is None else tuple(np.asarray(a) for a in standardize)
        )
        self.p = None if probabilities is None else np.asarray(probabilities, np.float64)
        dim = len(self.feature_steps) * d
        self.observation_space = spaces.Box(-np.inf, np.inf, (dim,), dtype=np.float32)
        self.action_space = spaces.Discrete(self.grid_deg.size)
        self._batch = DeploymentBatch(self.config, 1)
        self._item = None
        self._return = 0.0

    def _obs(self, feats):
        x = np.asarray(feats, dtype=np.float64)
        if self.standardize is not None:
            x = (x - self.standardize[0]) / self.standardize[1]
        return x.astype(np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        n = len(self.scenarios)
        self._item = (
            int(self.np_random.choice(n, p=self.p))
            if self.p is not None
            else int(self.np_random.integers(n))
        )
        info = {"item": self._item}
        if self.table is not None:
            self._decision_obs = self._obs(self.features[self._item])
            return self._decision_obs, info
        s = self.scenarios[self._item]
        b = self._batch
        b.reset_one(0, seed_generator(int(s["seed"])),
                    validate_options(scenario_options(s), self.config))  # fmt: skip
        feats = {0: b.observe()[0].copy()}
        self._return = 0.0
        engaged = np.ones(1, dtype=np.int64)
        for j in range(1, self.k + 1):
            step = step_episodes(b, engaged, ONE, safety_steps(self.config))
            self._return += float(step.reward[0])
            if step.final:
                raise RuntimeError(f"scenario {self._item} ended within {self.k} engaged steps")
            feats[j] = step.obs[0].copy()
        self._last = feats[self.k]
        self._decision_obs = self._obs(np.concatenate([feats[s] for s in self.feature_steps]))
        return self._decision_obs, info

    def step(self, action):
        if self._item is None:
            raise RuntimeError("step() before reset()")
        a = int(action)
        if not 0 <= a < self.grid_deg.size:
            raise ValueError(f"action must be in {{0, ..., {self.grid_deg.size - 1}}}, got {a}")
        item, self._item = self._item, None
        gamma = float(self.grid_deg[a])
        info = {"item": item, "gamma": gamma}
        if self.table is not None:
            return self._decision_obs, float(self.table[item, a]), True, False, info
        b = self._batch
        obs = self._last
        released = False
        total = self._return
        max_steps = safety_steps(self.config)
        while True:
            mean_deg = 0.5 * float(obs[OBS_Q9] + obs[OBS_Q10]) * GAMMA0_DEG
            released = released or mean_deg >= gamma or gamma <= 0.0
            act = np.array([0 if released else 1], dtype=np.int64)
            step = step_episodes(b, act, ONE, max_steps)
            total += float(step.reward[0])
            obs = step.obs[0]
            if step.final:
                info["success"] = step.final[0]["success"]
                break
        return self._decision_obs, total, True, False, info
