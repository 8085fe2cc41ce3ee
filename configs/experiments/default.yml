# Experiment settings for `dcm-gym train --experiment ...` (what rl-zoo3 takes on its command
# line as --env-kwargs / --eval-freq / --save-freq). Keys: env_kwargs, eval_env_kwargs,
# eval_freq, n_eval_episodes, checkpoint_freq, vec_env (dummy | subproc).
env_kwargs:
  scenario: training        # seeded generator, training split (seeds 0 .. n_scenarios - 1)
  n_scenarios: 1000
  max_episode_steps: 20
eval_env_kwargs:
  scenario: held_out        # held-out split; never seen in training
  n_scenarios: 20
  max_episode_steps: 20
eval_freq: 10000
n_eval_episodes: 10
checkpoint_freq: 20000
vec_env: dummy
