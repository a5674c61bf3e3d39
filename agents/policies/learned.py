"""Learned policies for ``deploy_env/WingDeploy-v2``: SB3 / sb3-contrib models and their loading.

(Building and training them: :mod:`agents.training`.)

* :func:`load_policy` loads a run directory (``model.zip`` + ``vecnormalize.pkl``) into a
  :class:`LearnedPolicy`: SB3's ``predict(obs, state, episode_start, deterministic)`` on raw
  observations, the saved observation statistics applied (``VecNormalize.normalize_obs``,
  never updated), RecurrentPPO's LSTM state carried and reset by ``episode_start``.  It is
  what :func:`agents.evaluation.evaluate` runs.

Algorithms: ``ppo`` (default), ``a2c``, ``dqn``, ``qrdqn`` (sb3-contrib) and ``ppo_lstm``
(sb3-contrib's RecurrentPPO; RL Zoo's name, ``recurrentppo`` is accepted as an alias).
"""

from __future__ import annotations

import json
import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from deploy_env.envs.variants import ENV_ID  # noqa: F401  (the default task's id, re-exported)

ALGOS = ("ppo", "a2c", "dqn", "qrdqn", "ppo_lstm")
ALIASES = {"recurrentppo": "ppo_lstm", "recurrent_ppo": "ppo_lstm", "qr-dqn": "qrdqn"}
RECURRENT = ("ppo_lstm",)
OFF_POLICY = ("dqn", "qrdqn")
MODEL_FILE = "model.zip"
VECNORM_FILE = "vecnormalize.pkl"


def canonical_algo(algo: str) -> str:
    """The canonical name of ``algo`` (case-insensitive, aliases resolved) or a ValueError."""
    name = str(algo).lower()
    name = ALIASES.get(name, name)
    if name not in ALGOS:
        raise ValueError(
            f"algo must be one of {list(ALGOS)} (or alias {sorted(ALIASES)}), got {algo!r}"
        )
    return name


def algo_class(algo: str):
    """The SB3 / sb3-contrib class of ``algo``."""
    name = canonical_algo(algo)
    if name == "ppo":
        from stable_baselines3 import PPO as cls
    elif name == "a2c":
        from stable_baselines3 import A2C as cls
    elif name == "dqn":
        from stable_baselines3 import DQN as cls
    elif name == "qrdqn":
        from sb3_contrib import QRDQN as cls
    else:
        from sb3_contrib import RecurrentPPO as cls
    return cls


# ------------------------------------------------------------------------------ loading
class ModelLoadError(ValueError):
    """A model or normalization file that is missing, corrupt or does not fit the env."""


def load_model(path: str | os.PathLike, algo: str, env=None, **kwargs: Any):
    """``cls.load(path)`` with errors that name the file and what is wrong."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"model file {p} not found")
    if not zipfile.is_zipfile(p):
        raise ModelLoadError(
            f"model file {p} is corrupt: not a zip archive (an SB3 model.zip is a zip with "
            "'data', 'policy.pth', ...)"
        )
    try:
        with zipfile.ZipFile(p) as zf:
            names = set(zf.namelist())
            bad = zf.testzip()
            data = json.loads(zf.read("data")) if "data" in names else None
    except (zipfile.BadZipFile, OSError, ValueError, KeyError) as e:
        raise ModelLoadError(f"model file {p} is corrupt: {e}") from None
    if bad is not None:
        raise ModelLoadError(f"model file {p} is corrupt: member {bad!r} fails its CRC check")
    if data is None or "policy.pth" not in names:
        shown = sorted(names)[:5] + (["..."] if len(names) > 5 else [])
        raise ModelLoadError(
            f"model file {p} is corrupt or not an SB3 model archive (members {shown}; "
            "expected 'data' and 'policy.pth')"
        )
    cls = algo_class(algo)
    try:
        model = cls.load(p, env=env, device="cpu", **kwargs)
    except Exception as e:  # SB3 raises many kinds on a mismatched archive
        saved = _policy_class_name(data)
        what = f" (it holds a {saved})" if saved else ""
        raise ModelLoadError(
            f"model file {p} cannot be loaded as {canonical_algo(algo)}{what}: "
            f"{type(e).__name__}: {e}"
        ) from e
    return model


def _policy_class_name(data: dict) -> str | None:
    """The policy class of an SB3 archive's ``data`` (from its serialized method names)."""
    import re

    m = re.search(r"<function (\w+)\.__init__", json.dumps(data.get("policy_class", "")))
    return m.group(1) if m else None


def load_vecnormalize(path: str | os.PathLike):
    """The saved VecNormalize (statistics only, no venv attached, training off)."""
    from stable_baselines3.common.vec_env import VecNormalize

    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"normalization file {p} not found")
    try:
        with open(p, "rb") as f:
            vn = pickle.load(f)
    except Exception as e:
        raise ModelLoadError(
            f"normalization file {p} is corrupt: {type(e).__name__}: {e}"
        ) from None
    if not isinstance(vn, VecNormalize):
        raise ModelLoadError(
            f"normalization file {p} does not hold a VecNormalize (got {type(vn).__name__})"
        )
    vn.training = False
    vn.norm_reward = False
    return vn


class LearnedPolicy:
    """A trained model behind SB3's ``predict``, on raw observations of the environment.

    ``vecnorm`` (a VecNormalize or None): its observation statistics are applied, never
    updated.  ``state``/``episode_start`` are passed to recurrent models (the LSTM state is
    reset where ``episode_start`` is True) and ignored by the others (state None).
    """

    def __init__(self, model, vecnorm=None, algo: str | None = None, path: str | None = None):
        self.model = model
        self.vecnorm = vecnorm
        self.algo = canonical_algo(algo) if algo is not None else _guess_algo(model)
        self.path = path
        self.recurrent = self.algo in RECURRENT
        shape = model.observation_space.shape
        if vecnorm is not None and vecnorm.norm_obs:
            vshape = np.shape(vecnorm.obs_rms.mean)
            if vshape != shape:
                raise ModelLoadError(
                    f"{path or 'model'}: the normalization statistics are for observations of "
                    f"shape {vshape}, the model takes {shape}"
                )

    def __repr__(self) -> str:
        return f"LearnedPolicy({self.algo}, {self.path!r})"

    @property
    def observation_shape(self) -> tuple:
        return tuple(self.model.observation_space.shape)

    def normalize(self, observation) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float32)
        if self.vecnorm is None:
            return obs
        return np.asarray(self.vecnorm.normalize_obs(obs), dtype=np.float32)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float32)
        shape = self.observation_shape
        if obs.shape[-1:] != shape or obs.ndim not in (1, 2):
            raise ValueError(
                f"observation must have shape {shape} or (n, {shape[0]}), got {obs.shape} "
                f"(was the model trained with another observation= setting?)"
            )
        obs = self.normalize(obs)
        if self.recurrent:
            n = 1 if obs.ndim == 1 else obs.shape[0]
            if episode_start is None:
                episode_start = np.zeros(n, dtype=bool) if state is not None else None
            else:
                episode_start = np.asarray(episode_start, dtype=bool).reshape(n)
            return self.model.predict(
                obs, state=state, episode_start=episode_start, deterministic=deterministic
            )
        action, _ = self.model.predict(obs, deterministic=deterministic)
        return action, None


def _guess_algo(model) -> str:
    name = type(model).__name__.lower()
    return {"recurrentppo": "ppo_lstm"}.get(name, name)


def read_run_algo(run_dir: str | os.PathLike) -> str | None:
    """The algorithm named by a run's ``config.json`` (None without one)."""
    cfg = Path(run_dir) / "config.json"
    if cfg.is_file():
        try:
            return json.loads(cfg.read_text())["args"]["algo"]
        except (ValueError, KeyError, TypeError):
            raise ModelLoadError(f"run configuration {cfg} is corrupt or lacks args.algo") from None
    return None


def saved_algo(run: str | os.PathLike) -> str | None:
    """The algorithm of a run directory or model ``.zip`` from its (or its parent's, for
    ``best/``) config.json; None if neither has one."""
    p = Path(run)
    d = p.parent if p.suffix == ".zip" else p
    return read_run_algo(d) or read_run_algo(d.parent)


def load_policy(
    run_dir: str | os.PathLike, algo: str | None = None, env_kwargs: dict | None = None
) -> LearnedPolicy:
    """The policy saved in ``run_dir`` (``model.zip``, ``vecnormalize.pkl`` if present,
    ``config.json`` naming the algorithm; ``algo`` overrides it).  ``run_dir`` may also be
    the path of a model ``.zip``, whose directory holds the rest, or ``"pretrained:NAME"``, a
    policy shipped with the package (:mod:`agents.pretrained`).  With ``env_kwargs`` the
    model's observation space is checked against that environment's."""
    from agents import pretrained

    if pretrained.is_pretrained(run_dir):
        run_dir = pretrained.path(run_dir)
    p = Path(run_dir)
    if p.suffix == ".zip":
        model_path, d = p, p.parent
    else:
        model_path, d = p / MODEL_FILE, p
        if not d.is_dir():
            raise FileNotFoundError(f"run directory {d} not found")
    if not model_path.is_file():
        raise FileNotFoundError(f"model file {model_path} not found")
    name = algo or read_run_algo(d) or read_run_algo(d.parent) or _algo_from_archive(model_path)
    model = load_model(model_path, name)
    vn_path = model_path.with_name(VECNORM_FILE)
    vecnorm = load_vecnormalize(vn_path) if vn_path.is_file() else None
    policy = LearnedPolicy(model, vecnorm, name, str(model_path))
    if env_kwargs is not None:
        from deploy_env.envs.batch import make_config

        dim = make_config(**env_kwargs).obs_dim
        if policy.observation_shape != (dim,):
            raise ModelLoadError(
                f"model file {model_path} takes observations of shape "
                f"{policy.observation_shape}, the environment gives ({dim},)"
            )
    return policy


def _algo_from_archive(path: Path) -> str:
    """The algorithm of an SB3 archive from its policy class, when no config.json says."""
    try:
        with zipfile.ZipFile(path) as zf:
            data = json.loads(zf.read("data"))
    except Exception:
        raise ModelLoadError(
            f"model file {path} is corrupt or not an SB3 model archive (no readable 'data')"
        ) from None
    name = _policy_class_name(data) or ""
    # PPO and A2C share ActorCriticPolicy; PPO.load reads an A2C archive as well
    return {
        "RecurrentActorCriticPolicy": "ppo_lstm",
        "QRDQNPolicy": "qrdqn",
        "DQNPolicy": "dqn",
    }.get(name, "ppo")
