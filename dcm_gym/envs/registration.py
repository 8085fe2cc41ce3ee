"""Registration of the Gymnasium environments (imported by ``import dcm_gym``)."""

from __future__ import annotations

import gymnasium as gym

__all__ = ["register_envs"]

ENV_IDS = ("dcm_gym/VrpPlacement-v0",)


def register_envs() -> None:
    """Register every dcm_gym environment id once (idempotent)."""
    if "dcm_gym/VrpPlacement-v0" in gym.registry:
        return
    gym.register(
        id="dcm_gym/VrpPlacement-v0",
        entry_point="dcm_gym.envs.vrp_placement:VrpPlacementEnv",
        max_episode_steps=20,
    )
