# QR-DQN (sb3-contrib) for deploy_env/WingDeploy-v2 (RL Zoo format): the Optuna study's best
# values (below), tuned with PPO's budget and protocol (docs/results.md, "Hyperparameters").
#
# Tuned by an Optuna study on WingDeploy-v2 (scripts/tune.py, 2026-12-24):
#   python scripts/tune.py --algo qrdqn --trials 40 --total-trials 20 --timesteps 300000
#       --reports 6 --val-episodes 200 --seed 0 --prune-startup 5 --prune-warmup 3
#       --storage runs/tune_qrdqn_v2/study.journal --study-name tune_qrdqn_v2 --out runs/tune_qrdqn_v2
#   TPE sampler, median pruner; 300k training steps per trial (seed 0), 6 validations on the
#   first 200 validation-random-v2 scenarios; value = the best validation mean return.
#   20 trials: 10 complete, 10 pruned (one more failed: stopped by an interruption, not
#   counted).  The first 3 were drawn over train_freq (1, 4, 8) and carried into the study over
#   (4, 8) (agents/training/tuning.py: the one trial of train_freq 1 was at 163k of 300k steps
#   after 38 min and was dropped), renumbered.  Best: trial 1, 4.4003; the previous values
#   (enqueued as trial 0: dqn.yml's earlier values with 25 quantiles) 4.0205; best - previous
#   = +0.3798.
#   `python scripts/tune_rescore.py --out runs/tune_qrdqn_v2` re-scores the trials' best/
#   models on validation scenarios 200..1199 (results/tune_qrdqn_v2/rescore.txt): trial 1
#   4.2080, the previous values 3.9555, paired +0.2526 [+0.0752, +0.4520] (95 %); best
#   constant 112 deg 3.8000 (trial 6 re-scores 4.2196: 1000 scenarios do not separate them).
# * n_timesteps 5e5 (less than PPO's 1.2e6): about a PPO run's training CPU already; a replay
#   buffer of ~1,800 episodes.
deploy_env/WingDeploy-v2:
  n_envs: 8
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: lin_0.000647
  batch_size: 64
  buffer_size: 100000
  learning_starts: 5000
  gamma: 0.99
  target_update_interval: 500
  train_freq: 4
  gradient_steps: 4
  exploration_fraction: 0.05
  exploration_final_eps: 0.01
  policy_kwargs: "dict(net_arch=[128, 128], n_quantiles=25)"
