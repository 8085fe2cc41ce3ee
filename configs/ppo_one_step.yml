# PPO hyperparameters of dcm_gym/VrpPlacementOneStep-v0 in rl-baselines3-zoo format (a file of
# its own: configs/ppo.yml holds the settings of dcm-gym train's env id).
# The shipped policy's setting (dcm_gym/policies/vrp_placement): one-step episodes, max_step
# 0.3 m, 150 training scenes, gamma 0 (no bootstrapping through the 1-step time limit), and the
# shipped run's PPO hyperparameters and network (configs/experiments/shipped.yml merged in):
#   rl_zoo3 train --algo ppo --env dcm_gym/VrpPlacementOneStep-v0 --gym-packages dcm_gym \
#       -conf configs/ppo_one_step.yml
# The shipped policy was fine-tuned with these settings after behaviour cloning
# (`dcm-gym train --experiment configs/experiments/shipped.yml`), which rl_zoo3 does not do:
# rl_zoo3 trains from scratch with them (override with -params, e.g. learning_rate:3e-4).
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
