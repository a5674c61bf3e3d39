"""Hyperparameters in RL Zoo's format, and the models built from them.

* :func:`load_hyperparams` reads ``agents/hyperparams/<algo>.yml`` (a map from the env id to
  ``n_envs``, ``n_timesteps``, ``policy``, ``normalize`` and the algorithm's keyword arguments;
  ``policy_kwargs`` may be RL Zoo's ``"dict(...)"`` string, ``learning_rate`` / ``clip_range``
  may be ``"lin_<value>"`` for a linear decay to 0).
* :func:`make_model` builds the algorithm on a (normalized) VecEnv from those.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml

from agents.policies.learned import ENV_ID, algo_class, canonical_algo

HYPERPARAMS_DIR = Path(__file__).resolve().parents[1] / "hyperparams"
# RL Zoo keys that are not arguments of the algorithm
ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "normalize_kwargs", "env_kwargs")


def load_hyperparams(algo: str, path: str | os.PathLike | None = None) -> dict:
    """The hyperparameters of ``algo`` for ``ENV_ID`` from RL Zoo-style YAML (a copy)."""
    name = canonical_algo(algo)
    p = Path(path) if path is not None else HYPERPARAMS_DIR / f"{name}.yml"
    if p.is_dir():
        raise ValueError(f"hyperparameter file {p}: is a directory; give a YAML file")
    if not p.is_file():
        raise FileNotFoundError(f"hyperparameter file {p} not found")
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as e:
        raise ValueError(f"hyperparameter file {p} is not valid YAML: {e}") from None
    if not isinstance(data, dict) or ENV_ID not in data or not isinstance(data[ENV_ID], dict):
        raise ValueError(f"hyperparameter file {p} has no mapping for the env id {ENV_ID!r}")
    hp = dict(data[ENV_ID])
    for key in ("n_envs", "n_timesteps", "policy"):
        if key not in hp:
            raise ValueError(f"hyperparameter file {p}: {ENV_ID} lacks {key!r}")
    from deploy_env import checks

    hp["n_envs"] = checks.integer(f"hyperparameter file {p}: n_envs", hp["n_envs"], 1)
    steps = checks.number(f"hyperparameter file {p}: n_timesteps", hp["n_timesteps"], 1.0)
    if steps != int(steps):
        raise ValueError(
            f"hyperparameter file {p}: n_timesteps must be a whole number of steps, "
            f"got {hp['n_timesteps']!r}"
        )
    hp["n_timesteps"] = int(steps)
    return hp


def normalize_kwargs(hyperparams: dict) -> dict | None:
    """VecNormalize arguments from RL Zoo's ``normalize`` entry (bool, dict or its string);
    None if normalization is off.  ``norm_reward`` defaults to False here.  One key of our
    own, ``mirror``, is left out here (:func:`mirror_normalization`)."""
    on, kwargs = _normalize_settings(hyperparams)
    if not on:
        return None
    kwargs.pop("mirror", None)  # ours, not VecNormalize's: mirror_normalization
    return kwargs


def _normalize_settings(hyperparams: dict) -> tuple[bool, dict]:
    """Whether RL Zoo's ``normalize`` entry (default True; its string form parsed) turns
    normalization on, and its settings: the defaults, the entry's dict, then
    ``normalize_kwargs`` over both."""
    value = hyperparams.get("normalize", True)
    if isinstance(value, str):
        import ast

        value = ast.literal_eval(value)
    settings = {"norm_obs": True, "norm_reward": False}
    if isinstance(value, dict):
        settings.update(value)
    settings.update(hyperparams.get("normalize_kwargs") or {})
    return value is not False and value is not None, settings


def mirror_normalization(hyperparams: dict) -> bool:
    """The ``mirror`` key (default False) of ``normalize`` or of ``normalize_kwargs`` (which
    overrides it, as for VecNormalize's own keys): True selects
    :class:`agents.policies.mirror.MirrorVecNormalize` (mirror-symmetric statistics)."""
    _, settings = _normalize_settings(hyperparams)
    if "mirror" not in settings:
        return False
    from deploy_env import checks

    return checks.flag("normalize 'mirror'", settings["mirror"])


def _schedule(value):
    """RL Zoo's ``lin_<x>``: linear decay from x to 0 over training; numbers pass through."""
    if isinstance(value, str):
        if value.startswith("lin_"):
            start = float(value[4:])

            def linear(progress_remaining: float) -> float:
                return progress_remaining * start

            return linear
        return float(value)
    return value


def resolve_policy_kwargs(value):
    if isinstance(value, str):
        import torch.nn as nn

        from agents.policies.mirror import MirrorInvariant

        names = {"dict": dict, "nn": nn, "MirrorInvariant": MirrorInvariant}
        return eval(value, {"__builtins__": {}}, names)  # RL Zoo syntax
    return dict(value or {})


def algo_kwargs(hyperparams: dict) -> dict:
    """The keyword arguments of the algorithm (RL Zoo keys removed, strings resolved)."""
    kw = {k: v for k, v in hyperparams.items() if k not in ZOO_KEYS}
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        if key in kw:
            kw[key] = _schedule(kw[key])
    if "policy_kwargs" in kw:
        kw["policy_kwargs"] = resolve_policy_kwargs(kw["policy_kwargs"])
    return kw


def make_model(algo: str, venv, hyperparams: dict, seed: int | None = None, **overrides: Any):
    """The algorithm ``algo`` on ``venv`` with ``hyperparams`` (RL Zoo format), on the CPU."""
    cls = algo_class(algo)
    kw = algo_kwargs(hyperparams) | overrides
    kw.setdefault("verbose", 0)
    kw.setdefault("device", "cpu")
    return cls(hyperparams["policy"], venv, seed=seed, **kw)


# ------------------------------------------------------------------------------ validation
_POS_INT = ("n_envs", "n_timesteps", "n_steps", "batch_size", "n_epochs", "buffer_size")
_POS_INT += ("train_freq", "target_update_interval", "gradient_steps", "n_quantiles")
_NONNEG_INT = ("learning_starts",)
_UNIT = {  # name: (lo, hi, lo_open)
    "gamma": (0.0, 1.0, True),
    "gae_lambda": (0.0, 1.0, False),
    "exploration_fraction": (0.0, 1.0, False),
    "exploration_initial_eps": (0.0, 1.0, False),
    "exploration_final_eps": (0.0, 1.0, False),
    "tau": (0.0, 1.0, True),
}
_POSITIVE = ("learning_rate", "clip_range", "clip_range_vf", "max_grad_norm")
_NONNEG = ("ent_coef", "vf_coef", "target_kl")


def _schedule_value(name: str, value) -> None:
    from deploy_env import checks

    if isinstance(value, str) and value.startswith("lin_"):
        try:
            v = float(value[4:])
        except ValueError:
            raise ValueError(
                f"{name} must be a number > 0 or 'lin_<number > 0>', got {value!r}"
            ) from None
        checks.number(f"{name} (lin_<x>)", v, 0.0, lo_open=True)
        return
    checks.number(name, value, 0.0, lo_open=True)


def check_hyperparams(algo: str, hp: dict, source: str = "hyperparameters") -> dict:
    """ValueError naming ``source`` and the key unless every entry is a known argument of the
    algorithm (or an RL Zoo key) with a value of the right kind and range; returns ``hp``."""
    import inspect

    from deploy_env import checks

    cls = algo_class(algo)
    params = inspect.signature(cls.__init__).parameters
    known = set(params) - {
        "self",
        "env",
        "policy",
        "seed",
        "device",
        "verbose",
        "_init_setup_model",
    }
    known |= set(ZOO_KEYS)
    unknown = sorted(set(hp) - known)
    if unknown:
        raise ValueError(
            f"{source}: unknown key(s) {unknown} for {canonical_algo(algo)}; known: {sorted(known)}"
        )
    for key, value in hp.items():
        where = f"{source} {key}"
        if key in _POS_INT:
            if key == "train_freq" and isinstance(value, list | tuple):
                continue  # SB3's (n, "step"|"episode")
            if key == "gradient_steps" and value == -1:
                continue
            checks.integer(where, value, 1)
        elif key in _NONNEG_INT:
            checks.integer(where, value, 0)
        elif key in _UNIT:
            lo, hi, lo_open = _UNIT[key]
            checks.number(where, value, lo, hi, lo_open=lo_open)
        elif key in _POSITIVE:
            if value is None and key in ("clip_range_vf", "max_grad_norm"):
                continue
            _schedule_value(where, value)
        elif key in _NONNEG:
            if value is None:
                continue
            checks.number(where, value, 0.0)
        elif key == "policy" and not isinstance(value, str):
            raise ValueError(f"{where} must be a policy name (e.g. MlpPolicy), got {value!r}")
        elif key in params:
            default = params[key].default
            if isinstance(default, int | float) and not isinstance(default, bool):
                checks.number(where, value)
            elif isinstance(default, bool) and not isinstance(value, bool):
                checks.flag(where, value)
    for key, build in (("normalize", normalize_kwargs), ("policy_kwargs", algo_kwargs)):
        if key not in hp:
            continue
        try:
            built = build(hp)
        except Exception as e:  # a malformed string: SyntaxError, NameError, ValueError, ...
            raise ValueError(
                f"{source} {key}: malformed value {hp[key]!r}: {type(e).__name__}: {e}"
            ) from None
        if key == "policy_kwargs" and not isinstance(built.get("policy_kwargs"), dict):
            raise ValueError(f"{source} policy_kwargs must be a dict, got {hp[key]!r}")
    if "normalize" in hp or "normalize_kwargs" in hp:
        try:
            mirror_normalization(hp)
        except ValueError as e:
            raise ValueError(f"{source} {e}") from None
    return hp


ADVANTAGE_NORMALIZING = ("ppo",)
"""The algorithms for which SB3 asserts ``batch_size > 1`` and ``n_steps * n_envs > 1`` (their
advantage normalization, on by default)."""


def rollout_size(algo: str, hp: dict) -> int | None:
    """The environment steps of one SB3 rollout, ``n_envs`` resolved in ``hp``: ``learn``
    stops only at a rollout's end, so it trains whole rollouts (``--timesteps`` is rounded up
    to them).  On-policy: ``n_steps * n_envs``; off-policy: ``train_freq * n_envs`` (None for a
    ``train_freq`` in episodes: no fixed size)."""
    import inspect

    from agents.policies.learned import OFF_POLICY

    name = canonical_algo(algo)
    params = inspect.signature(algo_class(name).__init__).parameters
    n_envs = int(hp.get("n_envs", 1))
    if name in OFF_POLICY:
        freq = hp.get("train_freq", params["train_freq"].default)
        if isinstance(freq, list | tuple):
            if len(freq) != 2 or str(freq[1]) != "step":
                return None
            freq = freq[0]
        return int(freq) * n_envs
    return int(hp.get("n_steps", params["n_steps"].default)) * n_envs


def check_algorithm_constraints(algo: str, hp: dict, source: str = "hyperparameters") -> None:
    """The constraints SB3 asserts when it builds the algorithm, on the whole hyperparameters
    (``n_envs`` resolved), checked before it sees them: a ValueError naming the keys.  PPO
    (advantage normalization on): ``batch_size`` >= 2 and ``n_steps * n_envs`` >= 2."""
    name = canonical_algo(algo)
    if name not in ADVANTAGE_NORMALIZING or hp.get("normalize_advantage") is False:
        return
    cls = algo_class(algo)
    import inspect

    params = inspect.signature(cls.__init__).parameters
    n_steps = hp.get("n_steps", params["n_steps"].default)
    batch = hp.get("batch_size", params["batch_size"].default)
    n_envs = hp.get("n_envs", 1)
    if batch is not None and batch < 2:
        raise ValueError(
            f"{source} batch_size must be >= 2 for {name} (its advantage is normalized over "
            f"each mini-batch), got {batch}"
        )
    if n_steps * n_envs < 2:
        raise ValueError(
            f"{source} n_steps * n_envs must be >= 2 for {name} (its advantage is normalized "
            f"over the rollout), got n_steps {n_steps} * n_envs {n_envs}"
        )


def check_mirror_invariance(hp: dict, source: str = "hyperparameters") -> None:
    """On a run's whole hyperparameters: a MirrorInvariant policy on normalized observations
    needs normalize's ``mirror``: True (plain statistics would break its invariance)."""
    from agents.policies.mirror import MirrorInvariant

    pk = resolve_policy_kwargs(hp.get("policy_kwargs"))
    normalized = normalize_kwargs(hp) is not None
    if pk.get("features_extractor_class") is MirrorInvariant and normalized:
        if not mirror_normalization(hp):
            raise ValueError(
                f"{source}: features_extractor_class=MirrorInvariant on normalized observations "
                "needs normalize's 'mirror': True (mirror-symmetric statistics), got "
                f"{hp.get('normalize')!r}"
            )
