# scripts/tune.py study tune_a2c_v2 on deploy_env/WingDeploy-v2, 2026-12-23 21:22 UTC
# command: python scripts/tune.py --algo a2c --trials 40 --total-trials 20 --timesteps 300000 --reports 6 --val-episodes 200 --seed 0 --prune-startup 5 --prune-warmup 3 --storage runs/tune_a2c_v2/study.journal --study-name tune_a2c_v2 --out runs/tune_a2c_v2
# protocol: 300000 training steps per trial (seed 0), 6 validations on the first 200 validation-random-v2 scenarios; value = the best validation mean return
# trials: 20 (15 complete, 5 pruned, 0 failed)
# best: trial 12, value 4.1866
# defaults (agents/hyperparams/a2c.yml): trial 0, value 3.9811; best - defaults = +0.2055
deploy_env/WingDeploy-v2:
  n_steps: 5
  gamma: 0.99
  gae_lambda: 0.9
  learning_rate: 0.000582985553693277
  ent_coef: 0.001
  policy_kwargs: dict(net_arch=[128, 128])
