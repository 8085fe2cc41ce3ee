algo: sac
env_id: dcm_gym/VrpPlacement-v0
seed: 0
timesteps: 10000
n_envs: 1
train_seconds: 786.49
commit: f90f89a8ff8977e3ffafe7919efaf4165accf53d-dirty
created: '2026-12-13T12:15:34+00:00'
command: dcm-gym train --algo sac --config configs/sac.yml --timesteps 10000 --seed
  0 --experiment configs/experiments/shipped.yml
agent_config_file: configs/sac.yml
experiment_file: configs/experiments/shipped.yml
hyperparams:
  dcm_gym/VrpPlacement-v0:
    n_envs: 1
    n_timesteps: 50000.0
    policy: MlpPolicy
    normalize: dict(norm_obs=True, norm_reward=False)
    learning_rate: 0.00073
    buffer_size: 100000
    batch_size: 256
    learning_starts: 500
    train_freq: 1
    gradient_steps: 1
    gamma: 0.0
    tau: 0.02
    ent_coef: auto
    policy_kwargs: dict(log_std_init=-2.0, net_arch=[128, 128])
    monitor_kwargs: dict(info_keywords=('is_success', 'g', 'g_start'))
experiment:
  env_kwargs:
    scenario: training
    n_scenarios: 100
    max_episode_steps: 1
    max_step: 0.3
  eval_env_kwargs:
    scenario: held_out
    n_scenarios: 10
    split_seed: 1000
    max_episode_steps: 1
    max_step: 0.3
  hyperparams:
    gamma: 0.0
  eval_freq: 2000
  n_eval_episodes: 10
  checkpoint_freq: 2000
  vec_env: dummy
env_kwargs:
  scenario: training
  n_scenarios: 100
  max_episode_steps: 1
  max_step: 0.3
versions:
  dcm_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
selected_checkpoint: 4000
selection: 'EvalCallback best mean reward (deterministic) on the eval env {''scenario'':
  ''held_out'', ''n_scenarios'': 10, ''split_seed'': 1000, ''max_episode_steps'':
  1, ''max_step'': 0.3}; mean g by step: 2000: 0.305, 4000: 0.028, 6000: 0.029, 8000:
  0.028, 10000: 0.152'
run_folder: runs/shipped-sac-s0
