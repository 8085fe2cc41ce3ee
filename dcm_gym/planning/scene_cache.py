"""On-disk cache of prepared scenes: rest VRPs (36), wrench polytopes and g(V_ini).

Preparing a scene (:func:`dcm_gym.envs.sources.prepared`) solves the rest VRPs (36), builds
every stance's wrench polytope (the double description of the cost model (38)) and evaluates
g at the rest VRPs. The results are plain arrays, so they are stored per scene in one ``.npz``
file (``numpy.savez``, loaded with ``allow_pickle=False``: no code is ever unpickled) and read
back by later processes, vector-env workers and training runs.

Location: ``$DCM_GYM_CACHE_DIR`` if set, else the per-user cache folder
(``platformdirs.user_cache_dir("dcm_gym")`` when platformdirs is installed, else the same
rule by hand: ``$XDG_CACHE_HOME`` or ``~/.cache`` on Linux, ``~/Library/Caches`` on macOS,
``%LOCALAPPDATA%`` on Windows), subfolder ``scenes``. ``DCM_GYM_DISK_CACHE=0`` (or ``off``,
``false``, ``no``) disables it.

Key: a SHA-256 of the scene's physical content (robot, interpolation, duration bounds,
stances with every contact's data, waypoint map), the package version, :data:`FORMAT`
(raised whenever the stored quantities change meaning) and the source code of the modules
that compute them (:func:`code_digest`), so results of an older or edited algorithm are never
served. Scene names, descriptions and obstacles do not enter:
they do not change the prepared arrays.

Robustness: a file that cannot be read, or whose arrays do not fit the scene, is ignored and
rebuilt; writes go to a temporary file renamed into place, so concurrent workers never read
half a file; a folder that cannot be written disables nothing but the write.
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np

__all__ = ["FORMAT", "ENV_DIR", "ENV_SWITCH", "cache_dir", "content_key", "load", "save"]

#: Version of the stored layout and meaning; part of every key.
FORMAT = 1
#: Environment variable naming the cache folder.
ENV_DIR = "DCM_GYM_CACHE_DIR"
#: Environment variable that disables the disk cache when ``0``, ``off``, ``false`` or ``no``.
ENV_SWITCH = "DCM_GYM_DISK_CACHE"

_OFF = ("0", "off", "false", "no")


def _user_cache_root() -> Path:
    try:
        import platformdirs
    except ImportError:
        platformdirs = None
    if platformdirs is not None:
        return Path(platformdirs.user_cache_dir("dcm_gym"))
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "dcm_gym"
    if os.name == "nt":
        base = os.environ.get("LOCALAPPDATA") or str(Path.home() / "AppData" / "Local")
        return Path(base) / "dcm_gym" / "Cache"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "dcm_gym"


def cache_dir() -> Path | None:
    """The folder of the scene files, or None when the disk cache is disabled."""
    if os.environ.get(ENV_SWITCH, "").strip().lower() in _OFF:
        return None
    override = os.environ.get(ENV_DIR, "").strip()
    root = Path(override).expanduser() if override else _user_cache_root()
    return root / "scenes"


def _version() -> str:
    from dcm_gym import __version__

    return str(__version__)


#: Modules whose code computes the stored arrays: their source is part of every key, so an
#: edited algorithm (a development checkout, a patched install) never reads older results.
_CODE_MODULES = (
    "dcm_gym.contacts",
    "dcm_gym.hulls",
    "dcm_gym.planning.rest",
    "dcm_gym.planning.rest_problem",
    "dcm_gym.planning.rest_qp",
    "dcm_gym.planning.costmodel",
    "dcm_gym.planning.initial",
)
_CODE_DIGEST: list[str] = []


def code_digest() -> str:
    """SHA-256 (hex) of the source files of :data:`_CODE_MODULES` (computed once)."""
    if not _CODE_DIGEST:
        import importlib.util

        digest = hashlib.sha256()
        for name in _CODE_MODULES:
            spec = importlib.util.find_spec(name)
            origin = Path(spec.origin) if spec is not None and spec.origin else None
            files = [origin]
            if origin is not None and origin.name == "__init__.py":
                files = sorted(origin.parent.glob("*.py"))
            for path in files:
                digest.update(name.encode())
                if path is not None and path.is_file():
                    digest.update(path.name.encode())
                    digest.update(path.read_bytes())
        _CODE_DIGEST.append(digest.hexdigest())
    return _CODE_DIGEST[0]


def content_key(scenario, feasibility) -> str:
    """SHA-256 (hex) of what the prepared arrays depend on, plus version, format and code."""
    digest = hashlib.sha256()

    def put(*parts) -> None:
        for part in parts:
            data = part if isinstance(part, bytes) else repr(part).encode()
            digest.update(len(data).to_bytes(8, "little"))
            digest.update(data)

    robot = scenario.robot
    put(FORMAT, _version(), code_digest(), robot.mass, robot.delta_z, robot.gravity)
    put(sorted((str(k), float(v[0]), float(v[1])) for k, v in robot.reach.items()))
    interp = scenario.interpolation
    coefficients = getattr(interp, "coefficients", None)
    put(type(interp).__name__, getattr(interp, "order", None))
    if coefficients is not None:
        put(np.asarray(coefficients, dtype=float).tobytes())
    put(float(scenario.t_min), float(scenario.t_max))
    put(np.asarray(scenario.waypoint_stances, dtype=np.int64).tobytes())
    put(feasibility.tolerance, feasibility.torque_scale, feasibility.regularization)
    for stance in scenario.stances:
        put(len(stance), stance.key)
    return digest.hexdigest()


def _path(scenario, feasibility) -> Path | None:
    folder = cache_dir()
    if folder is None:
        return None
    return folder / f"{content_key(scenario, feasibility)}.npz"


def load(scenario) -> dict | None:
    """Read a scene's stored preparation and install it in the per-scenario caches.

    On a hit the rest VRPs go to :func:`dcm_gym.planning.rest.remember_rest_vrps` and every
    stored polytope to the scenario's ``WrenchFeasibility`` (so that the cost model is built
    without any double description).

    Returns:
        ``{"start_cost", "start_fractions", "start_n_points"}`` (g at the rest VRPs), or None on
        a miss, a disabled cache or an unreadable or mismatching file.
    """
    from dcm_gym.contacts.polytope import WrenchPolytope
    from dcm_gym.planning.rest import RestVrps, remember_rest_vrps, scenario_feasibility

    feasibility = scenario_feasibility(scenario)
    path = _path(scenario, feasibility)
    if path is None or not path.is_file():
        return None
    count = len(scenario.stances)
    n = int(scenario.n_waypoints)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: np.array(data[name]) for name in data.files}
        vrps = arrays["vrps"].astype(float)
        shapes_ok = (
            vrps.shape == (count, 3)
            and arrays["objective"].shape == (count,)
            and arrays["feasible"].shape == (count,)
            and arrays["evaluations"].shape == (count,)
            and arrays["start_fractions"].shape == (n,)
            and arrays["start_n_points"].shape == (n,)
            and arrays["start_cost"].shape == ()
            and arrays["has_polytope"].shape == (count,)
            and np.all(np.isfinite(vrps))
        )
        if not shapes_ok:
            return None
        polytopes = {}
        for k in np.flatnonzero(arrays["has_polytope"]):
            stance = scenario.stances[int(k)]
            polytopes[int(k)] = WrenchPolytope.from_arrays(
                stance,
                feasibility.robot.weight,
                feasibility.torque_scale,
                arrays[f"reference_{k}"],
                arrays[f"A_{k}"],
                arrays[f"b_{k}"],
                arrays[f"E_{k}"],
                arrays[f"e_{k}"],
            )
        rest = RestVrps(
            vrps=vrps,
            objective=arrays["objective"].astype(float),
            feasible=arrays["feasible"].astype(bool),
            evaluations=arrays["evaluations"].astype(np.int64),
            seconds=float(arrays["seconds"]),
        )
        start = {
            "start_cost": float(arrays["start_cost"]),
            "start_fractions": arrays["start_fractions"].astype(float),
            "start_n_points": arrays["start_n_points"].astype(int),
        }
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile):
        return None
    except Exception as exc:  # noqa: BLE001 - a corrupt file must never stop an episode
        from dcm_gym.errors import DcmGymError

        if isinstance(exc, DcmGymError):
            return None
        raise
    remember_rest_vrps(scenario, rest)
    for k, polytope in polytopes.items():
        feasibility.set_polytope(scenario.stances[k], polytope)
    return start


def save(scenario, start_cost: float, start_fractions, start_n_points) -> Path | None:
    """Store a freshly prepared scene (its rest VRPs and built polytopes must be cached).

    Returns:
        The file written, or None (cache disabled, nothing to store, or the folder is not
        writable).
    """
    from dcm_gym.planning.rest import cached_rest_vrps, scenario_feasibility

    feasibility = scenario_feasibility(scenario)
    path = _path(scenario, feasibility)
    rest = cached_rest_vrps(scenario)
    if path is None or rest is None:
        return None
    arrays: dict[str, np.ndarray] = {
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
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".npz")
        try:
            with os.fdopen(fd, "wb") as handle:
                np.savez(handle, **arrays)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError:
        return None
    return path
