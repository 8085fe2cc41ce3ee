"""Gymnasium environments of dcm_gym (registered on ``import dcm_gym``).

- ``dcm_gym/VrpPlacement-v0``: :class:`VrpPlacementEnv`, place the VRP waypoints of a
  multi-contact motion to minimise g(V) of eq. (38).
"""

from __future__ import annotations

from dcm_gym.envs.registration import ENV_IDS, register_envs
from dcm_gym.envs.vrp_placement import VrpPlacementEnv

__all__ = ["ENV_IDS", "VrpPlacementEnv", "register_envs"]
