# Settings of the policy shipped in dcm_gym/policies/vrp_placement (see docs/results_rl.md):
#   dcm-gym demonstrations --count 600 --out runs/demonstrations/demonstrations.npz
#   dcm-gym demonstrations --count 0 --variants toro_hemisphere --variants wall_support \
#       --variants flat_walk --n-variants 100 --out runs/demonstrations/variants.npz
#   dcm-gym demonstrations --count 0 --families all --n-family 50 \
#       --out runs/demonstrations/families.npz
#   dcm-gym train --algo ppo --config configs/ppo.yml --experiment configs/experiments/shipped.yml \
#       --timesteps 4096 --seed 0 --out runs/shipped
#
# One-step episodes (a contextual bandit): from the rest VRPs and the scene geometry the policy
# proposes all waypoints at once, anywhere in the +-0.3 m box around each rest VRP, without
# evaluating g(V). The actor is first fitted to the margin-optimal placements of 600 generated
# training scenarios, of 300 random variants of three shipped scenarios (the shipped scenes
# themselves are never used) and of 50 training scenes (seeds 0-49) of each of the 8 scene
# families (the suites use held-out family seeds), with their mirror images (behaviour cloning,
# dcm_gym.training.imitation), then
# fine-tuned with PPO on the reward -g(V): small steps (clip 0.1, constant learning rate 3e-5,
# exploration std 0.08 of the action range). SAC fine-tuning from the same start wrecked the
# pretrained actor within 500 steps (its critic starts untrained), see docs/results_rl.md.
env_kwargs:
  scenario: training        # generator training split, seeds 0 .. 149 for the RL part
  n_scenarios: 150
  max_episode_steps: 1
  max_step: 0.3
eval_env_kwargs:
  scenario: held_out        # validation: held-out seeds 1001000 .. 1001019: disjoint from the
  n_scenarios: 20           # 50 scenarios of `dcm-gym evaluate` (seeds 1000000 .. 1000049)
  split_seed: 1000
  max_episode_steps: 1
  max_step: 0.3
hyperparams:                # rl-zoo3 --hyperparams overrides of configs/<algo>.yml
  gamma: 0.0                # one-step episodes: no bootstrapping through the time limit
  n_steps: 128              # x 4 envs: 512 steps per update
  n_epochs: 5
  learning_rate: !!float 3e-5
  clip_range: 0.1
  policy_kwargs: "dict(log_std_init=-2.5, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[256, 256], vf=[128, 128]))"
pretrain:
  demonstrations:
    - runs/demonstrations/demonstrations.npz
    - runs/demonstrations/variants.npz
    - runs/demonstrations/families.npz
  epochs: 300
  weight_decay: !!float 1e-4  # L2 on the weights: fewer validation failures than without
  certified_only: true      # drop the targets whose hulls are not all feasible (28 of 900)
  mirror: true              # add the x-z mirror images of the demonstrations
eval_freq: 512
n_eval_episodes: 20
checkpoint_freq: 512
vec_env: dummy
