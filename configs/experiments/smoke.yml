# Tiny settings for smoke tests: one scenario, short episodes, frequent callbacks.
env_kwargs:
  scenario: toro_hemisphere
  max_episode_steps: 5
eval_env_kwargs:
  scenario: toro_hemisphere
  max_episode_steps: 5
eval_freq: 100
n_eval_episodes: 2
checkpoint_freq: 100
vec_env: dummy
