# scripts/tune.py study tune_dqn_v2 on deploy_env/WingDeploy-v2, 2026-12-23 22:37 UTC
# command: python scripts/tune.py --algo dqn --trials 40 --total-trials 20 --timesteps 300000 --reports 6 --val-episodes 200 --seed 0 --prune-startup 5 --prune-warmup 3 --storage runs/tune_dqn_v2/study.journal --study-name tune_dqn_v2 --out runs/tune_dqn_v2
# protocol: 300000 training steps per trial (seed 0), 6 validations on the first 200 validation-random-v2 scenarios; value = the best validation mean return
# trials: 20 (13 complete, 7 pruned, 0 failed)
# best: trial 9, value 4.2028
# defaults (agents/hyperparams/dqn.yml): trial 0, value 3.9533; best - defaults = +0.2494
deploy_env/WingDeploy-v2:
  learning_rate: lin_0.000924
  batch_size: 256
  gamma: 0.99
  train_freq: 4
  target_update_interval: 1000
  exploration_fraction: 0.05
  exploration_final_eps: 0.02
  policy_kwargs: dict(net_arch=[64, 64])
