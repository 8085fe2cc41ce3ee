"""On-disk cache of prepared scenes: rest VRPs (36), wrench polytopes and g(V_ini).

Preparing a scene (:func:`dcm_gym.planning.scene.prepared`) solves the rest VRPs (36), builds
every stance's wrench polytope (the double description of the cost model (38)) and evaluates
g at the rest VRPs. The results are plain arrays, so they are stored per scene in one ``.npz``
file and read back by later processes, vector-env workers and training runs.

Location: ``$DCM_GYM_CACHE_DIR`` if set, else the per-user cache folder
(``platformdirs.user_cache_dir("dcm_gym")`` when platformdirs is installed, else the same
rule by hand: ``$XDG_CACHE_HOME`` or ``~/.cache`` on Linux, ``~/Library/Caches`` on macOS,
``%LOCALAPPDATA%`` on Windows), subfolder ``scenes``. ``DCM_GYM_DISK_CACHE=0`` (or ``off``,
``false``, ``no``) disables it. ``dcm-gym cache info`` and ``dcm-gym cache clear`` show and
empty it.

Key (:mod:`~dcm_gym.planning.scene_cache.inputs`): a SHA-256 of the scene's canonical content,
the source of every dcm_gym module the preparation imports (found from the import graph),
the versions of numpy, scipy, piqp and dcm_gym and :data:`FORMAT`, so results of another
scene, an edited algorithm or another library are never served.

Verification (:mod:`~dcm_gym.planning.scene_cache.entry`): each entry stores these inputs
and a checksum of its arrays; a read accepts only an uncompressed archive of plain arrays,
checks the inputs, the checksum and every array's dtype, shape, finiteness and range
(``start_fractions`` in [0, 1], ``start_cost`` their sum ``sum(1 - fractions)`` in [0, n]).
A file that fails any check is removed, rebuilt and rewritten, with a ``RuntimeWarning``
naming it. Writes go to a temporary file renamed into place, so concurrent workers never read
half a file; a folder that cannot be written disables nothing but the write.

Size (:mod:`~dcm_gym.planning.scene_cache.store`): at most ``$DCM_GYM_CACHE_MAX_MB`` MB
(default 500) of entries; after each write the least recently used entries (a hit touches
its file) are evicted, and temporary files older than 10 minutes (killed writes) removed.
"""

from __future__ import annotations

import hashlib
import warnings
from pathlib import Path

import numpy as np

from dcm_gym.errors import DcmGymError
from dcm_gym.planning.scene_cache.entry import EntryError, check_arrays, read_arrays, write_arrays
from dcm_gym.planning.scene_cache.inputs import (
    FORMAT,
    code_digest,
    content_key,
    dependencies,
    key_inputs,
    module_digests,
)
from dcm_gym.planning.scene_cache.location import (
    DEFAULT_MAX_MB,
    ENV_DIR,
    ENV_MAX_MB,
    ENV_SWITCH,
    cache_dir,
    cache_location,
    max_bytes,
)
from dcm_gym.planning.scene_cache.store import CacheInfo, clear, entries, info, prune, touch

__all__ = [
    "FORMAT",
    "DEFAULT_MAX_MB",
    "ENV_DIR",
    "ENV_MAX_MB",
    "ENV_SWITCH",
    "CacheInfo",
    "cache_dir",
    "cache_location",
    "clear",
    "code_digest",
    "content_key",
    "dependencies",
    "entries",
    "info",
    "key_inputs",
    "load",
    "max_bytes",
    "module_digests",
    "save",
]


def _path(scenario, feasibility) -> tuple[Path, str] | None:
    folder = cache_dir()
    if folder is None:
        return None
    inputs = key_inputs(scenario, feasibility)
    return folder / f"{hashlib.sha256(inputs.encode()).hexdigest()}.npz", inputs


def _discard(path: Path, reason: str) -> None:
    warnings.warn(f"scene cache: {path}: {reason}; rebuilding it", RuntimeWarning, stacklevel=4)
    try:
        path.unlink()
    except OSError:  # already replaced by another worker, or a read-only folder
        pass


def load(scenario) -> dict | None:
    """Read a scene's stored preparation, verify it and install it in the per-scenario caches.

    On a hit the rest VRPs go to :func:`dcm_gym.planning.rest.remember_rest_vrps` and every
    stored polytope to the scenario's ``WrenchFeasibility`` (so that the cost model is built
    without any double description), and the file is touched (kept longest by eviction).

    Returns:
        ``{"start_cost", "start_fractions", "start_n_points"}`` (g at the rest VRPs), or None on
        a miss, a disabled cache or a file that fails a check (then removed, with a warning).
    """
    from dcm_gym.contacts.polytope import WrenchPolytope
    from dcm_gym.planning.rest import RestVrps, remember_rest_vrps, scenario_feasibility

    feasibility = scenario_feasibility(scenario)
    located = _path(scenario, feasibility)
    if located is None:
        return None
    path, inputs = located
    try:
        arrays = read_arrays(path)
        check_arrays(arrays, inputs, len(scenario.stances), int(scenario.n_waypoints))
        polytopes = {
            int(k): WrenchPolytope.from_arrays(
                scenario.stances[int(k)],
                feasibility.robot.weight,
                feasibility.torque_scale,
                *(arrays[f"{name}_{k}"] for name in ("reference", "A", "b", "E", "e")),
            )
            for k in np.flatnonzero(arrays["has_polytope"])
        }
    except FileNotFoundError:
        return None
    except (EntryError, DcmGymError) as exc:
        _discard(path, str(exc))
        return None
    rest = RestVrps(
        vrps=arrays["vrps"],
        objective=arrays["objective"],
        feasible=arrays["feasible"],
        evaluations=arrays["evaluations"],
        seconds=float(arrays["seconds"]),
    )
    remember_rest_vrps(scenario, rest)
    for k, polytope in polytopes.items():
        feasibility.set_polytope(scenario.stances[k], polytope)
    touch(path)
    return {
        "start_cost": float(arrays["start_cost"]),
        "start_fractions": arrays["start_fractions"],
        "start_n_points": arrays["start_n_points"],
    }


def save(scenario, start_cost: float, start_fractions, start_n_points) -> Path | None:
    """Store a freshly prepared scene (its rest VRPs and built polytopes must be cached).

    Then prunes the folder to the size bound (:func:`~dcm_gym.planning.scene_cache.store.prune`).

    Returns:
        The file written, or None (cache disabled, nothing to store, the folder is not
        writable, or the bound left no room for it).

    Raises:
        InvalidArgumentError: a bad ``DCM_GYM_CACHE_MAX_MB``.
    """
    from dcm_gym.planning.rest import cached_rest_vrps, scenario_feasibility

    feasibility = scenario_feasibility(scenario)
    located = _path(scenario, feasibility)
    rest = cached_rest_vrps(scenario)
    if located is None or rest is None:
        return None
    max_bytes()  # a bad bound is reported before anything is written
    path, inputs = located
    arrays: dict[str, np.ndarray] = {
        "inputs": np.asarray(inputs),
        "vrps": np.asarray(rest.vrps, dtype=float),
        "objective": np.asarray(rest.objective, dtype=float),
        "feasible": np.asarray(rest.feasible, dtype=bool),
        "evaluations": np.asarray(rest.evaluations, dtype=np.int64),
        "seconds": np.asarray(float(rest.seconds)),
        "start_cost": np.asarray(float(start_cost)),
        "start_fractions": np.asarray(start_fractions, dtype=float),
        "start_n_points": np.asarray(start_n_points, dtype=np.int64),
    }
    has = np.zeros(len(scenario.stances), dtype=bool)
    for k, stance in enumerate(scenario.stances):
        polytope = feasibility.cached_polytope(stance)
        if polytope is None:
            continue
        has[k] = True
        arrays[f"reference_{k}"] = np.asarray(polytope.reference, dtype=float)
        arrays[f"A_{k}"] = np.asarray(polytope.A, dtype=float)
        arrays[f"b_{k}"] = np.asarray(polytope.b, dtype=float)
        arrays[f"E_{k}"] = np.asarray(polytope.E, dtype=float)
        arrays[f"e_{k}"] = np.asarray(polytope.e, dtype=float)
    arrays["has_polytope"] = has
    try:
        write_arrays(path, arrays)
    except OSError:
        return None
    removed = prune(path.parent)
    return None if path in removed else path
