algo: ppo
env_id: dcm_gym/VrpPlacement-v0
seed: 0
timesteps: 4096
n_envs: 4
train_seconds: 12.56
commit: 5eaa6f774985ccc0a4b5045efc56a04849618c9a-dirty
created: '2026-12-15T19:39:53+00:00'
command: dcm-gym train --algo ppo --config configs/ppo.yml --timesteps 4096 --seed
  0 --experiment configs/experiments/shipped.yml
agent_config_file: configs/ppo.yml
experiment_file: configs/experiments/shipped.yml
hyperparams:
  dcm_gym/VrpPlacement-v0:
    n_envs: 4
    n_timesteps: 100000.0
    policy: MlpPolicy
    normalize: dict(norm_obs=True, norm_reward=False)
    n_steps: 128
    batch_size: 64
    n_epochs: 5
    gamma: 0.0
    gae_lambda: 0.9
    learning_rate: 3.0e-05
    clip_range: 0.1
    ent_coef: 0.0
    vf_coef: 0.5
    max_grad_norm: 0.5
    policy_kwargs: dict(log_std_init=-2.5, ortho_init=True, activation_fn=nn.Tanh,
      net_arch=dict(pi=[256, 256], vf=[128, 128]))
    monitor_kwargs: dict(info_keywords=('is_success', 'g', 'g_start'))
experiment:
  env_kwargs:
    scenario: training
    n_scenarios: 150
    max_episode_steps: 1
    max_step: 0.3
  eval_env_kwargs:
    scenario: held_out
    n_scenarios: 20
    split_seed: 1000
    max_episode_steps: 1
    max_step: 0.3
  hyperparams:
    gamma: 0.0
    n_steps: 128
    n_epochs: 5
    learning_rate: 3.0e-05
    clip_range: 0.1
    policy_kwargs: dict(log_std_init=-2.5, ortho_init=True, activation_fn=nn.Tanh,
      net_arch=dict(pi=[256, 256], vf=[128, 128]))
  pretrain:
    demonstrations:
    - runs/demonstrations/demonstrations.npz
    - runs/demonstrations/variants.npz
    - runs/demonstrations/families.npz
    epochs: 300
    weight_decay: 0.0001
    certified_only: true
    mirror: true
  eval_freq: 512
  n_eval_episodes: 20
  checkpoint_freq: 512
  vec_env: dummy
env_kwargs:
  scenario: training
  n_scenarios: 150
  max_episode_steps: 1
  max_step: 0.3
versions:
  dcm_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
pretrain:
  files:
  - runs/demonstrations/demonstrations.npz
  - runs/demonstrations/families.npz
  - runs/demonstrations/variants.npz
  collected: 1300
  n_demonstrations: 2094
  seeds:
  - -1
  - 599
  epochs: 300
  final_loss: 0.002435549467876767
  seconds: 56.65
  replayed: 0
selected_checkpoint: 0
selection: 'EvalCallback best mean reward (deterministic) on the eval env {''scenario'':
  ''held_out'', ''n_scenarios'': 20, ''split_seed'': 1000, ''max_episode_steps'':
  1, ''max_step'': 0.3}; mean g by step: 0: -0.000, 512: -0.000, 1024: -0.000, 1536:
  -0.000, 2048: -0.000, 2560: -0.000, 3072: 0.001, 3584: 0.000, 4096: 0.004'
run_folder: runs/shipped-fam
