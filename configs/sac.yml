# SAC hyperparameters for dcm_gym, in rl-baselines3-zoo format (hyperparams/sac.yml).
# Train with the repository's command:
#   dcm-gym train --algo sac --config configs/sac.yml --experiment configs/experiments/default.yml
# or with rl-zoo3:
#   rl_zoo3 train --algo sac --env dcm_gym/VrpPlacement-v0 --gym-packages dcm_gym -conf configs/sac.yml
dcm_gym/VrpPlacement-v0:
  n_envs: 1
  n_timesteps: !!float 5e4
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 7.3e-4
  buffer_size: 100000
  batch_size: 256
  learning_starts: 500
  train_freq: 1
  gradient_steps: 1
  gamma: 0.9
  tau: 0.02
  ent_coef: 'auto'
  policy_kwargs: "dict(log_std_init=-2.0, net_arch=[128, 128])"
  monitor_kwargs: "dict(info_keywords=('is_success', 'g', 'g_start'))"
