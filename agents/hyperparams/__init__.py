"""Hyperparameter files in RL Baselines3 Zoo's format (``<algo>.yml``, read by ``train.py``;
:mod:`agents.training.hyperparams`) and ``ppo_zoo``, the default PPO's as the Zoo's Python
configuration (:mod:`agents.training.zoo`)."""
