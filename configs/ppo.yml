# PPO hyperparameters for dcm_gym, in rl-baselines3-zoo format (hyperparams/ppo.yml).
# Train with the repository's command:
#   dcm-gym train --algo ppo --config configs/ppo.yml --experiment configs/experiments/default.yml
# or with rl-zoo3 (registered defaults of the env: training split, 20 steps; needs the zoo extra,
# pip install -e ".[zoo]"):
#   rl_zoo3 train --algo ppo --env dcm_gym/VrpPlacement-v0 --gym-packages dcm_gym -conf configs/ppo.yml
dcm_gym/VrpPlacement-v0:
  n_envs: 4
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 64
  batch_size: 64
  n_epochs: 10
  gamma: 0.9
  gae_lambda: 0.9
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[128, 128], vf=[128, 128]))"
  monitor_kwargs: "dict(info_keywords=('is_success', 'g', 'g_start'))"
