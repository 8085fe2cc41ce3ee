"""Trained VRP placement policies shipped with dcm_gym.

Load the default one with :func:`dcm_gym.training.load_shipped_policy`. Each sub-folder holds
``model.zip`` (SB3), ``vecnormalize.pkl`` (observation statistics), ``config.yml`` (algo, seed,
commit, budget, hyperparameters, env settings, the exact ``dcm-gym train`` command) and the
Monitor logs of its training run.
"""
