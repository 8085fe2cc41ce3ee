"""Registration of the Gymnasium environments (``import dcm_gym`` registers them).

- ``dcm_gym/VrpPlacement-v0``: the default setting, 20-step episodes of small steps
  (``max_step`` 0.03 m) on the generator's training split (1,000 scenes).
- ``dcm_gym/VrpPlacementOneStep-v0``: the setting the shipped policy
  (``dcm_gym/policies/vrp_placement``) was trained with, one-step episodes in which the action
  places every waypoint anywhere in its box (``max_step`` 0.3 m = ``region_half_extents``) on
  the first 150 scenes of the training split. Its agents use gamma 0 (``configs/ppo.yml``).

The ids, their settings and :func:`register_envs` live in :mod:`dcm_gym._registration`, which
``import dcm_gym`` uses without importing Gymnasium (the ids are registered when Gymnasium is
imported); this module holds the entry point :func:`make_vrp_placement`.
"""

from __future__ import annotations

from dcm_gym._registration import ENV_IDS, ONE_STEP_KWARGS, register_envs

__all__ = ["ENV_IDS", "ONE_STEP_KWARGS", "make_vrp_placement", "register_envs"]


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
