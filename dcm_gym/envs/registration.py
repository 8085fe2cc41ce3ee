"""Registration of the Gymnasium environments (imported by ``import dcm_gym``).

- ``dcm_gym/VrpPlacement-v0``: the default setting, 20-step episodes of small steps
  (``max_step`` 0.03 m) on the generator's training split (1,000 scenes).
- ``dcm_gym/VrpPlacementOneStep-v0``: the setting the shipped policy
  (``dcm_gym/policies/vrp_placement``) was trained with, one-step episodes in which the action
  places every waypoint anywhere in its box (``max_step`` 0.3 m = ``region_half_extents``) on
  the first 150 scenes of the training split. Its agents use gamma 0 (``configs/ppo.yml``).
"""

from __future__ import annotations

import gymnasium as gym

__all__ = ["ENV_IDS", "ONE_STEP_KWARGS", "make_vrp_placement", "register_envs"]

#: Every environment id registered by ``import dcm_gym``.
ENV_IDS = ("dcm_gym/VrpPlacement-v0", "dcm_gym/VrpPlacementOneStep-v0")

#: Keyword arguments of ``dcm_gym/VrpPlacementOneStep-v0`` (the shipped policy's
#: ``env_kwargs`` in ``dcm_gym/policies/vrp_placement/config.yml``, less its episode length).
ONE_STEP_KWARGS = {"scenario": "training", "n_scenarios": 150, "max_step": 0.3}

_ENTRY_POINT = "dcm_gym.envs.registration:make_vrp_placement"


def make_vrp_placement(**kwargs):
    """Entry point of the registered ids: a :class:`VrpPlacementEnv` with ``kwargs``.

    A function rather than the class, so that ``gymnasium.make`` passes ``render_mode``
    through unchanged: for a class without ``"human"`` among its render modes it would swap in
    ``"rgb_array"`` and add its pygame ``HumanRendering`` wrapper, which fails without pygame;
    here ``render_mode="human"`` reaches the constructor, which refuses it with a clear
    ``InvalidArgumentError``. ``"rgb_array_list"`` gets Gymnasium's ``RenderCollection``.
    """
    from dcm_gym.envs.vrp_placement import VrpPlacementEnv

    if kwargs.get("render_mode") == "rgb_array_list":
        from gymnasium.wrappers import RenderCollection

        return RenderCollection(VrpPlacementEnv(**{**kwargs, "render_mode": "rgb_array"}))
    return VrpPlacementEnv(**kwargs)


def register_envs() -> None:
    """Register every dcm_gym environment id once (idempotent)."""
    if "dcm_gym/VrpPlacement-v0" not in gym.registry:
        gym.register(id="dcm_gym/VrpPlacement-v0", entry_point=_ENTRY_POINT, max_episode_steps=20)
    if "dcm_gym/VrpPlacementOneStep-v0" not in gym.registry:
        gym.register(
            id="dcm_gym/VrpPlacementOneStep-v0",
            entry_point=_ENTRY_POINT,
            max_episode_steps=1,
            kwargs=dict(ONE_STEP_KWARGS),
        )
