"""The YAML schema of a scenario: accepted fields, physical ranges and the field reader.

The constants are the ranges of the table in :mod:`dcm_gym.scenarios.scenario` (the ranges of
the robot and the contacts live in :mod:`dcm_gym.contacts.robot` and
:mod:`dcm_gym.contacts.contact`). :class:`_Reader` turns every problem into a
:class:`~dcm_gym.errors.ScenarioError` naming the file and the field's YAML path; the stance
indices of the waypoints and the obstacles are read here because both the YAML loader and
:class:`~dcm_gym.scenarios.record.Scenario` check them. :func:`contact_frame` builds a contact
frame from a normal and a heading.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from dcm_gym._validation import PhysicalRange, in_range, short
from dcm_gym.contacts.contact import POSITION_RANGE
from dcm_gym.errors import ScenarioError

__all__ = [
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
