# RL only, no demonstrations: the settings of the first shipped policy (see docs/results_rl.md,
# "RL on -g alone"), which the pretrained policy of shipped.yml replaced:
#   dcm-gym train --algo sac --config configs/sac.yml --experiment configs/experiments/rl_only.yml \
#       --timesteps 10000 --seed 0
#
# One-step episodes (a contextual bandit): from the rest VRPs and the scene geometry the policy
# proposes all waypoints at once, anywhere in the +-0.3 m box around each rest VRP. One g(V)
# evaluation per scenario is what makes it far cheaper than Nelder-Mead's 200 iterations.
env_kwargs:
  scenario: training        # generator training split, seeds 0 .. 99
  n_scenarios: 100
  max_episode_steps: 1
  max_step: 0.3
eval_env_kwargs:
  scenario: held_out        # validation: held-out seeds 1001000 ...: disjoint from the 50
  n_scenarios: 10           # scenarios of `dcm-gym evaluate` (seeds 1000000 ... 1000049)
  split_seed: 1000
  max_episode_steps: 1
  max_step: 0.3
hyperparams:                # rl-zoo3 --hyperparams overrides of configs/<algo>.yml
  gamma: 0.0                # one-step episodes: no bootstrapping through the time limit
eval_freq: 2000
n_eval_episodes: 10
checkpoint_freq: 2000
vec_env: dummy
