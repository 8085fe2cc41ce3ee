# Settings of the policy shipped in dcm_gym/policies/vrp_placement (see docs/results_rl.md):
#   dcm-gym demonstrations --count 600 --out runs/demonstrations/demonstrations.npz
#   dcm-gym train --algo sac --config configs/sac.yml --experiment configs/experiments/shipped.yml \
#       --timesteps 3000 --seed 0 --out runs/shipped
#
# One-step episodes (a contextual bandit): from the rest VRPs and the scene geometry the policy
# proposes all waypoints at once, anywhere in the +-0.3 m box around each rest VRP, without
# evaluating g(V). The actor is first fitted to 600 margin-optimal placements of training
# scenarios and their mirror images (behaviour cloning, dcm_gym.training.imitation), then
# fine-tuned with SAC on the reward -g(V).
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
  learning_starts: 0        # act with the pretrained actor from the first step
  learning_rate: !!float 1e-4
  ent_coef: !!float 1e-3    # keep the pretrained mean: little entropy pressure
pretrain:
  demonstrations: runs/demonstrations/demonstrations.npz
  epochs: 300
  mirror: true              # add the x-z mirror images of the demonstrations
  replay: true              # and put them in SAC's replay buffer
eval_freq: 500
n_eval_episodes: 20
checkpoint_freq: 500
vec_env: dummy
