"""``WingDeploySB3VecEnv``: a stable-baselines3 ``VecEnv`` over the batched deployment.

SB3 does not accept a Gymnasium ``VectorEnv``; this class gives SB3 the same compiled batch as
:class:`~deploy_env.envs.vector.WingDeployVectorEnv`, with SB3's conventions: ``reset()``
returns only observations (seeds via ``seed()``, options via ``set_options()``), finished
sub-environments reset at once and carry ``terminal_observation`` and
``TimeLimit.truncated`` in their info dicts, and ``reset_infos`` holds each sub-env's last
reset info (as DummyVecEnv keeps it); ``get_attr``/``env_method`` reach light per-index
views (``config``, ``scenario``, ``state``, ``np_random``, ``render()``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from deploy_env import checks
from deploy_env.envs.episodes import step_episodes
from deploy_env.envs.vector import BatchRunner, check_batch_actions
from deploy_env.envs.wing_deploy import check_seed


def _info_dicts(t, q, u, engaged, locked, roll) -> list[dict]:
    """One step info per sub-env from the batched infos (keys ``STEP_INFO_KEYS``, in order; a
    literal on this hot path, a third of the cost of ``dict(zip(keys, row))``, checked against
    the declaration by tests/test_sb3_vec_env.py): scalars as Python numbers (as the single
    env's info has them), the 2-vectors as rows of this step's fresh arrays."""
    return [
        {
            "time": a,
            "hinge_angle": b,
            "hinge_rate": c,
            "transmission_engaged": d,
            "locked": e,
            "roll_deg": f,
        }
        for a, b, c, d, e, f in zip(
            t.tolist(), list(q), list(u), engaged.tolist(), list(locked), roll.tolist(), strict=True
        )
    ]


class WingDeploySB3VecEnv(BatchRunner, VecEnv):
    """A ``stable_baselines3`` VecEnv over the batched deployment (SAME_STEP autoreset).

    ``source``: where each episode's scenario comes from (:mod:`deploy_env.envs.sources`;
    default the environment's wind distribution); train.py's training sources
    (:mod:`agents.training.sources`) come in here."""

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        parallel: bool = False,
        source=None,
        **kwargs: Any,
    ):
        self._setup(num_envs, kwargs, max_episode_steps, parallel, source)
        self.render_mode = None
        VecEnv.__init__(self, self.n, self.single_observation_space, self.single_action_space)
        self._actions = None
        self._ready = False

    def _reset_and_record(self, i: int) -> None:
        """Reset sub-env i; its reset info (as the single env's reset returns it) goes to
        ``reset_infos[i]``, as DummyVecEnv keeps it."""
        self._reset_index(i, self._seeds[i], self._options[i] or None)
        self.reset_infos[i] = self.batch.reset_info(i)

    def reset(self):
        for i in range(self.n):
            self._reset_and_record(i)
        self._reset_seeds()
        self._reset_options()
        self._ready = True
        return self.batch.observe()

    def seed(self, seed=None):
        """Seeds for the next ``reset()``: sub-env i gets ``seed + i`` (an integer >= 0)."""
        return super().seed(check_seed(seed))

    def step_async(self, actions):
        if not self._ready:
            raise RuntimeError("step_async() called before reset(); call reset() first")
        a = np.asarray(actions)
        if a.shape == (self.n, 1):  # SB3 may hand Discrete actions as a column
            a = a.reshape(-1)
        self._actions = check_batch_actions(a, self.n)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        b = self.batch
        active = np.ones(self.n, dtype=bool)
        episode = step_episodes(b, self._actions, active, self.max_episode_steps)
        self._actions = None
        obs, reward, truncated, done = episode.obs, episode.reward, episode.truncated, episode.done
        infos = _info_dicts(*self._step_infos(masks=False).values())
        for i, end in episode.final.items():
            infos[i].update(end)
            infos[i]["terminal_observation"] = obs[i].copy()
            infos[i]["TimeLimit.truncated"] = bool(truncated[i])
            self._reset_and_record(i)
            self._seeds[i] = None
        if np.any(done):
            obs = b.observe()
        return obs, reward.astype(np.float32), done, infos

    def close(self):
        pass

    # --- the VecEnv attribute/method interface, over light per-index views
    def _views(self, indices):
        return [_SubEnvView(self, i) for i in self._get_indices(indices)]

    def _get_indices(self, indices):
        """``indices``: None (all), an index or a list of indices, each an integer in [0, n-1]."""
        if indices is None:
            return range(self.n)
        one = not isinstance(indices, list | tuple | range | np.ndarray)
        items = [indices] if one else list(indices)
        name = "indices" if one else "indices[{}]"
        return [
            checks.integer(name.format(k), i, 0, self.n - 1, unit=f"(of {self.n} sub-environments)")
            for k, i in enumerate(items)
        ]

    def get_attr(self, attr_name, indices=None):
        views = self._views(indices)
        if not isinstance(attr_name, str) or not hasattr(_SubEnvView, attr_name):
            raise AttributeError(
                f"sub-environments have no attribute {attr_name!r}; they have {_SubEnvView.NAMES}"
            )
        return [getattr(v, attr_name) for v in views]

    def set_attr(self, attr_name, value, indices=None):
        raise AttributeError(
            f"sub-environment attribute {attr_name!r} cannot be set on a batched env"
        )

    def env_method(self, method_name, *args, indices=None, **kwargs):
        views = self._views(indices)
        if not isinstance(method_name, str) or not callable(
            getattr(_SubEnvView, method_name, None)
        ):
            raise AttributeError(
                f"sub-environments have no method {method_name!r}; they have "
                "['render', 'get_wrapper_attr']"
            )
        return [getattr(v, method_name)(*args, **kwargs) for v in views]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]

    def get_images(self):
        if not self._ready:
            raise RuntimeError("get_images() called before reset(); call reset() first")
        from deploy_env.render.frame import render_frame

        return [render_frame(self.config.params, self.batch.X[i]) for i in range(self.n)]


class _SubEnvView:
    """What ``get_attr``/``env_method`` see of sub-environment i."""

    def __init__(self, venv, i):
        self._venv = venv
        self._i = i

    render_mode = None
    NAMES = (
        "render_mode",
        "config",
        "scenario",
        "state",
        "np_random",
        "observation_space",
        "action_space",
    )

    @property
    def config(self):
        return self._venv.config

    @property
    def scenario(self):
        return self._venv.batch.scenarios[self._i]

    @property
    def state(self):
        return self._venv.batch.X[self._i].copy()

    @property
    def np_random(self):
        return self._venv.rngs[self._i]

    @property
    def observation_space(self):
        return self._venv.single_observation_space

    @property
    def action_space(self):
        return self._venv.single_action_space

    def render(self):
        if not self._venv._ready:
            raise RuntimeError("render() called before reset(); call reset() first")
        from deploy_env.render.frame import render_frame

        return render_frame(self._venv.config.params, self._venv.batch.X[self._i])

    def get_wrapper_attr(self, name):
        return getattr(self, name)
