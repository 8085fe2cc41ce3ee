"""Gymnasium environments of dcm_gym (registered on ``import dcm_gym``).

- ``dcm_gym/VrpPlacement-v0``: :class:`VrpPlacementEnv`, place the VRP waypoints of a
  multi-contact motion to minimise g(V) of eq. (38).
- ``dcm_gym/VrpPlacementOneStep-v0``: the same with the shipped policy's settings (one-step
  episodes, ``max_step`` 0.3 m, 150 training scenes).

:func:`build_observation` is the environment's observation of any waypoints in a scene;
:func:`prepare_scenario` gives the scene (rest VRPs (36), cost model (38)) it needs.
"""

from __future__ import annotations

from dcm_gym.envs.observation import ObservationLayout, build_observation
from dcm_gym.envs.registration import ENV_IDS, ONE_STEP_KWARGS, register_envs
from dcm_gym.envs.sources import PreparedScenario, prepare_scenario
from dcm_gym.envs.threads import limit_worker_threads
from dcm_gym.envs.vrp_placement import VrpPlacementEnv

__all__ = [
    "ENV_IDS",
    "ONE_STEP_KWARGS",
    "ObservationLayout",
    "PreparedScenario",
    "VrpPlacementEnv",
    "build_observation",
    "limit_worker_threads",
    "prepare_scenario",
    "register_envs",
]
