# scripts/tune.py study tune_ppo_lstm_v2 on deploy_env/WingDeploy-v2, 2026-12-24 07:20 UTC
# command: python scripts/tune.py --algo ppo_lstm --trials 40 --total-trials 20 --timesteps 300000 --reports 6 --val-episodes 200 --seed 0 --prune-startup 5 --prune-warmup 3 --storage runs/tune_ppo_lstm_v2/study.journal --study-name tune_ppo_lstm_v2 --out runs/tune_ppo_lstm_v2
# protocol: 300000 training steps per trial (seed 0), 6 validations on the first 200 validation-random-v2 scenarios; value = the best validation mean return
# trials: 23 (15 complete, 5 pruned, 3 failed)
# best: trial 15, value 4.1925
# defaults (agents/hyperparams/ppo_lstm.yml): trial 0, value 4.0225; best - defaults = +0.1700
deploy_env/WingDeploy-v2:
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.9
  learning_rate: 0.0007473185363701997
  ent_coef: 0.001
  clip_range: 0.1
  policy_kwargs: dict(net_arch=[64, 64], lstm_hidden_size=64, enable_critic_lstm=False,
    shared_lstm=False)
