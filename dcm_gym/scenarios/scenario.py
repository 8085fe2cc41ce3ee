"""Scenario records and their YAML schema.

A scenario is everything the VRP placement problem of Section V needs besides the VRPs
themselves: the robot model, the contacts, the sequence of stances ``(sigma_i)``, which stance
each VRP waypoint belongs to, the VRP interpolation function ``f`` of eq. (12) and the bounds
``[t_min, t_max]`` of the transition-phase durations used for the hulls of Section IV.

YAML schema (every length in m, every mass in kg, every duration in s)::

    name: toro_hemisphere            # optional, defaults to the file stem
    description: free text           # optional
    robot:
      mass: 76.0                     # > 0
      delta_z: 0.9                   # CoM height above the contacts, > 0 (b = sqrt(dz/g))
      gravity: 9.81                  # optional, > 0
      reach:                         # optional, kind -> [min, max] CoM-to-contact distance
        foot: [0.55, 1.15]
        hand: [0.2, 0.9]
    interpolation: 5                 # smoothstep order 1/3/5/7, or {order: 5},
                                     # or {coefficients: [...]} (polynomial s(tau), low to high)
    t_min: 0.1                       # optional, duration bounds of eq. (29)-(31)
    t_max: 10.0
    contacts:                        # name -> contact
      c1:
        kind: foot                   # foot | hand
        position: [0.0, -0.1, 0.0]   # contact point, world frame
        normal: [0, 0, 1]            # either normal (x axis chosen from world x) ...
        rotation: [[...], ...]       # ... or the full 3x3 contact frame (z = normal)
        yaw: 0.0                     # optional with normal: heading of the x axis, rad
        half_extents: [0.11, 0.05]   # optional; absent or null means a point contact
        friction: 0.7                # optional, >= 0
        max_normal_force: 1500.0     # optional, > 0 (default unbounded)
    stances:                         # list of lists of contact names (sigma_1 ... sigma_k)
      - [c1, c2]
    waypoint_stances: [0, 0, 1]      # stance index of each VRP waypoint, non-decreasing,
                                     # starting at 0, ending at k-1, no stance skipped
    obstacles:                       # optional, for plotting only
      - {type: hemisphere, center: [0.33, -0.1, 0.0], radius: 0.15}
      - {type: box, center: [...], half_extents: [...]}

Errors name the field, for example ``toro.yaml: contacts.c3.friction: must be >= 0``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from dcm_gym.errors import DcmGymError, ScenarioError

__all__ = [
    "Scenario",
    "scenario_from_dict",
    "scenario_from_yaml",
    "scenario_to_dict",
    "contact_frame",
    "CONTACT_KINDS",
    "OBSTACLE_TYPES",
]

CONTACT_KINDS = ("foot", "hand")
OBSTACLE_TYPES = ("hemisphere", "box", "sphere")
_SMOOTHSTEP_ORDERS = (1, 3, 5, 7)


@dataclass(frozen=True, eq=False)
class Scenario:
    """One VRP placement problem: stances, robot, interpolation and duration bounds.

    Attributes:
        name: scenario name (file stem for shipped scenarios, ``random-<seed>`` for generated).
        stances: the stance sequence ``(sigma_i)`` of Section V, ``list[Stance]``.
        waypoint_stances: stance index of every VRP waypoint, int array (n,) (paper:
            ``[0, 0, 1, 1, 2, 3, 3]``).
        robot: the ``RobotModel`` (mass, CoM height, reach limits).
        interpolation: VRP interpolation ``f`` of eq. (12) (``Smoothstep`` or
            ``PolynomialInterpolation``).
        t_min: lower bound of the transition-phase durations, s.
        t_max: upper bound of the transition-phase durations, s.
        obstacles: obstacle descriptions for plotting (dicts with ``type`` and geometry).
        description: free text.
        contacts: name -> ``Contact``, every contact used by a stance.
        stance_names: contact names of each stance, same order as ``stances``.
        seed: generator seed for generated scenarios, else ``None``.
        source: file the scenario was read from, else ``None``.
    """

    name: str
    stances: list
    waypoint_stances: np.ndarray
    robot: Any
    interpolation: Any
    t_min: float = 0.1
    t_max: float = 10.0
    obstacles: list = field(default_factory=list)
    description: str = ""
    contacts: dict = field(default_factory=dict)
    stance_names: list = field(default_factory=list)
    seed: int | None = None
    source: str | None = None

    @property
    def n_waypoints(self) -> int:
        """Number n of VRP waypoints (rows of V)."""
        return int(self.waypoint_stances.shape[0])

    @property
    def n_stances(self) -> int:
        """Number of stances in the sequence."""
        return len(self.stances)

    @property
    def b(self) -> float:
        """Time constant ``b = sqrt(delta_z / g)`` of the robot, s."""
        return float(self.robot.b)

    def waypoint_stance(self, i: int):
        """Stance of VRP waypoint ``i`` (0-based)."""
        return self.stances[int(self.waypoint_stances[i])]

    def __repr__(self) -> str:
        return (
            f"Scenario(name={self.name!r}, n_stances={self.n_stances}, "
            f"n_waypoints={self.n_waypoints}, waypoint_stances={self.waypoint_stances.tolist()})"
        )


# --------------------------------------------------------------------------- helpers


def contact_frame(normal, yaw: float = 0.0) -> np.ndarray:
    """Contact frame with z along ``normal`` and x along the heading ``yaw``.

    The x axis is the world direction ``(cos yaw, sin yaw, 0)`` projected onto the contact
    plane; when that projection vanishes (a wall facing the heading), world z projected onto
    the plane is used instead.

    Args:
        normal: surface normal in the world frame, (3,), nonzero.
        yaw: heading of the contact x axis about world z, rad.

    Returns:
        Rotation matrix (3, 3) whose columns are the contact x, y, z axes in the world frame.

    Raises:
        ScenarioError: the normal is zero or not finite.
    """
    n = np.asarray(normal, dtype=np.float64).reshape(-1)
    if n.shape != (3,) or not np.all(np.isfinite(n)):
        raise ScenarioError(f"normal: expected 3 finite numbers, got {normal!r}")
    norm = np.linalg.norm(n)
    if norm < 1e-9:
        raise ScenarioError("normal: must be nonzero")
    z = n / norm
    heading = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    x = heading - z * (heading @ z)
    if np.linalg.norm(x) < 1e-6:
        up = np.array([0.0, 0.0, 1.0])
        x = up - z * (up @ z)
    x /= np.linalg.norm(x)
    x -= z * (x @ z)  # second Gram-Schmidt pass: the first loses digits when x is short
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


class _Reader:
    """Reads one mapping, turning every problem into a ScenarioError naming the field."""

    def __init__(self, where: str):
        self.where = where

    def fail(self, path: str, message: str) -> ScenarioError:
        return ScenarioError(f"{self.where}: {path}: {message}")

    def mapping(self, path: str, value) -> Mapping:
        if not isinstance(value, Mapping):
            raise self.fail(path, f"expected a mapping, got {type(value).__name__}")
        return value

    def number(self, path: str, value, *, low=None, low_open=False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(path, f"expected a number, got {value!r}")
        number = float(value)
        if not math.isfinite(number):
            raise self.fail(path, f"must be finite, got {value!r}")
        if low is not None and (number <= low if low_open else number < low):
            raise self.fail(path, f"must be {'>' if low_open else '>='} {low}, got {number}")
        return number

    def vector(self, path: str, value, length: int) -> np.ndarray:
        if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != length:
            raise self.fail(path, f"expected a list of {length} numbers, got {value!r}")
        return np.array([self.number(f"{path}[{k}]", v) for k, v in enumerate(value)])

    def matrix(self, path: str, value) -> np.ndarray:
        if not isinstance(value, Sequence) or len(value) != 3:
            raise self.fail(path, f"expected a 3x3 list of lists, got {value!r}")
        return np.array([self.vector(f"{path}[{r}]", row, 3) for r, row in enumerate(value)])


def _build_interpolation(reader: _Reader, value):
    from dcm_gym.dcm import PolynomialInterpolation, Smoothstep

    if isinstance(value, Mapping):
        if "coefficients" in value:
            coefficients = value["coefficients"]
            if not isinstance(coefficients, Sequence) or len(coefficients) < 2:
                raise reader.fail("interpolation.coefficients", "expected a list of numbers")
            numbers = [
                reader.number(f"interpolation.coefficients[{k}]", c)
                for k, c in enumerate(coefficients)
            ]
            try:
                return PolynomialInterpolation(numbers)
            except (ValueError, DcmGymError) as exc:
                raise reader.fail("interpolation.coefficients", str(exc)) from None
        if "order" not in value:
            raise reader.fail("interpolation", "expected 'order' or 'coefficients'")
        value = value["order"]
        path = "interpolation.order"
    else:
        path = "interpolation"
    if isinstance(value, bool) or not isinstance(value, int) or value not in _SMOOTHSTEP_ORDERS:
        raise reader.fail(path, f"smoothstep order must be one of {_SMOOTHSTEP_ORDERS}")
    return Smoothstep(int(value))


def _build_robot(reader: _Reader, value):
    from dcm_gym.contacts import RobotModel

    robot = reader.mapping("robot", value)
    unknown = set(robot) - {"mass", "delta_z", "gravity", "reach"}
    if unknown:
        raise reader.fail(f"robot.{sorted(unknown)[0]}", "unknown field")
    for key in ("mass", "delta_z"):
        if key not in robot:
            raise reader.fail(f"robot.{key}", "missing")
    kwargs: dict[str, Any] = {
        "mass": reader.number("robot.mass", robot["mass"], low=0.0, low_open=True),
        "delta_z": reader.number("robot.delta_z", robot["delta_z"], low=0.0, low_open=True),
    }
    if "gravity" in robot:
        kwargs["gravity"] = reader.number("robot.gravity", robot["gravity"], low=0, low_open=True)
    if "reach" in robot:
        reach_in = reader.mapping("robot.reach", robot["reach"])
        reach = {}
        for kind, bounds in reach_in.items():
            path = f"robot.reach.{kind}"
            if kind not in CONTACT_KINDS:
                raise reader.fail(path, f"kind must be one of {CONTACT_KINDS}")
            low, high = reader.vector(path, bounds, 2)
            if low < 0 or high <= low:
                raise reader.fail(path, f"need 0 <= min < max, got {[low, high]}")
            reach[kind] = (float(low), float(high))
        kwargs["reach"] = reach
    try:
        return RobotModel(**kwargs)
    except (ValueError, DcmGymError) as exc:
        raise reader.fail("robot", str(exc)) from None


_CONTACT_FIELDS = {
    "kind",
    "position",
    "normal",
    "rotation",
    "yaw",
    "half_extents",
    "friction",
    "max_normal_force",
}


def _build_contact(reader: _Reader, name: str, value):
    from dcm_gym.contacts import Contact

    path = f"contacts.{name}"
    spec = reader.mapping(path, value)
    unknown = set(spec) - _CONTACT_FIELDS
    if unknown:
        raise reader.fail(f"{path}.{sorted(unknown)[0]}", "unknown field")
    kind = spec.get("kind", "foot")
    if kind not in CONTACT_KINDS:
        raise reader.fail(f"{path}.kind", f"must be one of {CONTACT_KINDS}, got {kind!r}")
    if "position" not in spec:
        raise reader.fail(f"{path}.position", "missing")
    position = reader.vector(f"{path}.position", spec["position"], 3)
    if ("normal" in spec) == ("rotation" in spec):
        raise reader.fail(f"{path}.normal", "give exactly one of 'normal' and 'rotation'")
    if "normal" in spec:
        normal = reader.vector(f"{path}.normal", spec["normal"], 3)
        if np.linalg.norm(normal) < 1e-9:
            raise reader.fail(f"{path}.normal", "must be nonzero")
        yaw = reader.number(f"{path}.yaw", spec.get("yaw", 0.0))
        rotation = contact_frame(normal, yaw)
    else:
        rotation = reader.matrix(f"{path}.rotation", spec["rotation"])
        if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6) or (
            np.linalg.det(rotation) < 0
        ):
            raise reader.fail(f"{path}.rotation", "must be a rotation matrix (orthonormal, det +1)")
    half_extents = spec.get("half_extents")
    if half_extents is not None:
        half_extents = reader.vector(f"{path}.half_extents", half_extents, 2)
        if np.any(half_extents <= 0):
            raise reader.fail(f"{path}.half_extents", "must be > 0")
        half_extents = tuple(float(h) for h in half_extents)
    friction = reader.number(f"{path}.friction", spec.get("friction", 0.7), low=0.0)
    kwargs: dict[str, Any] = {
        "half_extents": half_extents,
        "friction": friction,
        "name": str(name),
        "kind": kind,
    }
    if spec.get("max_normal_force") is not None:
        kwargs["max_normal_force"] = reader.number(
            f"{path}.max_normal_force", spec["max_normal_force"], low=0.0, low_open=True
        )
    try:
        return Contact(position, rotation, **kwargs)
    except (ValueError, DcmGymError) as exc:
        raise reader.fail(path, str(exc)) from None


def _read_obstacles(reader: _Reader, value) -> list[dict]:
    if value is None:
        return []
    if not isinstance(value, Sequence) or isinstance(value, str):
        raise reader.fail("obstacles", "expected a list")
    obstacles = []
    for k, item in enumerate(value):
        path = f"obstacles[{k}]"
        spec = reader.mapping(path, item)
        kind = spec.get("type")
        if kind not in OBSTACLE_TYPES:
            raise reader.fail(f"{path}.type", f"must be one of {OBSTACLE_TYPES}, got {kind!r}")
        if "center" not in spec:
            raise reader.fail(f"{path}.center", "missing")
        obstacle: dict[str, Any] = {
            "type": kind,
            "center": reader.vector(f"{path}.center", spec["center"], 3).tolist(),
        }
        if kind in ("hemisphere", "sphere"):
            if "radius" not in spec:
                raise reader.fail(f"{path}.radius", "missing")
            obstacle["radius"] = reader.number(
                f"{path}.radius", spec["radius"], low=0.0, low_open=True
            )
        else:
            if "half_extents" not in spec:
                raise reader.fail(f"{path}.half_extents", "missing")
            extents = reader.vector(f"{path}.half_extents", spec["half_extents"], 3)
            if np.any(extents <= 0):
                raise reader.fail(f"{path}.half_extents", "must be > 0")
            obstacle["half_extents"] = extents.tolist()
        obstacles.append(obstacle)
    return obstacles


def _read_waypoint_stances(reader: _Reader, value, n_stances: int) -> np.ndarray:
    path = "waypoint_stances"
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) < 2:
        raise reader.fail(path, "expected a list of at least 2 stance indices")
    indices = []
    for k, item in enumerate(value):
        if isinstance(item, bool) or not isinstance(item, int):
            raise reader.fail(f"{path}[{k}]", f"expected an integer, got {item!r}")
        if not 0 <= item < n_stances:
            raise reader.fail(f"{path}[{k}]", f"stance index {item} outside [0, {n_stances - 1}]")
        indices.append(int(item))
    array = np.array(indices, dtype=np.int64)
    if array[0] != 0 or array[-1] != n_stances - 1:
        raise reader.fail(path, "must start at stance 0 and end at the last stance")
    steps = np.diff(array)
    if np.any((steps != 0) & (steps != 1)):
        raise reader.fail(path, "must be non-decreasing in steps of 0 or 1 (every stance used)")
    return array


def scenario_from_dict(data, *, name: str | None = None, where: str = "scenario") -> Scenario:
    """Build a :class:`Scenario` from a mapping following the schema in the module docstring.

    Args:
        data: the parsed YAML mapping.
        name: default name when ``data`` has no ``name`` field.
        where: label used as the prefix of error messages (usually the file name).

    Returns:
        The validated scenario.

    Raises:
        ScenarioError: a field is missing, unknown or invalid; the message names it.
    """
    from dcm_gym.contacts import Stance

    reader = _Reader(where)
    data = reader.mapping("<top level>", data)
    known = {
        "name",
        "description",
        "robot",
        "interpolation",
        "t_min",
        "t_max",
        "contacts",
        "stances",
        "waypoint_stances",
        "obstacles",
        "seed",
    }
    unknown = set(data) - known
    if unknown:
        raise reader.fail(str(sorted(unknown)[0]), "unknown field")
    for key in ("robot", "contacts", "stances", "waypoint_stances"):
        if key not in data:
            raise reader.fail(key, "missing")
    scenario_name = str(data.get("name", name or "scenario"))
    robot = _build_robot(reader, data["robot"])
    interpolation = _build_interpolation(reader, data.get("interpolation", 5))
    t_min = reader.number("t_min", data.get("t_min", 0.1), low=0.0, low_open=True)
    t_max = reader.number("t_max", data.get("t_max", 10.0), low=0.0, low_open=True)
    if t_max <= t_min:
        raise reader.fail("t_max", f"must be > t_min = {t_min}, got {t_max}")

    contact_specs = reader.mapping("contacts", data["contacts"])
    if not contact_specs:
        raise reader.fail("contacts", "must name at least one contact")
    contacts = {str(k): _build_contact(reader, str(k), v) for k, v in contact_specs.items()}

    stance_specs = data["stances"]
    if not isinstance(stance_specs, Sequence) or isinstance(stance_specs, str) or not stance_specs:
        raise reader.fail("stances", "expected a non-empty list of lists of contact names")
    stances, stance_names = [], []
    for k, names in enumerate(stance_specs):
        path = f"stances[{k}]"
        if not isinstance(names, Sequence) or isinstance(names, str) or not names:
            raise reader.fail(path, "expected a non-empty list of contact names")
        if len(set(map(str, names))) != len(names):
            raise reader.fail(path, "lists a contact twice")
        for contact_name in names:
            if str(contact_name) not in contacts:
                raise reader.fail(path, f"unknown contact {contact_name!r}")
        members = [str(c) for c in names]
        try:
            stances.append(Stance([contacts[c] for c in members]))
        except (ValueError, DcmGymError) as exc:
            raise reader.fail(path, str(exc)) from None
        stance_names.append(members)
    waypoint_stances = _read_waypoint_stances(reader, data["waypoint_stances"], len(stances))
    seed = data.get("seed")
    return Scenario(
        name=scenario_name,
        stances=stances,
        waypoint_stances=waypoint_stances,
        robot=robot,
        interpolation=interpolation,
        t_min=t_min,
        t_max=t_max,
        obstacles=_read_obstacles(reader, data.get("obstacles")),
        description=str(data.get("description", "")).strip(),
        contacts=contacts,
        stance_names=stance_names,
        seed=None if seed is None else int(seed),
    )


def scenario_from_yaml(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file.

    Args:
        path: file path.

    Returns:
        The scenario; its name defaults to the file stem.

    Raises:
        ScenarioError: the file is missing, is not YAML, or breaks the schema.
    """
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{path.name}: not valid YAML ({exc})") from None
    scenario = scenario_from_dict(data, name=path.stem, where=path.name)
    return _with_source(scenario, str(path))


def _with_source(scenario: Scenario, source: str) -> Scenario:
    from dataclasses import replace

    return replace(scenario, source=source)


def scenario_to_dict(scenario: Scenario) -> dict:
    """Inverse of :func:`scenario_from_dict` (YAML-ready plain types).

    Args:
        scenario: a scenario whose contacts carry ``name``; the robot's reach and the
            interpolation order are written when they can be read back.

    Returns:
        A mapping that :func:`scenario_from_dict` turns back into an equal scenario.
    """
    robot = scenario.robot
    robot_dict: dict[str, Any] = {
        "mass": float(robot.mass),
        "delta_z": float(robot.delta_z),
        "gravity": float(getattr(robot, "gravity", 9.81)),
    }
    reach = getattr(robot, "reach", None)
    if isinstance(reach, Mapping):
        robot_dict["reach"] = {str(k): [float(v[0]), float(v[1])] for k, v in reach.items()}
    interp = scenario.interpolation
    coefficients = getattr(interp, "coefficients", None)
    if coefficients is not None and type(interp).__name__ == "PolynomialInterpolation":
        interp_dict: Any = {"coefficients": [float(c) for c in np.ravel(coefficients)]}
    else:
        interp_dict = int(interp.order)
    contacts = {}
    for name, contact in scenario.contacts.items():
        entry: dict[str, Any] = {
            "kind": str(getattr(contact, "kind", "foot")),
            "position": np.asarray(contact.position, dtype=float).tolist(),
            "rotation": np.asarray(contact.rotation, dtype=float).tolist(),
            "friction": float(contact.friction),
        }
        half = getattr(contact, "half_extents", None)
        if half is not None:
            entry["half_extents"] = [float(h) for h in np.ravel(half)]
        force = float(getattr(contact, "max_normal_force", math.inf))
        if math.isfinite(force):
            entry["max_normal_force"] = force
        contacts[name] = entry
    out: dict[str, Any] = {
        "name": scenario.name,
        "description": scenario.description,
        "robot": robot_dict,
        "interpolation": interp_dict,
        "t_min": float(scenario.t_min),
        "t_max": float(scenario.t_max),
        "contacts": contacts,
        "stances": [list(names) for names in scenario.stance_names],
        "waypoint_stances": [int(i) for i in scenario.waypoint_stances],
        "obstacles": [dict(o) for o in scenario.obstacles],
    }
    if scenario.seed is not None:
        out["seed"] = int(scenario.seed)
    return out
