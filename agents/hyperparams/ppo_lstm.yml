# RecurrentPPO (sb3-contrib) for deploy_env/WingDeploy-v2 (RL Zoo format, RL Zoo's name
# ppo_lstm).  The wind is not observed; an LSTM can infer it from the first steps' response.
# PPO's tuned values with a 32-unit LSTM (the LSTM makes each update ~5x slower on CPU).
deploy_env/WingDeploy-v2:
  n_envs: 32
  n_timesteps: !!float 3e5
  policy: 'MlpLstmPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 64
  batch_size: 512
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64], lstm_hidden_size=32, enable_critic_lstm=False, shared_lstm=False)"
