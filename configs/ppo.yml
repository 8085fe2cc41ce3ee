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

# The shipped policy's setting (dcm_gym/policies/vrp_placement): one-step episodes, max_step
# 0.3 m, 150 training scenes, gamma 0 (no bootstrapping through the 1-step time limit), and the
# shipped run's PPO hyperparameters and network (configs/experiments/shipped.yml merged in):
#   rl_zoo3 train --algo ppo --env dcm_gym/VrpPlacementOneStep-v0 --gym-packages dcm_gym \
#       -conf configs/ppo.yml
# The shipped policy was fine-tuned with these settings after behaviour cloning
# (`dcm-gym train --experiment configs/experiments/shipped.yml`), which rl_zoo3 does not do;
# from scratch the small learning rate learns slowly (pass -params learning_rate:3e-4).
dcm_gym/VrpPlacementOneStep-v0:
  n_envs: 4
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 128
  batch_size: 64
  n_epochs: 5
  gamma: 0.0
  gae_lambda: 0.9
  learning_rate: !!float 3e-5
  clip_range: 0.1
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.5, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[256, 256], vf=[128, 128]))"
  monitor_kwargs: "dict(info_keywords=('is_success', 'g', 'g_start'))"
