"""Native vectorized twins of :class:`~deploy_env.envs.wing_deploy.WingDeployEnv`.

* :class:`WingDeployVectorEnv`: a ``gymnasium.vector.VectorEnv`` (the ``vector_entry_point``
  of ``deploy_env/WingDeploy-v2``), autoreset modes NEXT_STEP (default) and SAME_STEP.
* :class:`~deploy_env.envs.sb3.WingDeploySB3VecEnv` (its own module, so that importing
  the environment does not import torch): a ``stable_baselines3`` ``VecEnv`` over the same
  batch.

Both step all sub-environments with one compiled call (no Python loop over environments per
step; a loop runs only over the few that end in a step, to build their final info).  Sub-env i
reset with ``seed=s`` draws from ``np.random.default_rng(s + i)``, exactly like N single
environments seeded s, s+1, ..., so the data are identical bit for bit.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numba import njit

from deploy_env import checks
from deploy_env.envs.batch import STEP_INFO_KEYS, DeploymentBatch
from deploy_env.envs.config import (
    known_arguments,
    make_config,
    public_scenario,
    safety_steps,
    validate_options,
)
from deploy_env.envs.episodes import step_episodes
from deploy_env.envs.infos import add_infos
from deploy_env.envs.observation import OBS_BOUND
from deploy_env.envs.wing_deploy import check_render_mode, check_seed
from deploy_env.physics.constraints import LOCK, MODE_ENGAGED
from deploy_env.physics.kinematics import euler_321
from deploy_env.physics.state import NU, SPEED, STATE


def check_batch_actions(actions, n: int) -> np.ndarray:
    """Actions of a batch: integer array of shape (n,) with values in {0, 1}."""
    a = np.asarray(actions)
    if a.shape != (n,):
        raise ValueError(
            f"actions must have shape ({n},) for {n} environments, got shape {a.shape}"
        )
    # the common case first, in one reduction: int64 in {0, 1} (a negative one reads as a
    # huge uint64); anything else takes the checks below, which name what is wrong
    if a.dtype == np.int64 and a.view(np.uint64).max() <= 1:
        return a.copy()
    if not (np.issubdtype(a.dtype, np.integer) or a.dtype == np.bool_) or a.dtype == np.bool_:
        raise ValueError(f"actions must be integers in {{0, 1}}, got dtype {a.dtype}")
    if np.any((a < 0) | (a > 1)):
        bad = a[(a < 0) | (a > 1)]
        raise ValueError(f"actions must be in {{0, 1}}, got {bad.tolist()}")
    return a.astype(np.int64)


@njit(cache=True)
def _roll_rad(X, out):
    for e in range(X.shape[0]):
        out[e] = euler_321(X[e])[0]
    return out


def roll_deg(X: np.ndarray) -> np.ndarray:
    """3-2-1 roll angle (deg) of each state, computed as the single env's info (euler_321)."""
    return np.degrees(_roll_rad(X, np.empty(X.shape[0])))


class BatchRunner:
    """Seeding, resets and info building shared by the two vector environments
    (:class:`WingDeployVectorEnv` and :class:`~deploy_env.envs.sb3.WingDeploySB3VecEnv`): a
    mixin, not an environment."""

    def _setup(self, num_envs, kwargs, max_episode_steps, parallel=False, source=None):
        num_envs = checks.integer("num_envs", num_envs, 1, 100_000)
        self.config = make_config(**known_arguments(kwargs))
        self.batch = DeploymentBatch(self.config, num_envs, parallel=parallel, source=source)
        self.n = num_envs
        self.max_episode_steps = safety_steps(self.config, max_episode_steps)
        self.rngs: list[np.random.Generator | None] = [None] * num_envs
        self.single_observation_space = spaces.Box(
            -OBS_BOUND, OBS_BOUND, (self.config.obs_dim,), dtype=np.float32
        )
        self.single_action_space = spaces.Discrete(2)

    def _seed_list(self, seed) -> list:
        """``seed``: None, an integer s >= 0 (sub-env i gets s + i) or a list of n of those."""
        if seed is None:
            return [None] * self.n
        if isinstance(seed, list | tuple | np.ndarray):
            seeds = list(seed)
            if len(seeds) != self.n:
                raise ValueError(
                    f"seed must be None, an integer >= 0 or a list of {self.n} of those (one per "
                    f"sub-environment), got a list of {len(seeds)}"
                )
            return [check_seed(s, f"seed[{i}]") for i, s in enumerate(seeds)]
        s = check_seed(seed, f"seed (a list of {self.n} or)")
        return [s + i for i in range(self.n)]

    def _reset_index(self, i: int, seed=None, options=None) -> None:
        if seed is not None or self.rngs[i] is None:
            self.rngs[i], _ = seeding.np_random(seed)
        self.batch.reset_one(i, self.rngs[i], validate_options(options, self.config))

    def _add_infos(self, infos: dict, env_infos: dict) -> dict:
        """``infos`` with each sub-env's info of ``env_infos`` (index -> info dict, in order)
        added as Gymnasium's ``_add_info`` adds them one at a time, in one pass
        (:func:`~deploy_env.envs.infos.add_infos`)."""
        return add_infos(infos, list(env_infos.values()), list(env_infos), self.n, self._add_info)

    def _add_scenarios(self, infos: dict, indices) -> dict:
        """The scenario of each freshly reset sub-env, as the single env's reset info has it."""
        scenarios = self.batch.scenarios
        return self._add_infos(
            infos, {int(i): {"scenario": public_scenario(scenarios[i])} for i in indices}
        )

    def _step_infos(self, masks: bool = True) -> dict:
        """The per-step info of every sub-env, batched; with Gymnasium's ``_key`` masks
        (all set: every sub-env reports these keys every step) unless ``masks`` is False."""
        b = self.batch
        values = (
            b.T.copy(),
            b.X[:, STATE.Q9 : STATE.Q9 + 2].copy(),
            b.X[:, STATE.U + SPEED.U9 : STATE.U + NU].copy(),
            b.MODE[:, MODE_ENGAGED] != 0,
            b.MODE[:, :2] == LOCK,
            roll_deg(b.X),
        )
        infos = dict(zip(STEP_INFO_KEYS, values, strict=True))
        if masks:  # one allocation for all of them, a row each
            rows = np.ones((len(STEP_INFO_KEYS), self.n), dtype=bool)
            for key, mask in zip(STEP_INFO_KEYS, rows, strict=True):
                infos["_" + key] = mask
        return infos


class WingDeployVectorEnv(BatchRunner, VectorEnv):
    """N deployments stepped together; see :class:`~deploy_env.envs.wing_deploy.WingDeployEnv` for the task.

    Extra arguments: ``num_envs``, ``autoreset_mode`` (``AutoresetMode.NEXT_STEP`` default, or
    ``SAME_STEP``: the final observation and info are in ``info["final_obs"]`` /
    ``info["final_info"]``), ``max_episode_steps`` (truncation safety net), ``parallel``
    (numba ``prange`` over sub-environments, the same data bit for bit; off by default: faster
    on idle cores, much slower on busy ones, see :func:`~deploy_env.envs.batch.use_parallel_kernel`),
    ``source`` (where each episode's scenario comes from, :mod:`deploy_env.envs.sources`;
    default the environment's wind distribution).
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 30,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        render_mode: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        parallel: bool = False,
        source=None,
        **kwargs: Any,
    ):
        self._setup(num_envs, kwargs, max_episode_steps, parallel, source)
        self.num_envs = self.n
        modes = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            mode = None
        if mode not in modes:
            raise ValueError(
                f"autoreset_mode must be one of {[m.value for m in modes]} (AutoresetMode), "
                f"got {autoreset_mode!r}"
            )
        self.autoreset_mode = mode
        self.metadata = dict(self.metadata, autoreset_mode=mode)
        self.render_mode = check_render_mode(render_mode, self.metadata["render_modes"])
        self.observation_space = batch_space(self.single_observation_space, self.n)
        self.action_space = batch_space(self.single_action_space, self.n)
        self._autoreset = np.zeros(self.n, dtype=bool)
        self._ready = False

    def reset(self, *, seed=None, options: dict | None = None):
        seeds = self._seed_list(seed)
        for i in range(self.n):
            self._reset_index(i, seeds[i], options)
        self._autoreset[:] = False
        self._ready = True
        return self.batch.observe(), self._add_scenarios(self._step_infos(), range(self.n))

    def step(self, actions):
        if not self._ready:
            raise RuntimeError("step() called before reset(); call reset() first")
        a = check_batch_actions(actions, self.n)
        b = self.batch
        active = ~self._autoreset
        reset_now = np.flatnonzero(self._autoreset)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            for i in reset_now:
                self._reset_index(i)
        step = step_episodes(b, a, active, self.max_episode_steps)
        obs, reward, terminated, truncated = step.obs, step.reward, step.terminated, step.truncated
        done, ended, end_infos = step.done, step.ended, step.final
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            infos = self._add_infos(self._step_infos(), end_infos)
            self._autoreset = done
            return obs, reward, terminated, truncated, self._add_scenarios(infos, reset_now)
        # SAME_STEP: the finished ones hand back their final obs and info (batched from each
        # one's single-env info, as SyncVectorEnv does), then reset now
        infos = {}
        if len(ended):
            final = self._add_infos({}, {i: b.step_info(i) | end for i, end in end_infos.items()})
            infos = {
                "final_obs": np.where(done[:, None], obs, 0.0).astype(np.float32),
                "_final_obs": done.copy(),
                "final_info": final,
                "_final_info": done.copy(),
            }
            for i in ended:
                self._reset_index(i)
            obs = b.observe()
        infos.update(self._step_infos())
        infos = self._add_scenarios(infos, ended)
        return obs, reward, terminated, truncated, infos

    def render(self):
        if self.render_mode is None:
            return None
        if not self._ready:
            raise RuntimeError("render() called before reset(); call reset() first")
        from deploy_env.render.frame import render_frame

        return tuple(render_frame(self.config.params, self.batch.X[i]) for i in range(self.n))
