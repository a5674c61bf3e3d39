# RecurrentPPO (sb3-contrib) for deploy_env/WingDeploy-v2 (RL Zoo format, RL Zoo's name
# ppo_lstm): the Optuna study's best values (below), tuned with PPO's budget and protocol
# (docs/results.md, "Hyperparameters").  The wind is not observed; an LSTM can infer it from
# the first steps' response.
#
# Tuned by an Optuna study on WingDeploy-v2 (scripts/tune.py, 2026-12-24):
#   python scripts/tune.py --algo ppo_lstm --trials 40 --total-trials 20 --timesteps 300000
#       --reports 6 --val-episodes 200 --seed 0 --prune-startup 5 --prune-warmup 3
#       --storage runs/tune_ppo_lstm_v2/study.journal --study-name tune_ppo_lstm_v2
#       --out runs/tune_ppo_lstm_v2
#   TPE sampler, median pruner; 300k training steps per trial (seed 0), 6 validations on the
#   first 200 validation-random-v2 scenarios; value = the best validation mean return.
#   20 trials: 15 complete, 5 pruned (three more failed, not counted: stopped before their
#   end, trial 21 by an interruption, trials 3 and 6 after 204 s and 2 s with no error kept).
#   Best: trial 15, 4.1925; the previous values (enqueued as trial 0: PPO's tuned values with
#   a 32-unit LSTM) 4.0225; best - previous = +0.1700.
#   `python scripts/tune_rescore.py --out runs/tune_ppo_lstm_v2` re-scores the trials' best/
#   models on validation scenarios 200..1199 (results/tune_ppo_lstm_v2/rescore.txt): trial 15
#   4.2096, the previous values 3.9926, paired +0.2170 [+0.0120, +0.4226] (95 %); best
#   constant 112 deg 3.8000 (trials 9, 13, 16 and 7 re-score 4.24-4.26: 1000 scenarios do not
#   separate them).
# * n_timesteps 3e5 (a quarter of PPO's 1.2e6): the study's budget per trial; a run of these
#   values took 250-400 s of CPU there, about a PPO run's training.
deploy_env/WingDeploy-v2:
  n_envs: 32
  n_timesteps: !!float 3e5
  policy: 'MlpLstmPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.999
  gae_lambda: 0.9
  learning_rate: 0.0007473185363701997
  ent_coef: 0.001
  clip_range: 0.1
  policy_kwargs: "dict(net_arch=[64, 64], lstm_hidden_size=64, enable_critic_lstm=False, shared_lstm=False)"
