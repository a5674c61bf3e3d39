"""The default PPO hyperparameters (``ppo.yml``, train.py's) for RL Baselines3 Zoo.

The mirror-invariant network (``MirrorInvariant``) and the mirror-symmetric normalization
(``MirrorVecNormalize``), as ``train.py`` trains them (:mod:`agents.training.zoo`)::

    python -m rl_zoo3.train --algo ppo --env deploy_env/WingDeploy-v2 \\
        --gym-packages deploy_env -conf agents/hyperparams/ppo_zoo.py
    python -m rl_zoo3.enjoy --algo ppo --env deploy_env/WingDeploy-v2 \\
        --gym-packages deploy_env -f logs/ --no-render

(``-conf agents.hyperparams.ppo_zoo`` names the installed module instead of the file.)
"""

from agents.training.zoo import zoo_config

hyperparams = zoo_config("ppo")
