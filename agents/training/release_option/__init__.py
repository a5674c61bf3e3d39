"""The release option: engaged from launch, one learned choice of the release angle, a latch.

The policy itself (:class:`agents.policies.release_option.ReleaseOption`, with its chooser
``MLPChooser``) is what a benchmark user loads; this package trains it:

* :mod:`~agents.training.release_option.data`: the scenario pools (``train``,
  ``train-random``, ``val``, ``val-random``; their seeds are the ``release-option-*`` pools of
  :data:`agents.scenarios.seeds.TRAINING_POOLS`) and their cached gamma sweeps
  (``runs/release_option/cache/``);
* :mod:`~agents.training.release_option.env`: ``ReleaseDecisionEnv``, the one-decision
  environment (a contextual bandit) of the PPO fine-tuning;
* :mod:`~agents.training.release_option.train`: imitation of the oracle, RL fine-tuning,
  selection on the validation pool, and the measurement against the best constant gamma.

Fill the sweep caches, then train and measure (docs/experiments.md, "The release option in full")::

    python -m agents.training.release_option.data train val val-random
    python -m agents.training.release_option.train --seeds 0-9 --method bc+pg --k 2 --out runs/release_option/bcpg
"""
