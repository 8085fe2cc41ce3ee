"""The parts of :mod:`dcm_gym.training.evaluate` (the comparison of placement methods on g(V)).

- :mod:`~dcm_gym.training.evaluation.cases`: the methods, the scenarios to evaluate and one
  scenario's evaluation (:func:`~dcm_gym.training.evaluation.cases.evaluate_case`, every
  method through :func:`dcm_gym.planning.place`, g(V) of eq. (38)).
- :mod:`~dcm_gym.training.evaluation.tables`: per-method statistics and the markdown table.
- :mod:`~dcm_gym.training.evaluation.rollouts`: the rollout columns, their statistics and
  table cells.
- :mod:`~dcm_gym.training.evaluation.figures`: the figures and the SB3 Monitor logs.

:func:`dcm_gym.training.evaluate.run_comparison` ties them together; import the public names
from :mod:`dcm_gym.training.evaluate`.
"""
