"""Prepared scenes: a scenario with its rest VRPs (36), cost model (38) and g at the rest VRPs.

Loading a scenario, finding its rest VRPs (36) and precomputing its cost model (38) take far
longer than one evaluation of g, so :func:`prepared` keeps them in a process-wide LRU cache
keyed by the scenario's identity, above the per-user disk cache of
:mod:`dcm_gym.planning.scene_cache`. Planning, the placement methods, the environment, the
policy, evaluation and the simulation all take their scenes from here.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dcm_gym.errors import InvalidArgumentError

__all__ = [
    "PreparedScenario",
    "clear_cache",
    "constant",
    "prepare",
    "prepared",
    "rekeyed",
    "scenario_key",
]

#: Prepared scenes kept in memory: the whole default pool of 1000 generated scenes (about
#: 0.5 MB each, mostly the cost model's point data; larger pools fall back to the disk cache).
_CACHE_SIZE = 1024
_CACHE: OrderedDict[str, PreparedScenario] = OrderedDict()


@dataclass(frozen=True)
class PreparedScenario:
    """A scenario with everything the environment reuses across episodes.

    Attributes:
        key: cache key (scenario name, file path or generator split and seed).
        scenario: the :class:`dcm_gym.scenarios.Scenario`.
        cost_model: :class:`dcm_gym.planning.CostModel` of g(V) (38) for the scenario.
        rest: (n, 3) rest VRP of each waypoint's stance (36), i.e. the starting waypoints.
        start_cost: g of ``rest``.
        start_fractions: (n,) per-waypoint feasible fractions at ``rest``.
        start_n_points: (n,) hull points per waypoint at ``rest``.
    """

    key: str
    scenario: object
    cost_model: object
    rest: np.ndarray
    start_cost: float
    start_fractions: np.ndarray
    start_n_points: np.ndarray


def prepared(key: str, build: Callable[[], object]) -> PreparedScenario:
    """Return the cached preparation of a scenario, building it on first use.

    Two levels: a process-wide LRU of :data:`_CACHE_SIZE` entries (the whole default pool),
    then the per-user disk cache of :mod:`dcm_gym.planning.scene_cache` (rest VRPs (36), wrench
    polytopes and g at the rest VRPs, keyed by the scene's content and the package version;
    ``DCM_GYM_CACHE_DIR`` moves it, ``DCM_GYM_DISK_CACHE=0`` disables it). A miss on both
    prepares the scene (about 10 ms, benchmarks/RESULTS.md) and writes it to disk.

    Args:
        key: identity of the scenario (same key, same scenario).
        build: zero-argument callable returning the scenario (called only on a cache miss).

    Returns:
        The :class:`PreparedScenario`.
    """
    entry = _CACHE.get(key)
    if entry is not None:
        _CACHE.move_to_end(key)
        return entry
    from dcm_gym import planning
    from dcm_gym.planning import scene_cache

    scenario = build()
    stored = scene_cache.load(scenario)  # installs rest VRPs and polytopes on a hit
    cost_model = planning.cost_model(scenario)  # shared with planning.cost / the optimizers
    rest = np.array(planning.initial_waypoints(scenario), dtype=float)
    rest.setflags(write=False)
    if stored is None:
        breakdown = cost_model.evaluate(rest)
        stored = {
            "start_cost": float(breakdown.cost),
            "start_fractions": np.array(breakdown.feasible_fractions, dtype=float),
            "start_n_points": np.array(breakdown.n_points, dtype=int),
        }
        scene_cache.save(scenario, **stored)
    fractions = np.array(stored["start_fractions"], dtype=float)
    fractions.setflags(write=False)
    n_points = np.array(stored["start_n_points"], dtype=int)
    n_points.setflags(write=False)
    entry = PreparedScenario(
        key=key,
        scenario=scenario,
        cost_model=cost_model,
        rest=rest,
        start_cost=float(stored["start_cost"]),
        start_fractions=fractions,
        start_n_points=n_points,
    )
    _CACHE[key] = entry
    if len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return entry


def clear_cache() -> None:
    """Forget every prepared scenario (frees memory; the next episodes rebuild them)."""
    _CACHE.clear()


def scenario_key(scenario: object) -> str:
    """Cache key of a Scenario object (its identity; the cache keeps it alive)."""
    return f"object:{id(scenario)}:{getattr(scenario, 'name', '')}"


class _Constant:
    """Picklable zero-argument builder returning a fixed scenario (no lambda: envs pickle)."""

    def __init__(self, value: object) -> None:
        self.value = value

    def __call__(self) -> object:
        return self.value


def constant(value: object) -> Callable[[], object]:
    """A picklable zero-argument builder that returns ``value`` (for :func:`prepared`)."""
    return _Constant(value)


def rekeyed(key: str, build: Callable[[], object]) -> str:
    """The cache key of a draw after unpickling: object keys follow the (new) object's id.

    Keys of Scenario objects are their ``id`` (see :func:`scenario_key`), which a pickled and
    unpickled copy does not share; names, paths and generator seeds keep their keys.
    """
    if key.startswith("object:"):
        return scenario_key(build())
    return key


def prepare(scene: object) -> PreparedScenario:
    """The prepared form of one scene, from the cache.

    Args:
        scene: a :class:`PreparedScenario` (returned unchanged) or a
            :class:`dcm_gym.scenarios.Scenario`. Names and files are loaded one layer up:
            ``dcm_gym.scenarios.load(name)`` (planning does not import the scenario package).

    Raises:
        InvalidArgumentError: anything else (a name says how to load it).
    """
    if isinstance(scene, PreparedScenario):
        return scene
    if hasattr(scene, "waypoint_stances") and hasattr(scene, "stances"):
        return prepared(scenario_key(scene), constant(scene))
    if isinstance(scene, str):
        raise InvalidArgumentError(
            f"scene: got the name {scene!r}; pass dcm_gym.scenarios.load({scene!r}) (a Scenario)"
        )
    raise InvalidArgumentError(
        f"scene: expected a Scenario or a PreparedScenario, got {type(scene).__name__}"
    )
