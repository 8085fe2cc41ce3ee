"""Registration of the Gymnasium ids of dcm_gym, without importing Gymnasium first.

``import dcm_gym`` calls :func:`register_when_gymnasium_loads`: when Gymnasium is already
imported the ids are registered at once; otherwise a one-shot import hook (a finder at the
front of :data:`sys.meta_path`) wraps Gymnasium's loader, so that the ids are registered right
after ``gymnasium`` finishes importing, whenever and however that happens (``import gymnasium
as gym``, ``from gymnasium import spaces``, a spawned worker that imports dcm_gym first), and
the hook then takes itself out. ``import dcm_gym`` (and so ``import dcm_gym.dcm``) therefore
never loads Gymnasium, and works where Gymnasium is not installed at all.

Gymnasium 1.x has no plugin entry points for third-party ids, hence the hook. This module
imports nothing heavy; :mod:`dcm_gym.envs.registration` re-exports its public names and holds
the entry point.
"""

from __future__ import annotations

import sys
import threading
import warnings

__all__ = ["ENV_IDS", "ONE_STEP_KWARGS", "register_envs", "register_when_gymnasium_loads"]

#: Every environment id registered by ``import dcm_gym``.
ENV_IDS = ("dcm_gym/VrpPlacement-v0", "dcm_gym/VrpPlacementOneStep-v0")

#: Keyword arguments of ``dcm_gym/VrpPlacementOneStep-v0`` (the shipped policy's
#: ``env_kwargs`` in ``dcm_gym/policies/vrp_placement/config.yml``, less its episode length).
ONE_STEP_KWARGS = {"scenario": "training", "n_scenarios": 150, "max_step": 0.3}

_ENTRY_POINT = "dcm_gym.envs.registration:make_vrp_placement"
_GYMNASIUM = "gymnasium"


def register_envs() -> None:
    """Register every dcm_gym environment id once (idempotent); imports Gymnasium."""
    from gymnasium.envs.registration import register, registry

    if "dcm_gym/VrpPlacement-v0" not in registry:
        register(id="dcm_gym/VrpPlacement-v0", entry_point=_ENTRY_POINT, max_episode_steps=20)
    if "dcm_gym/VrpPlacementOneStep-v0" not in registry:
        register(
            id="dcm_gym/VrpPlacementOneStep-v0",
            entry_point=_ENTRY_POINT,
            max_episode_steps=1,
            kwargs=dict(ONE_STEP_KWARGS),
        )


def register_when_gymnasium_loads() -> None:
    """Register the ids now if Gymnasium is imported, else right after it is imported."""
    if sys.modules.get(_GYMNASIUM) is not None:  # None: marked unimportable
        register_envs()
    else:
        _install_hook()


def _is_hook(finder: object) -> bool:
    # by attribute, not class, so that a reloaded copy of this module sees earlier hooks
    return getattr(finder, "_dcm_gym_registration_hook", False) is True


def _install_hook() -> None:
    if not any(_is_hook(finder) for finder in sys.meta_path):
        sys.meta_path.insert(0, _GymnasiumHook())


def _remove_hooks() -> None:
    sys.meta_path[:] = [finder for finder in sys.meta_path if not _is_hook(finder)]


def _register_after_import() -> None:
    try:
        register_envs()
    except Exception as error:  # never break ``import gymnasium`` itself
        warnings.warn(
            f"dcm_gym could not register its Gymnasium environments ({error!r}); "
            "call dcm_gym.envs.register_envs() to retry",
            RuntimeWarning,
            stacklevel=3,
        )


class _GymnasiumHook:
    """Meta-path finder that hands out Gymnasium's own spec with a registering loader.

    It finds nothing itself: it asks the finders behind it (skipping itself, and guarded
    against a finder that asks back), so the module, its ``__spec__`` and ``__loader__`` are
    Gymnasium's own. It stays in place through mere look-ups (``importlib.util.find_spec``)
    and leaves when the import itself runs.
    """

    _dcm_gym_registration_hook = True

    def __init__(self) -> None:
        self._busy = threading.local()

    def find_spec(self, fullname, path=None, target=None):
        if fullname != _GYMNASIUM or getattr(self._busy, "active", False):
            return None
        self._busy.active = True
        try:
            spec = None
            for finder in list(sys.meta_path):
                find = getattr(finder, "find_spec", None)
                if _is_hook(finder) or find is None:
                    continue
                spec = find(fullname, path, target)
                if spec is not None:
                    break
        finally:
            self._busy.active = False
        if spec is None or not hasattr(spec.loader, "exec_module"):
            return None  # not installed (or an unusual loader): the import proceeds as usual
        spec.loader = _RegisteringLoader(spec.loader)
        return spec


class _RegisteringLoader:
    """Gymnasium's loader, plus registration of the dcm_gym ids once the module has run."""

    def __init__(self, loader) -> None:
        self._loader = loader

    def __getattr__(self, name):
        return getattr(self._loader, name)

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module) -> None:
        _remove_hooks()
        loader = self._loader
        # the module keeps Gymnasium's own loader (resources, source, pickling by reference)
        module.__loader__ = loader
        spec = getattr(module, "__spec__", None)
        if spec is not None and spec.loader is self:
            spec.loader = loader
        try:
            loader.exec_module(module)
        except BaseException:
            _install_hook()  # the import failed; a later one may still succeed
            raise
        _register_after_import()
