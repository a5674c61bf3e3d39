# A2C for deploy_env/WingDeploy-v2 (RL Zoo format): the Optuna study's best values (below),
# tuned with PPO's budget and protocol (docs/results.md, "Hyperparameters").
#
# Tuned by an Optuna study on WingDeploy-v2 (scripts/tune.py, 2026-12-23):
#   python scripts/tune.py --algo a2c --trials 40 --total-trials 20 --timesteps 300000
#       --reports 6 --val-episodes 200 --seed 0 --prune-startup 5 --prune-warmup 3
#       --storage runs/tune_a2c_v2/study.journal --study-name tune_a2c_v2 --out runs/tune_a2c_v2
#   TPE sampler, median pruner; 300k training steps per trial (seed 0), 6 validations on the
#   first 200 validation-random-v2 scenarios; value = the best validation mean return.
#   20 trials: 15 complete, 5 pruned, 0 failed.  Best: trial 12, 4.1866; the previous values
#   (enqueued as trial 0: RL Zoo's classic-control n_steps 8, RMSprop lr 7e-4, ent_coef 0,
#   [64, 64]) 3.9811; best - previous = +0.2055.
#   `python scripts/tune_rescore.py --out runs/tune_a2c_v2` re-scores the trials' best/ models
#   on validation scenarios 200..1199 (results/tune_a2c_v2/rescore.txt): trial 12 4.3137, the
#   highest of the 15, the previous values 4.1580, paired +0.1556 [-0.0009, +0.3228] (95 %);
#   best constant 112 deg 3.8000.
# * n_timesteps 1.2e6: PPO's (ppo.yml); an A2C run takes less CPU than PPO's at these steps.
deploy_env/WingDeploy-v2:
  n_envs: 32
  n_timesteps: !!float 1.2e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 5
  gamma: 0.99
  gae_lambda: 0.9
  learning_rate: !!float 5.83e-4
  ent_coef: 0.001
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[128, 128])"
