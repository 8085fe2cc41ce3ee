"""What a prepared scene depends on: the key of its disk cache entry.

An entry is valid for exactly one set of inputs (:func:`key_inputs`):

- the scene's canonical content (:func:`scene_content`): robot, interpolation, duration
  bounds, the waypoint map, the feasibility check's settings and every contact of every stance.
  Names, descriptions and obstacles do not enter: they do not change the prepared arrays;
- the source of every dcm_gym module the preparation can run (:func:`module_digests`), found
  from the import graph: the modules :data:`ROOTS` import, transitively within dcm_gym,
  including imports inside functions (nothing to keep by hand: a new helper module is in the
  set as soon as something imports it);
- the versions of the libraries that compute the numbers (:data:`LIBRARIES`), of dcm_gym and
  of the stored layout (:data:`FORMAT`).

The key is the SHA-256 of their canonical JSON, and the JSON itself is stored in the entry, so
a read can check that the file was written for these very inputs.
"""

from __future__ import annotations

import ast
import hashlib
import json
from importlib import metadata
from pathlib import Path

import numpy as np

__all__ = [
    "FORMAT",
    "LIBRARIES",
    "ROOTS",
    "code_digest",
    "content_key",
    "dependencies",
    "key_inputs",
    "library_versions",
    "module_digests",
    "scene_content",
]

#: Version of the stored layout and meaning; part of every key.
FORMAT = 2
#: Modules whose import closure within dcm_gym computes the prepared arrays.
ROOTS = ("dcm_gym.planning.scene",)
#: Distributions whose code computes the prepared arrays (QPs, hulls, linear algebra).
LIBRARIES = ("numpy", "scipy", "piqp")

_PACKAGE = "dcm_gym"
_MEMO: dict[str, object] = {}


def _package_root() -> Path:
    import dcm_gym

    return Path(dcm_gym.__file__).resolve().parent


def _module_file(name: str, root: Path) -> Path | None:
    """The source file of a dcm_gym module or package, or None (not a module of dcm_gym)."""
    parts = name.split(".")
    if parts[0] != _PACKAGE or not all(part.isidentifier() for part in parts):
        return None
    base = root.joinpath(*parts[1:])
    for candidate in (base / "__init__.py", base.with_suffix(".py")):
        if candidate.is_file():
            return candidate
    return None


def _read_source(path: Path) -> bytes:
    """A module's source (a seam for tests that stand for an edited checkout)."""
    return path.read_bytes()


def _imported_names(name: str, path: Path, source: bytes) -> set[str]:
    """Every module name an import statement of the module names, at any depth of the file."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    names: set[str] = set()
    for node in ast.walk(ast.parse(source, filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(parts + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            names.add(module)
            # ``from package import name``: name may be a submodule
            names.update(f"{module}.{alias.name}" for alias in node.names)
    return names


def _closure() -> dict[str, Path]:
    """dcm_gym modules reachable from :data:`ROOTS` through imports, name -> source file."""
    root = _package_root()
    found: dict[str, Path] = {}
    todo = list(ROOTS)
    while todo:
        name = todo.pop()
        if name in found:
            continue
        path = _module_file(name, root)
        if path is None:
            continue
        found[name] = path
        for imported in _imported_names(name, path, _read_source(path)):
            parts = imported.split(".")
            # importing a.b.c runs a and a.b first
            todo.extend(".".join(parts[:i]) for i in range(1, len(parts) + 1))
    return dict(sorted(found.items()))


def dependencies() -> tuple[str, ...]:
    """Names of the dcm_gym modules the prepared arrays depend on (sorted, computed once)."""
    return tuple(module_digests())


def module_digests() -> dict[str, str]:
    """SHA-256 (hex) of the source of every module of :func:`dependencies` (computed once)."""
    if "modules" not in _MEMO:
        _MEMO["modules"] = {
            name: hashlib.sha256(_read_source(path)).hexdigest()
            for name, path in _closure().items()
        }
    return dict(_MEMO["modules"])


def code_digest() -> str:
    """One SHA-256 (hex) over :func:`module_digests`."""
    return hashlib.sha256(json.dumps(module_digests(), sort_keys=True).encode()).hexdigest()


def library_versions() -> dict[str, str]:
    """Installed versions of :data:`LIBRARIES` and of dcm_gym (``"absent"`` when missing)."""
    if "libraries" not in _MEMO:
        versions = {}
        for name in (*LIBRARIES, _PACKAGE):
            try:
                versions[name] = metadata.version(name)
            except metadata.PackageNotFoundError:
                versions[name] = "absent"
        _MEMO["libraries"] = versions
    return dict(_MEMO["libraries"])


def _floats(values) -> list:
    return np.asarray(values, dtype=float).tolist()


def scene_content(scenario, feasibility) -> dict:
    """The scene's canonical content: everything of it the prepared arrays depend on.

    Args:
        scenario: the scenario (stances, waypoint map, robot, interpolation, duration bounds).
        feasibility: its ``WrenchFeasibility`` (tolerance, torque scale, regularization).

    Returns:
        A JSON-able dict of plain numbers, lists and strings (floats exactly, as ``repr``).
    """
    robot = scenario.robot
    interp = scenario.interpolation
    coefficients = getattr(interp, "coefficients", None)
    return {
        "robot": {
            "mass": float(robot.mass),
            "delta_z": float(robot.delta_z),
            "gravity": float(robot.gravity),
            "reach": {str(k): _floats(v) for k, v in sorted(robot.reach.items())},
        },
        "interpolation": {
            "type": type(interp).__name__,
            "order": getattr(interp, "order", None),
            "coefficients": None if coefficients is None else _floats(coefficients),
        },
        "t_min": float(scenario.t_min),
        "t_max": float(scenario.t_max),
        "waypoint_stances": [int(s) for s in scenario.waypoint_stances],
        "feasibility": {
            "tolerance": float(feasibility.tolerance),
            "torque_scale": float(feasibility.torque_scale),
            "regularization": float(feasibility.regularization),
        },
        "stances": [
            [
                {
                    "kind": contact.kind,
                    "position": _floats(contact.position),
                    "rotation": _floats(contact.rotation),
                    "half_extents": (
                        None if contact.half_extents is None else _floats(contact.half_extents)
                    ),
                    "friction": float(contact.friction),
                    "max_normal_force": float(contact.max_normal_force),
                }
                for contact in stance
            ]
            for stance in scenario.stances
        ],
    }


def key_inputs(scenario, feasibility) -> str:
    """Canonical JSON of everything the entry of a scene depends on (stored in the entry)."""
    inputs = {
        "format": FORMAT,
        "scene": scene_content(scenario, feasibility),
        "modules": module_digests(),
        "libraries": library_versions(),
    }
    return json.dumps(inputs, sort_keys=True, separators=(",", ":"), allow_nan=True)


def content_key(scenario, feasibility) -> str:
    """SHA-256 (hex) of :func:`key_inputs`: the name of the scene's entry."""
    return hashlib.sha256(key_inputs(scenario, feasibility).encode()).hexdigest()
