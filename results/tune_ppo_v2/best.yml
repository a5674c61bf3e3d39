# scripts/tune.py study tune_ppo_v2 on deploy_env/WingDeploy-v2, 2026-12-15 06:34 UTC
# command: python scripts/tune.py --algo ppo --trials 20 --total-trials 20 --timesteps 300000 --reports 6 --val-episodes 200 --seed 0 --prune-startup 5 --prune-warmup 3 --storage runs/tune_ppo_v2/study.journal --study-name tune_ppo_v2 --out runs/tune_ppo_v2
# protocol: 300000 training steps per trial (seed 0), 6 validations on the first 200 validation-random-v2 scenarios; value = the best validation mean return
# trials: 20 (15 complete, 5 pruned, 0 failed)
# best: trial 14, value 4.1886
# defaults (agents/hyperparams/ppo.yml): trial 0, value 4.0233; best - defaults = +0.1653
deploy_env/WingDeploy-v2:
  n_steps: 128
  batch_size: 1024
  n_epochs: 15
  gamma: 0.98
  gae_lambda: 0.9
  learning_rate: 0.0010308711041342818
  ent_coef: 0.0
  clip_range: 0.3
  policy_kwargs: dict(net_arch=[64, 64])
