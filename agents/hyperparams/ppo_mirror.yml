# PPO with the deployment's mirror symmetry built in (agents/policies/mirror.py), RL Zoo format:
# ppo.yml's values (the Optuna study's, see there), the first hidden layer replaced by the
# mirror-invariant one (MirrorInvariant, 64 wide, then SB3's 64 layer: the same depth and width
# as ppo.yml's [64, 64]) and mirror-symmetric normalization statistics ('mirror': True).
#   python train.py --conf-file agents/hyperparams/ppo_mirror.yml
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
