# DQN for deploy_env/WingDeploy-v2 (RL Zoo format).  Not tuned beyond a short check: RL Zoo's
# CartPole/Acrobot-like values, a replay buffer of ~1,800 episodes.
deploy_env/WingDeploy-v2:
  n_envs: 8
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 6.3e-4
  batch_size: 128
  buffer_size: 100000
  learning_starts: 5000
  gamma: 0.99
  target_update_interval: 1000
  train_freq: 4
  gradient_steps: 4
  exploration_fraction: 0.1
  exploration_final_eps: 0.01
  policy_kwargs: "dict(net_arch=[64, 64])"
