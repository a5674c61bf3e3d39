"""The project's hyperparameter files as RL Baselines3 Zoo's Python configuration.

The YAML files under ``agents/hyperparams/`` are in the Zoo's format, but the defaults
(``ppo.yml``) name the project's classes: ``policy_kwargs`` holds ``MirrorInvariant`` (the Zoo
evaluates that string without the project's names: ``NameError``) and ``normalize`` holds our
own key ``mirror`` (:class:`~agents.policies.mirror.MirrorVecNormalize`, which the Zoo does not
know).  :func:`zoo_hyperparams` turns a file into the Zoo's Python form, the classes themselves
in ``policy_kwargs`` and the VecNormalize arguments in ``normalize``; ``ppo_zoo.py`` beside the
YAML is the configuration the Zoo reads::

    python -m rl_zoo3.train --algo ppo --env deploy_env/WingDeploy-v2 \\
        --gym-packages deploy_env -conf agents/hyperparams/ppo_zoo.py
    python -m rl_zoo3.enjoy --algo ppo --env deploy_env/WingDeploy-v2 \\
        --gym-packages deploy_env -f logs/ --no-render

The mirror-symmetric normalization: the Zoo wraps its training and evaluation environments in
``VecNormalize(venv, **normalize)``, the name ``VecNormalize`` of its module
``rl_zoo3.exp_manager``; :func:`install_mirror_normalization` points that name at
:class:`MirrorVecNormalize` (a subclass: same arguments, same statistics, same file), which the
configuration does when the Zoo loads it.  The Zoo then saves the statistics as
``vecnormalize.pkl``, pickled with their class, so ``rl_zoo3.enjoy`` (which unpickles that
file) normalizes mirror-symmetrically too without any configuration.
"""

from __future__ import annotations

import copy
import os
import sys

from agents.training.hyperparams import (
    check_hyperparams,
    load_hyperparams,
    mirror_normalization,
    normalize_kwargs,
    resolve_policy_kwargs,
)
from deploy_env.envs.variants import VARIANTS

ZOO_MODULE = "rl_zoo3.exp_manager"  # where the Zoo builds VecNormalize(venv, **normalize)


def zoo_hyperparams(algo: str = "ppo", path: str | os.PathLike | None = None) -> dict:
    """The hyperparameters of ``algo`` (``agents/hyperparams/<algo>.yml`` or ``path``) in the
    Zoo's Python form: ``policy_kwargs`` a dict holding the classes, ``normalize`` the
    VecNormalize arguments (a dict, without our ``mirror`` key) or False.  The values are
    checked as ``train.py`` checks them."""
    hp = load_hyperparams(algo, path)
    check_hyperparams(algo, hp, source=str(path or f"{algo}.yml"))
    out = {k: v for k, v in hp.items() if k != "normalize_kwargs"}
    if "policy_kwargs" in hp:
        out["policy_kwargs"] = resolve_policy_kwargs(hp["policy_kwargs"])
    nk = normalize_kwargs(hp)
    out["normalize"] = False if nk is None else nk
    return out


def install_mirror_normalization() -> bool:
    """Make the running Zoo normalize with :class:`MirrorVecNormalize`: True if done, False if
    the Zoo is not imported in this process (nothing to do outside it).  RuntimeError if the
    Zoo no longer builds its normalization from that module's ``VecNormalize`` (a silent
    fallback to plain statistics would break the policy's mirror invariance)."""
    module = sys.modules.get(ZOO_MODULE)
    if module is None:
        return False
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.policies.mirror import MirrorVecNormalize

    current = getattr(module, "VecNormalize", None)
    if not (isinstance(current, type) and issubclass(current, VecNormalize)):
        raise RuntimeError(
            f"{ZOO_MODULE} has no VecNormalize to replace (an rl_zoo3 this code does not know); "
            "the mirror-symmetric normalization cannot be installed"
        )
    module.VecNormalize = MirrorVecNormalize
    return True


def zoo_config(algo: str = "ppo", path: str | os.PathLike | None = None) -> dict:
    """The Zoo's ``hyperparams``: :func:`zoo_hyperparams` for every registered variant
    (``deploy_env/WingDeploy-v2`` and the others; ``train.py --variant`` trains them with the
    same values), the mirror-symmetric normalization installed if the file asks for it."""
    hp = load_hyperparams(algo, path)
    if mirror_normalization(hp) and normalize_kwargs(hp) is not None:
        install_mirror_normalization()
    values = zoo_hyperparams(algo, path)
    return {v.id: copy.deepcopy(values) for v in VARIANTS.values()}
