# A longer attempt at the shipped policy (40000 steps, 300 training scenarios, seed 1; see
# docs/results_rl.md): it did not beat the shipped run on the validation split, so the
# shipped policy comes from configs/experiments/shipped.yml.
env_kwargs:
  scenario: training        # generator training split, seeds 0 .. 299
  n_scenarios: 300
  max_episode_steps: 1
  max_step: 0.3
eval_env_kwargs:
  scenario: held_out        # validation: held-out seeds 1001000 .. 1001019, disjoint from the
  n_scenarios: 20           # 50 scenarios of `dcm-gym evaluate` (seeds 1000000 .. 1000049)
  split_seed: 1000
  max_episode_steps: 1
  max_step: 0.3
hyperparams:                # rl-zoo3 --hyperparams overrides of configs/<algo>.yml
  gamma: 0.0                # one-step episodes: no bootstrapping through the time limit
eval_freq: 5000
n_eval_episodes: 40
checkpoint_freq: 5000
vec_env: dummy
