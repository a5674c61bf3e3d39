# PPO for deploy_env/WingDeploy-v2 (RL Zoo format), the default agent of train.py: the Optuna
# study's values (below) on a mirror-invariant network (agents/policies/mirror.py).
#
# Mirror invariance (2026-12-15): the deployment in a sidewind from the other side is the exact
# mirror image (B and C exchanged), so the first hidden layer is MirrorInvariant (64 wide, then
# SB3's 64 layer: the depth and width of the study's [64, 64]) and the normalization statistics
# are mirror-symmetric ('mirror': True); the policy is invariant bit for bit.  10 seeds of
# train.py each (runs/v2x_mirror, runs/v2), best/ models on the first 1000 random-v2 scenarios
# (README, "10 training seeds"): success 0.980 [0.979, 0.981] (seeds 0.963-0.983) against
# 0.975 [0.974, 0.977] with the plain [64, 64] network (agents/hyperparams/ppo_plain.yml, the
# previous defaults), return 4.450 against 4.356; paired mirror - plain +0.095 [-0.020, +0.205]
# in return, +0.0043 [-0.0011, +0.0095] in success (scenarios and seeds resampled: not
# separable, the one weak seed 5 at 0.963 widening it); against the best constant (104 deg,
# 0.966) the mirror's success interval lies above the constant's Wilson interval [0.953,
# 0.976], the plain one's does not.  Same cost (151 s per run).
#
# Tuned by an Optuna study on WingDeploy-v2 (scripts/tune.py, 2026-12-15):
#   python scripts/tune.py --algo ppo --trials 20 --total-trials 20 --timesteps 300000
#       --reports 6 --val-episodes 200 --seed 0 --prune-startup 5 --prune-warmup 3
#       --storage runs/tune_ppo_v2/study.journal --study-name tune_ppo_v2 --out runs/tune_ppo_v2
#   TPE sampler, median pruner; 300k training steps per trial (seed 0), 6 validations on the
#   first 200 validation-random-v2 scenarios; value = the best validation mean return.
#   20 trials: 15 complete, 5 pruned, 0 failed.  Best: trial 14, 4.1886; the previous values
#   (enqueued as trial 0): 4.0233; best - previous = +0.1653.  The study's storage is an Optuna
#   journal file: workers on other machines sharing the file join the same study.
#   Previous values: n_steps 64, batch 256, 10 epochs, gamma 0.99, gae_lambda 0.95, lr lin_1e-3,
#   clip 0.2.  (The study ran with v1's training winds +-14 / +-17 m/s in env_kwargs; those are
#   narrower than v2's default +-15 / +-18, so v2 trains on the task's own distribution.)
#   Both maxima are biased upwards (a trial's best validation, the best of 20 trials on the
#   same 200 scenarios).  `python scripts/tune_rescore.py --out runs/tune_ppo_v2` re-scores
#   the trials' best/ models on validation scenarios 200..1199: trial 14 4.0964, the previous
#   values 3.8532, paired +0.2432 [+0.0399, +0.4763] (95 %); best constant 112 deg 3.8000
#   (results/tune_ppo_v2/rescore.txt; trial 1 re-scores highest, 4.2453, against a study
#   value of 3.9987: 200 scenarios rank trials only to ~0.2).  At train.py's 1.2M steps (on
#   57293fd, with the +-14 / +-17 training winds) the advantage is not measurable: best/
#   models on those 1000 scenarios 4.2203 vs 4.1693 (previous values), +0.0509 [-0.0771,
#   +0.1928]; final models 3.8624 vs 4.1134, -0.2510 [-0.4339, -0.0926]: the constant
#   learning rate found at 300k steps keeps the policy moving (best validation at 188k of
#   1.2M steps); lin_1.031e-3 instead: held-out best/ 3.8031, final 3.8297 (best constant
#   3.6378).
#   `python train.py` with this file (f7f9abd): 277 s wall (266 s CPU, load ~6); held-out 200
#   scenarios: ppo (best) 3.9736, +0.3358 [+0.0332, +0.7209] over the best constant 112 deg
#   (3.6378), P(improvement) 0.32, success 0.960 vs 0.945; ppo (final) 3.7653, +0.1275
#   [-0.0006, +0.3451], no difference (its best validation at 250k of the 1.2M steps).
# * n_envs 32: WingDeploySB3VecEnv steps 5.1k/s at 8 envs, 7.9k/s at 16, 8.7k/s at 32 (its
#   serial numba loop); numba's parallel loop (``parallel=True``, opt-in) was slower on the
#   2 shared cores (2.5k/s at 64, 4.4k/s at 128): its OpenMP threads compete with torch.
# * two 64-wide tanh layers (the first mirror-invariant), one torch thread; n_timesteps 1.2e6 keeps `python train.py` under
#   10 minutes on the 2 cores (about 6 minutes).
deploy_env/WingDeploy-v2:
  n_envs: 32
  n_timesteps: !!float 1.2e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False, 'mirror': True}"
  n_steps: 128
  batch_size: 1024
  n_epochs: 15
  gamma: 0.98
  gae_lambda: 0.9
  learning_rate: !!float 1.031e-3
  ent_coef: 0.0
  clip_range: 0.3
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[64], features_extractor_class=MirrorInvariant)"
