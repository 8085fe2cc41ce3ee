"""Training and evaluation of learned VRP placement (stable-baselines3 PPO / SAC).

- :func:`train`: train from rl-zoo3 YAML (``configs/ppo.yml``, ``configs/sac.yml``) with
  experiment settings (``configs/experiments/*.yml``); saves model, VecNormalize statistics and
  the settings used.
- :func:`load_policy` / :func:`load_shipped_policy`: a trained policy as a g(V) optimizer.
- :func:`run_comparison`: rest VRPs, Nelder-Mead, CMA-ES, the policy and policy + Nelder-Mead
  on ``toro_hemisphere`` and held-out generated scenarios; markdown table and figures.

Importing this package is cheap; torch and stable-baselines3 load on first use.
"""

from __future__ import annotations

from dcm_gym.training.baselines import run_baselines
from dcm_gym.training.config import (
    ENV_ID,
    AgentConfig,
    ExperimentConfig,
    load_agent_config,
    load_experiment_config,
)
from dcm_gym.training.evaluate import METHODS, run_comparison
from dcm_gym.training.policy import (
    PlacementResult,
    TrainedPolicy,
    export_policy,
    load_policy,
    load_shipped_policy,
    shipped_policy_path,
)
from dcm_gym.training.train import TrainingRun, git_commit, train

__all__ = [
    "ENV_ID",
    "METHODS",
    "AgentConfig",
    "ExperimentConfig",
    "PlacementResult",
    "TrainedPolicy",
    "TrainingRun",
    "export_policy",
    "git_commit",
    "load_agent_config",
    "load_experiment_config",
    "load_policy",
    "load_shipped_policy",
    "run_baselines",
    "run_comparison",
    "shipped_policy_path",
    "train",
]
