"""Scenario records, their YAML schema and the physical ranges every field must lie in.

A scenario is everything the VRP placement problem of Section V needs besides the VRPs
themselves: the robot model, the contacts, the sequence of stances ``(sigma_i)``, which stance
each VRP waypoint belongs to, the VRP interpolation function ``f`` of eq. (12) and the bounds
``[t_min, t_max]`` of the transition-phase durations used for the hulls of Section IV.

YAML schema (every length in m, every mass in kg, every duration in s)::

    name: toro_hemisphere            # optional, a string; defaults to the file stem
    description: free text           # optional, a string
    seed: 7                          # optional, generator seed: an integer >= 0
    robot:
      mass: 76.0                     # kg
      delta_z: 0.9                   # CoM height above the contacts (b = sqrt(dz/g))
      gravity: 9.81                  # optional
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
        friction: 0.7                # optional, > 0 (default 0.7)
        max_normal_force: 1500.0     # optional (default unbounded)
    stances:                         # list of lists of contact names (sigma_1 ... sigma_k)
      - [c1, c2]
    waypoint_stances: [0, 0, 1]      # stance index of each VRP waypoint, non-decreasing,
                                     # starting at 0, ending at k-1, no stance skipped
    obstacles:                       # optional, plotted and simulated as static bodies
      - {type: hemisphere, center: [0.33, -0.1, 0.0], radius: 0.15}
      - {type: box, center: [...], half_extents: [...]}

Every other key, at any level, is refused with the list of the accepted ones.

Accepted ranges. Every number must be finite (only ``max_normal_force`` may be ``.inf``). The
checks run whenever a :class:`Scenario`, :class:`~dcm_gym.contacts.Contact` or
:class:`~dcm_gym.contacts.RobotModel` is built, so the YAML loader and Python construction
enforce the same ranges; the constants live next to the class that checks them.

=================================== ============================ ==============================
field                               accepted                     constant
=================================== ============================ ==============================
robot.mass                          [1, 1000] kg                 ``robot.MASS_RANGE``
robot.delta_z                       [0.1, 3] m                   ``robot.DELTA_Z_RANGE``
robot.gravity                       [0.1, 100] m/s^2             ``robot.GRAVITY_RANGE``
robot.reach.<kind>: [min, max]      each in [0, 10] m, min < max ``robot.REACH_RANGE``
t_min                               [0.01, 60) s, below t_max    ``T_MIN_RANGE``
t_max                               (0.01, 60] s, above t_min    ``T_MAX_RANGE``
contacts.<c>.position[k]            [-1000, 1000] m              ``contact.POSITION_RANGE``
contacts.<c>.normal                 3 numbers, length >= 1e-9    (a direction, any length)
contacts.<c>.rotation               orthonormal 3x3, det +1      (tolerance 1e-6)
contacts.<c>.yaw                    [-6.28319, 6.28319] rad      ``YAW_RANGE`` (one turn)
contacts.<c>.half_extents[k]        (0, 10] m                    ``contact.HALF_EXTENTS_RANGE``
contacts.<c>.friction               (0, 10]                      ``contact.FRICTION_RANGE``
contacts.<c>.max_normal_force       (0, inf] N                   ``MAX_NORMAL_FORCE_RANGE``
obstacles[k].center[j]              [-1000, 1000] m              ``contact.POSITION_RANGE``
obstacles[k].radius, half_extents   (0, 100] m                   ``OBSTACLE_SIZE_RANGE``
interpolation.coefficients          2 to 16 numbers              ``MAX_COEFFICIENTS``
contacts                            1 to 256 contacts            ``MAX_CONTACTS``
stances[k]                          1 to 16 contacts             ``MAX_STANCE_CONTACTS``
waypoint_stances                    2 to 64 waypoints            ``MAX_WAYPOINTS``
seed                                integer, 0 <= seed < 2**63   ``MAX_SEED``
name / description                  non-empty string / string
=================================== ============================ ==============================

Friction 0 is refused: at mu = 0 the linearized pyramid collapses onto the normal ray and the
rectangle's wrench cone loses its interior; use a small mu such as 0.01 for a slippery contact.
The ranges are wide enough for every shipped and generated scenario and narrow enough that the
hull bounds of Section IV and the wrench QP (34) stay well conditioned.

Errors are :class:`~dcm_gym.errors.ScenarioError` (a ``DcmGymError`` and ``ValueError``) that
name the file and the field's YAML path, and the accepted range, for example
``toro.yaml: contacts.c3.friction: must be in (0, 10], got 0.0``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from dcm_gym._validation import PhysicalRange, in_range, short
from dcm_gym.contacts.contact import (
    FRICTION_RANGE,
    HALF_EXTENTS_RANGE,
    MAX_NORMAL_FORCE_RANGE,
    POSITION_RANGE,
    Contact,
    Stance,
)
from dcm_gym.contacts.robot import (
    DELTA_Z_RANGE,
    GRAVITY_RANGE,
    MASS_RANGE,
    REACH_RANGE,
    RobotModel,
)
from dcm_gym.dcm.interpolation import PolynomialInterpolation
from dcm_gym.errors import DcmGymError, ScenarioError

__all__ = [
    "Scenario",
    "scenario_from_dict",
    "scenario_from_yaml",
    "scenario_to_dict",
    "contact_frame",
    "CONTACT_KINDS",
    "OBSTACLE_TYPES",
    "T_MIN_RANGE",
    "T_MAX_RANGE",
    "YAW_RANGE",
    "OBSTACLE_SIZE_RANGE",
    "MAX_COEFFICIENTS",
    "MAX_CONTACTS",
    "MAX_STANCE_CONTACTS",
    "MAX_WAYPOINTS",
    "MAX_SEED",
]

CONTACT_KINDS = ("foot", "hand")
OBSTACLE_TYPES = ("hemisphere", "box", "sphere")
_SMOOTHSTEP_ORDERS = (1, 3, 5, 7)

#: Shortest phase duration t_min, s (below ``t_max``).
T_MIN_RANGE = PhysicalRange(0.01, 60.0, "s", high_open=True)
#: Longest phase duration t_max, s (above ``t_min``).
T_MAX_RANGE = PhysicalRange(0.01, 60.0, "s", low_open=True)
#: Heading of a contact's x axis given with ``normal``, rad: one turn either way.
YAW_RANGE = PhysicalRange(-2.0 * math.pi, 2.0 * math.pi, "rad")
#: Radius or half side length of an obstacle, m.
OBSTACLE_SIZE_RANGE = PhysicalRange(0.0, 100.0, "m", low_open=True)
#: Most coefficients of a user interpolation polynomial (degree 15).
MAX_COEFFICIENTS = 16
#: Most contacts in a scenario's contact table.
MAX_CONTACTS = 256
#: Most contacts in one stance.
MAX_STANCE_CONTACTS = 16
#: Most VRP waypoints (and so stances) of a scenario.
MAX_WAYPOINTS = 64
#: Largest generator seed (seeds are integers in ``[0, MAX_SEED]``).
MAX_SEED = 2**63 - 1

_TOP_FIELDS = (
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
)
_ROBOT_FIELDS = ("mass", "delta_z", "gravity", "reach")
_CONTACT_FIELDS = (
    "kind",
    "position",
    "normal",
    "rotation",
    "yaw",
    "half_extents",
    "friction",
    "max_normal_force",
)
_INTERPOLATION_FIELDS = ("order", "coefficients")
_OBSTACLE_FIELDS = {
    "hemisphere": ("type", "center", "radius"),
    "sphere": ("type", "center", "radius"),
    "box": ("type", "center", "half_extents"),
}


@dataclass(frozen=True, eq=False)
class Scenario:
    """One VRP placement problem: stances, robot, interpolation and duration bounds.

    Every field is validated when the record is built (see the ranges in the module
    docstring); the arrays and lists are normalized (``waypoint_stances`` to an int64 array,
    ``stances`` and ``obstacles`` to lists).

    Attributes:
        name: scenario name (file stem for shipped scenarios, ``random-<seed>`` for generated).
        stances: the stance sequence ``(sigma_i)`` of Section V, ``list[Stance]``.
        waypoint_stances: stance index of every VRP waypoint, int array (n,) (paper:
            ``[0, 0, 1, 1, 2, 3, 3]``).
        robot: the ``RobotModel`` (mass, CoM height, reach limits).
        interpolation: VRP interpolation ``f`` of eq. (12) (``Smoothstep`` or
            ``PolynomialInterpolation``).
        t_min: lower bound of the transition-phase durations, s, in ``[0.01, t_max)``.
        t_max: upper bound of the transition-phase durations, s, in ``(t_min, 60]``.
        obstacles: obstacle descriptions (dicts with ``type`` and geometry, as in the YAML).
        description: free text.
        contacts: name -> ``Contact``, every contact used by a stance.
        stance_names: contact names of each stance, same order as ``stances``.
        seed: generator seed for generated scenarios (an int in ``[0, 2**63)``), else ``None``.
        source: file the scenario was read from, else ``None``.

    Raises:
        ScenarioError: a field has the wrong type or lies outside its range.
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

    def __post_init__(self) -> None:
        reader = _Reader("Scenario")
        set_ = object.__setattr__  # frozen dataclass: normalize in place once
        set_(self, "name", reader.name("name", self.name))
        if not isinstance(self.description, str):
            raise reader.fail("description", f"expected a string, got {short(self.description)}")
        if not isinstance(self.robot, RobotModel):
            raise reader.fail("robot", f"expected a RobotModel, got {type(self.robot).__name__}")
        if not isinstance(self.interpolation, PolynomialInterpolation):
            raise reader.fail(
                "interpolation",
                "expected a Smoothstep or PolynomialInterpolation, "
                f"got {type(self.interpolation).__name__}",
            )
        t_min, t_max = reader.durations(self.t_min, self.t_max)
        set_(self, "t_min", t_min)
        set_(self, "t_max", t_max)
        stances = self.stances
        if not _is_list(stances) or not stances or len(stances) > MAX_WAYPOINTS:
            raise reader.fail("stances", f"expected a list of 1 to {MAX_WAYPOINTS} Stance objects")
        for k, stance in enumerate(stances):
            if not isinstance(stance, Stance):
                raise reader.fail(f"stances[{k}]", f"expected a Stance, got {short(stance)}")
            if len(stance) > MAX_STANCE_CONTACTS:
                raise reader.fail(
                    f"stances[{k}]", f"has {len(stance)} contacts, at most {MAX_STANCE_CONTACTS}"
                )
        set_(self, "stances", list(stances))
        waypoints = self.waypoint_stances
        if isinstance(waypoints, np.ndarray):
            if waypoints.ndim != 1 or not np.issubdtype(waypoints.dtype, np.integer):
                raise reader.fail("waypoint_stances", "expected a 1-D integer array")
            waypoints = waypoints.tolist()
        set_(self, "waypoint_stances", _read_waypoint_stances(reader, waypoints, len(stances)))
        if not isinstance(self.contacts, Mapping) or len(self.contacts) > MAX_CONTACTS:
            raise reader.fail("contacts", f"expected a mapping of at most {MAX_CONTACTS} contacts")
        for key, contact in self.contacts.items():
            if not isinstance(key, str) or not isinstance(contact, Contact):
                raise reader.fail(f"contacts.{key}", "expected a str -> Contact entry")
        names = self.stance_names
        if not _is_list(names) or (names and len(names) != len(stances)):
            raise reader.fail("stance_names", "expected one list of contact names per stance")
        for k, members in enumerate(names):
            if not _is_list(members) or not all(isinstance(m, str) for m in members):
                raise reader.fail(f"stance_names[{k}]", "expected a list of contact names")
        set_(self, "obstacles", _read_obstacles(reader, self.obstacles))
        set_(self, "seed", reader.seed(self.seed))
        if self.source is not None and not isinstance(self.source, str):
            raise reader.fail("source", f"expected a string or None, got {short(self.source)}")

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
        normal: surface normal in the world frame, (3,), of length >= 1e-9 (any finite size).
        yaw: heading of the contact x axis about world z, rad, finite.

    Returns:
        Rotation matrix (3, 3) whose columns are the contact x, y, z axes in the world frame.

    Raises:
        ScenarioError: the normal is zero or not finite, or the yaw is not finite.
    """
    try:
        n = np.asarray(normal, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError, OverflowError):
        raise ScenarioError(f"normal: expected 3 finite numbers, got {short(normal)}") from None
    if n.shape != (3,) or not np.all(np.isfinite(n)):
        raise ScenarioError(f"normal: expected 3 finite numbers, got {short(normal)}")
    yaw = in_range("yaw", yaw, PhysicalRange(-math.inf, math.inf, "rad", True, True), ScenarioError)
    scale = float(np.max(np.abs(n)))
    if scale == 0.0 or np.linalg.norm(n / scale) * scale < 1e-9:
        raise ScenarioError(f"normal: must be nonzero (length >= 1e-9), got {n.tolist()}")
    z = n / scale  # scaled first: the norm of entries near 1e308 would overflow
    z /= np.linalg.norm(z)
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


def _is_list(value) -> bool:
    """A YAML list (or tuple / numpy array), not a string or mapping."""
    return isinstance(value, Sequence | np.ndarray) and not isinstance(value, str | bytes)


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

    def fields(self, path: str, value, accepted: Sequence[str]) -> Mapping:
        """A mapping whose keys are all in ``accepted``; ``path`` is the prefix of its keys."""
        spec = self.mapping(path or "<top level>", value)
        unknown = sorted(map(str, set(spec) - set(accepted)))
        if unknown:
            key = f"{path}.{unknown[0]}" if path else unknown[0]
            raise self.fail(
                key,
                f"unknown field {short(unknown[0], 40)}; accepted fields: {', '.join(accepted)}",
            )
        return spec

    def require(self, path: str, spec: Mapping, keys: Sequence[str]) -> None:
        for key in keys:
            if key not in spec:
                raise self.fail(f"{path}.{key}" if path else key, "missing")

    def number(self, path: str, value, accepted: PhysicalRange | None = None) -> float:
        if accepted is None:
            accepted = PhysicalRange(-math.inf, math.inf, "", True, True)  # any finite number
        return in_range(f"{self.where}: {path}", value, accepted, ScenarioError)

    def vector(self, path: str, value, length: int, accepted=None) -> np.ndarray:
        if not _is_list(value) or len(value) != length:
            raise self.fail(path, f"expected a list of {length} numbers, got {short(value)}")
        return np.array([self.number(f"{path}[{k}]", v, accepted) for k, v in enumerate(value)])

    def matrix(self, path: str, value) -> np.ndarray:
        if not _is_list(value) or len(value) != 3:
            raise self.fail(path, f"expected a 3x3 list of lists, got {short(value)}")
        return np.array([self.vector(f"{path}[{r}]", row, 3) for r, row in enumerate(value)])

    def name(self, path: str, value) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(path, f"expected a non-empty string, got {short(value)}")
        return value

    def seed(self, value) -> int | None:
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise self.fail("seed", f"expected an integer in [0, 2**63), got {short(value)}")
        if not 0 <= value <= MAX_SEED:
            raise self.fail("seed", f"must be an integer in [0, 2**63), got {short(value)}")
        return int(value)

    def durations(self, t_min, t_max) -> tuple[float, float]:
        t_min = self.number("t_min", t_min, T_MIN_RANGE)
        t_max = self.number("t_max", t_max, T_MAX_RANGE)
        if t_max <= t_min:
            raise self.fail("t_max", f"must be > t_min = {t_min} s, got {t_max}")
        return t_min, t_max


def _build_interpolation(reader: _Reader, value):
    from dcm_gym.dcm import Smoothstep

    if isinstance(value, Mapping):
        spec = reader.fields("interpolation", value, _INTERPOLATION_FIELDS)
        if len(spec) != 1:
            raise reader.fail("interpolation", "give exactly one of 'order' and 'coefficients'")
        if "coefficients" in spec:
            path = "interpolation.coefficients"
            coefficients = spec["coefficients"]
            if not _is_list(coefficients) or not 2 <= len(coefficients) <= MAX_COEFFICIENTS:
                raise reader.fail(path, f"expected a list of 2 to {MAX_COEFFICIENTS} numbers")
            numbers = [reader.number(f"{path}[{k}]", c) for k, c in enumerate(coefficients)]
            try:
                return PolynomialInterpolation(numbers)
            except (ValueError, DcmGymError) as exc:
                raise reader.fail(path, str(exc)) from None
        value = spec["order"]
        path = "interpolation.order"
    else:
        path = "interpolation"
    if isinstance(value, bool) or not isinstance(value, int) or value not in _SMOOTHSTEP_ORDERS:
        raise reader.fail(
            path, f"smoothstep order must be one of {_SMOOTHSTEP_ORDERS}, got {short(value)}"
        )
    return Smoothstep(int(value))


def _build_robot(reader: _Reader, value) -> RobotModel:
    robot = reader.fields("robot", value, _ROBOT_FIELDS)
    reader.require("robot", robot, ("mass", "delta_z"))
    kwargs: dict[str, Any] = {
        "mass": reader.number("robot.mass", robot["mass"], MASS_RANGE),
        "delta_z": reader.number("robot.delta_z", robot["delta_z"], DELTA_Z_RANGE),
    }
    if "gravity" in robot:
        kwargs["gravity"] = reader.number("robot.gravity", robot["gravity"], GRAVITY_RANGE)
    if "reach" in robot:
        reach_in = reader.fields("robot.reach", robot["reach"], CONTACT_KINDS)
        reach = {}
        for kind, bounds in reach_in.items():
            path = f"robot.reach.{kind}"
            low, high = reader.vector(path, bounds, 2, REACH_RANGE)
            if high <= low:
                raise reader.fail(path, f"need min < max, got {[low, high]}")
            reach[kind] = (float(low), float(high))
        kwargs["reach"] = reach
    try:
        return RobotModel(**kwargs)
    except (ValueError, DcmGymError) as exc:
        raise reader.fail("robot", str(exc)) from None


def _build_contact(reader: _Reader, name: str, value) -> Contact:
    path = f"contacts.{name}"
    spec = reader.fields(path, value, _CONTACT_FIELDS)
    kind = spec.get("kind", "foot")
    if not isinstance(kind, str) or kind not in CONTACT_KINDS:
        raise reader.fail(f"{path}.kind", f"must be one of {CONTACT_KINDS}, got {short(kind)}")
    reader.require(path, spec, ("position",))
    position = reader.vector(f"{path}.position", spec["position"], 3, POSITION_RANGE)
    if ("normal" in spec) == ("rotation" in spec):
        raise reader.fail(f"{path}.normal", "give exactly one of 'normal' and 'rotation'")
    if "normal" in spec:
        normal = reader.vector(f"{path}.normal", spec["normal"], 3)
        yaw = reader.number(f"{path}.yaw", spec.get("yaw", 0.0), YAW_RANGE)
        try:
            rotation = contact_frame(normal, yaw)
        except ScenarioError as exc:
            raise reader.fail(f"{path}.normal", str(exc).removeprefix("normal: ")) from None
    else:
        if "yaw" in spec:
            raise reader.fail(f"{path}.yaw", "only allowed with 'normal', not with 'rotation'")
        rotation = reader.matrix(f"{path}.rotation", spec["rotation"])
        if (
            np.max(np.abs(rotation)) > 1.0 + 1e-6
            or not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6)
            or (np.linalg.det(rotation) < 0)
        ):
            raise reader.fail(f"{path}.rotation", "must be a rotation matrix (orthonormal, det +1)")
    half_extents = spec.get("half_extents")
    if half_extents is not None:
        extents = reader.vector(f"{path}.half_extents", half_extents, 2, HALF_EXTENTS_RANGE)
        half_extents = tuple(float(h) for h in extents)
    kwargs: dict[str, Any] = {
        "half_extents": half_extents,
        "friction": reader.number(f"{path}.friction", spec.get("friction", 0.7), FRICTION_RANGE),
        "name": name,
        "kind": kind,
    }
    if spec.get("max_normal_force") is not None:
        kwargs["max_normal_force"] = reader.number(
            f"{path}.max_normal_force", spec["max_normal_force"], MAX_NORMAL_FORCE_RANGE
        )
    try:
        return Contact(position, rotation, **kwargs)
    except (ValueError, DcmGymError) as exc:
        raise reader.fail(path, str(exc)) from None


def _read_obstacles(reader: _Reader, value) -> list[dict]:
    if value is None:
        return []
    if not _is_list(value):
        raise reader.fail("obstacles", f"expected a list, got {type(value).__name__}")
    if len(value) > MAX_CONTACTS:
        raise reader.fail("obstacles", f"at most {MAX_CONTACTS} obstacles, got {len(value)}")
    obstacles = []
    for k, item in enumerate(value):
        path = f"obstacles[{k}]"
        kind = reader.mapping(path, item).get("type")
        if not isinstance(kind, str) or kind not in OBSTACLE_TYPES:
            raise reader.fail(f"{path}.type", f"must be one of {OBSTACLE_TYPES}, got {short(kind)}")
        spec = reader.fields(path, item, _OBSTACLE_FIELDS[kind])
        reader.require(path, spec, _OBSTACLE_FIELDS[kind])
        obstacle: dict[str, Any] = {
            "type": kind,
            "center": reader.vector(f"{path}.center", spec["center"], 3, POSITION_RANGE).tolist(),
        }
        if "radius" in spec:
            obstacle["radius"] = reader.number(
                f"{path}.radius", spec["radius"], OBSTACLE_SIZE_RANGE
            )
        else:
            extents = reader.vector(
                f"{path}.half_extents", spec["half_extents"], 3, OBSTACLE_SIZE_RANGE
            )
            obstacle["half_extents"] = extents.tolist()
        obstacles.append(obstacle)
    return obstacles


def _read_waypoint_stances(reader: _Reader, value, n_stances: int) -> np.ndarray:
    path = "waypoint_stances"
    if not _is_list(value) or not 2 <= len(value) <= MAX_WAYPOINTS:
        raise reader.fail(path, f"expected a list of 2 to {MAX_WAYPOINTS} stance indices")
    indices = []
    for k, item in enumerate(value):
        if isinstance(item, bool) or not isinstance(item, int | np.integer):
            raise reader.fail(f"{path}[{k}]", f"expected an integer, got {short(item)}")
        if not 0 <= item < n_stances:
            raise reader.fail(
                f"{path}[{k}]", f"stance index {short(item)} outside [0, {n_stances - 1}]"
            )
        indices.append(int(item))
    array = np.array(indices, dtype=np.int64)
    if array[0] != 0 or array[-1] != n_stances - 1:
        raise reader.fail(path, "must start at stance 0 and end at the last stance")
    steps = np.diff(array)
    if np.any((steps != 0) & (steps != 1)):
        raise reader.fail(path, "must be non-decreasing in steps of 0 or 1 (every stance used)")
    return array


def _read_stances(reader: _Reader, value, contacts: dict) -> tuple[list, list]:
    if not _is_list(value) or not 1 <= len(value) <= MAX_WAYPOINTS:
        raise reader.fail(
            "stances", f"expected a list of 1 to {MAX_WAYPOINTS} lists of contact names"
        )
    stances, stance_names = [], []
    for k, names in enumerate(value):
        path = f"stances[{k}]"
        if not _is_list(names) or not 1 <= len(names) <= MAX_STANCE_CONTACTS:
            raise reader.fail(path, f"expected a list of 1 to {MAX_STANCE_CONTACTS} contact names")
        for j, contact_name in enumerate(names):
            if not isinstance(contact_name, str | int) or isinstance(contact_name, bool):
                raise reader.fail(
                    f"{path}[{j}]", f"expected a contact name, got {short(contact_name)}"
                )
            if str(contact_name) not in contacts:
                raise reader.fail(path, f"unknown contact {short(contact_name)}")
        members = [str(c) for c in names]
        if len(set(members)) != len(members):
            raise reader.fail(path, "lists a contact twice")
        try:
            stances.append(Stance([contacts[c] for c in members]))
        except (ValueError, DcmGymError) as exc:
            raise reader.fail(path, str(exc)) from None
        stance_names.append(members)
    return stances, stance_names


def scenario_from_dict(data, *, name: str | None = None, where: str = "scenario") -> Scenario:
    """Build a :class:`Scenario` from a mapping following the schema in the module docstring.

    Args:
        data: the parsed YAML mapping.
        name: default name when ``data`` has no ``name`` field.
        where: label used as the prefix of error messages (usually the file name).

    Returns:
        The validated scenario.

    Raises:
        ScenarioError: a field is missing, unknown, of the wrong type or outside its range
            (see the module docstring); the message names it by its YAML path.
    """
    reader = _Reader(where)
    data = reader.fields("", data, _TOP_FIELDS)
    reader.require("", data, ("robot", "contacts", "stances", "waypoint_stances"))
    scenario_name = reader.name("name", data.get("name", name or "scenario"))
    description = data.get("description")
    if description is not None and not isinstance(description, str):
        raise reader.fail("description", f"expected a string, got {short(description)}")
    seed = reader.seed(data.get("seed"))
    robot = _build_robot(reader, data["robot"])
    interpolation = _build_interpolation(reader, data.get("interpolation", 5))
    t_min, t_max = reader.durations(data.get("t_min", 0.1), data.get("t_max", 10.0))

    contact_specs = reader.mapping("contacts", data["contacts"])
    if not 1 <= len(contact_specs) <= MAX_CONTACTS:
        raise reader.fail("contacts", f"must name 1 to {MAX_CONTACTS} contacts")
    keys = [str(k) for k in contact_specs]
    if len(set(keys)) != len(keys):
        raise reader.fail("contacts", "two contact names read as the same string")
    contacts = {str(k): _build_contact(reader, str(k), v) for k, v in contact_specs.items()}
    stances, stance_names = _read_stances(reader, data["stances"], contacts)
    waypoint_stances = _read_waypoint_stances(reader, data["waypoint_stances"], len(stances))
    obstacles = _read_obstacles(reader, data.get("obstacles"))
    try:
        return Scenario(
            name=scenario_name,
            stances=stances,
            waypoint_stances=waypoint_stances,
            robot=robot,
            interpolation=interpolation,
            t_min=t_min,
            t_max=t_max,
            obstacles=obstacles,
            description=(description or "").strip(),
            contacts=contacts,
            stance_names=stance_names,
            seed=seed,
        )
    except ScenarioError as exc:  # checked above already; name the file all the same
        raise reader.fail("<scenario>", str(exc)) from None


def scenario_from_yaml(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file.

    Args:
        path: file path.

    Returns:
        The scenario; its name defaults to the file stem.

    Raises:
        ScenarioError: the file is missing or unreadable, is not YAML, or breaks the schema.
    """
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path.name}: cannot be read as UTF-8 text ({exc})") from None
    except (yaml.YAMLError, RecursionError) as exc:
        raise ScenarioError(f"{path.name}: not valid YAML ({short(str(exc), 300)})") from None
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
