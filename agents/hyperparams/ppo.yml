# PPO for deploy_env/WingDeploy-v2 (RL Zoo format), the default agent of train.py.
#
# How these values were chosen (measured on the project's 2-core machine, shared while
# measuring; validation = train.py's validation scenarios, seeds 2e9 + k, never the held-out
# evaluation set, seeds 1e9 + k):
# * n_envs 32: WingDeploySB3VecEnv steps 5.1k/s at 8 envs, 7.9k/s at 16, 8.7k/s at 32 (its
#   serial numba loop); numba's parallel loop (``parallel=True``, opt-in) was slower on the
#   2 shared cores (2.5k/s at 64, 4.4k/s at 128): its OpenMP threads compete with torch.
# * n_steps 64 (2048 samples per update, ~37 episodes of ~55 steps), batch 256, 10 epochs,
#   [64, 64] tanh MLP, one torch thread: PPO learns at ~3.5k env steps/s (env ~1/3 of the
#   time, torch ~2/3).
# * gamma 0.99 / gae_lambda 0.95 against 0.999 / 0.98 (300k steps, constant lr 3e-4):
#   validation mean return 4.968 vs 4.964, both still rising; kept the former.  (This and the
#   constant-lr run below were on the env before the tail-area calibration, 185bc6e; the
#   rest on 19f222a's physics.)
# * learning rate, 1.2M steps, 200 validation scenarios: linear decay from 1e-3 and from 5e-4
#   end alike on 500 further validation scenarios (4.9090 vs 4.9089 mean return, FixedGamma(90)
#   4.9044; lock impulse 0.3422 / 0.3421 vs 0.3426; peak roll 17.19 / 17.19 vs 17.20 deg), but
#   1e-3 reaches its plateau by ~500k steps (5e-4: ~1.1M), and a constant 3e-4 dipped late
#   (-0.03 at 280k); so lin_1e-3.
# * env_kwargs (training environments only; validation and the final comparison use the
#   default distribution, backwind +-12, sidewind +-15 m/s): with the default winds the policy
#   failed to release at all in rare strong headwinds with sidewind (north < -10 m/s; 1 of
#   500 validation scenarios, 4 of 200 in an earlier run), each costing ~0.86 of return;
#   training on +-14 / +-17 m/s puts that corner inside the training distribution: 500
#   further validation scenarios, mean return 4.9131 vs 4.9090 (FixedGamma(90) 4.9044), 448
#   wins and 6 losses (each < 0.004) against FixedGamma(90), no failure to release.  A
#   [128, 128] net instead did not help (4.9076).
# * n_timesteps 1.2e6: `python train.py` took 6 min 22 s wall (348 s CPU) on the 2 cores at
#   load ~2.5: training 316 s, final comparison 60 s (the 1-deg oracle dominates).  Held-out
#   (200 scenarios): success 1.000, mean return 4.9719 (FixedGamma(90) 4.9644, oracle
#   4.9768), lock impulse 0.3382 (0.3389), peak roll 15.13 deg (15.14).
# scripts/tune.py (Optuna TPE, median pruning on the validation return) is the tool for a
# wider search; on the shared machine (load 8-9 on 2 cores, 40 % CPU steal) its first two
# 150k-step trials had reached only ~35k steps in 8 minutes and were stopped.
deploy_env/WingDeploy-v2:
  n_envs: 32
  n_timesteps: !!float 1.2e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 64
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_1e-3
  ent_coef: 0.0
  clip_range: 0.2
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs:
    wind: {backwind: [-14.0, 14.0], sidewind: [-17.0, 17.0]}
