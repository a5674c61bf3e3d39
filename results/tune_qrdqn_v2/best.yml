# scripts/tune.py study tune_qrdqn_v2 on deploy_env/WingDeploy-v2, 2026-12-24 00:41 UTC
# command: python scripts/tune.py --algo qrdqn --trials 40 --total-trials 20 --timesteps 300000 --reports 6 --val-episodes 200 --seed 0 --prune-startup 5 --prune-warmup 3 --storage runs/tune_qrdqn_v2/study.journal --study-name tune_qrdqn_v2 --out runs/tune_qrdqn_v2
# protocol: 300000 training steps per trial (seed 0), 6 validations on the first 200 validation-random-v2 scenarios; value = the best validation mean return
# trials: 21 (10 complete, 10 pruned, 1 failed)
# best: trial 1, value 4.4003
# defaults (agents/hyperparams/qrdqn.yml): trial 0, value 4.0205; best - defaults = +0.3798
deploy_env/WingDeploy-v2:
  learning_rate: lin_0.000647
  batch_size: 64
  gamma: 0.99
  train_freq: 4
  target_update_interval: 500
  exploration_fraction: 0.05
  exploration_final_eps: 0.01
  policy_kwargs: dict(net_arch=[128, 128], n_quantiles=25)
