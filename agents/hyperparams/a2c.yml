# A2C for deploy_env/WingDeploy-v2 (RL Zoo format).  Not tuned beyond a short check: RL Zoo's
# classic-control values (n_steps 8, RMSprop lr 7e-4) with the PPO run's gamma / net.
deploy_env/WingDeploy-v2:
  n_envs: 32
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 8
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 7e-4
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[64, 64])"
