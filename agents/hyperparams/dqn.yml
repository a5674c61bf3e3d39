# DQN for deploy_env/WingDeploy-v2 (RL Zoo format): the Optuna study's best values (below),
# tuned with PPO's budget and protocol (docs/results.md, "Hyperparameters").
#
# Tuned by an Optuna study on WingDeploy-v2 (scripts/tune.py, 2026-12-23):
#   python scripts/tune.py --algo dqn --trials 40 --total-trials 20 --timesteps 300000
#       --reports 6 --val-episodes 200 --seed 0 --prune-startup 5 --prune-warmup 3
#       --storage runs/tune_dqn_v2/study.journal --study-name tune_dqn_v2 --out runs/tune_dqn_v2
#   TPE sampler, median pruner; 300k training steps per trial (seed 0), 6 validations on the
#   first 200 validation-random-v2 scenarios; value = the best validation mean return.
#   20 trials: 13 complete, 7 pruned.  The first 9 were drawn over train_freq (1, 4, 8) and
#   carried into the study over (4, 8) (agents/training/tuning.py: one trial of train_freq 1
#   took 35 min), renumbered.  Best: trial 9, 4.2028; the previous values (enqueued as trial
#   0: RL Zoo's CartPole-like values, lr 6.3e-4, batch 128, exploration 0.1 -> 0.01) 3.9533;
#   best - previous = +0.2494.
#   `python scripts/tune_rescore.py --out runs/tune_dqn_v2` re-scores the trials' best/ models
#   on validation scenarios 200..1199 (results/tune_dqn_v2/rescore.txt): trial 9 4.0736, the
#   previous values 3.8064, paired +0.2672 [+0.0925, +0.4465] (95 %); best constant 112 deg
#   3.8000 (trials 1 and 10 re-score 4.0991 and 4.0939: 1000 scenarios do not separate them).
# * n_timesteps 5e5 (less than PPO's 1.2e6): about a PPO run's training CPU already; a replay
#   buffer of ~1,800 episodes.
deploy_env/WingDeploy-v2:
  n_envs: 8
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: lin_0.000924
  batch_size: 256
  buffer_size: 100000
  learning_starts: 5000
  gamma: 0.99
  target_update_interval: 1000
  train_freq: 4
  gradient_steps: 4
  exploration_fraction: 0.05
  exploration_final_eps: 0.02
  policy_kwargs: "dict(net_arch=[64, 64])"
