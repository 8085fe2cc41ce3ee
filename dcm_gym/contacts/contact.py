"""Contacts ``c = (p_c, R_c)`` and stances (sets of contacts) of Section V."""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator

import numpy as np

from dcm_gym._validation import PhysicalRange, as_float_array, as_point, in_range
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError

__all__ = [
    "Contact",
    "Stance",
    "CONTACT_KINDS",
    "rotation_from_normal",
    "POSITION_RANGE",
    "HALF_EXTENTS_RANGE",
    "FRICTION_RANGE",
    "MAX_NORMAL_FORCE_RANGE",
]

#: Contact kinds known to the robot model's reach limits.
CONTACT_KINDS = ("foot", "hand")

# Accepted physical ranges (the table in :mod:`dcm_gym.scenarios.scenario` lists them all).
#: Each world coordinate of a contact point, m.
POSITION_RANGE = PhysicalRange(-1000.0, 1000.0, "m")
#: Half side lengths of a rectangular contact, m (a point contact has none).
HALF_EXTENTS_RANGE = PhysicalRange(0.0, 10.0, "m", low_open=True)
#: Friction coefficient mu of the linearized pyramid. 0 is excluded: at mu = 0 the pyramid
#: collapses onto the normal ray (its 4 edges coincide) and the rectangle's wrench cone loses
#: its interior (no tangential force, no yaw torque); model a near-frictionless contact with a
#: small mu such as 0.01 instead.
FRICTION_RANGE = PhysicalRange(0.0, 10.0, low_open=True)
#: Bound on a contact's total normal force, N; inf (the default) means unbounded.
MAX_NORMAL_FORCE_RANGE = PhysicalRange(0.0, math.inf, "N", low_open=True)

_ORTHONORMAL_TOL = 1e-6


def rotation_from_normal(normal, tangent=None) -> np.ndarray:
    """Build a contact rotation whose z axis is the unit surface normal.

    Args:
        normal: surface normal (3,) in the world frame, out of the surface (any length > 0).
        tangent: optional direction (3,) for the contact frame's x axis; it is projected onto the
            surface plane. Default: the world x axis projected (world y when the normal is along x).

    Returns:
        Rotation matrix (3, 3) with columns x, y, z of the contact frame in the world frame.

    Raises:
        OutOfRangeError: zero normal, or a tangent parallel to the normal.
    """
    n = as_point("normal", normal)
    length = float(np.linalg.norm(n))
    if length <= 1e-12:
        raise OutOfRangeError("normal: must be a nonzero vector")
    z = n / length
    if tangent is None:
        t = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    else:
        t = as_point("tangent", tangent)
    x = t - z * float(t @ z)
    x_norm = float(np.linalg.norm(x))
    if x_norm <= 1e-9:
        raise OutOfRangeError("tangent: must not be parallel to the normal")
    x /= x_norm
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


class Contact:
    """A contact ``c = (p_c, R_c)`` of Section V with its friction model.

    A rectangular surface contact (feet, flat hands) is modelled exactly by the cone spanned by
    its 4 corners' linearized friction pyramids ``{|f_x| <= mu f_z, |f_y| <= mu f_z}`` (pyramid
    faces along the contact frame's x and y axes); a point contact transmits a force in one such
    pyramid and no torque.

    Args:
        position: contact point p_c (centre of the rectangle) in the world frame, in m, (3,);
            each coordinate in :data:`POSITION_RANGE` ``[-1000, 1000]`` m.
        rotation: R_c (3, 3), columns are the contact frame's axes in the world frame; z is the
            surface normal pointing from the surface into the robot. Must be orthonormal, det +1.
        half_extents: ``(hx, hy)`` in m along the contact frame's x and y for a rectangle, each
            in :data:`HALF_EXTENTS_RANGE` ``(0, 10]`` m, or ``None`` for a point contact.
        friction: friction coefficient mu of the linearized pyramid, in :data:`FRICTION_RANGE`
            ``(0, 10]``; mu = 0 is refused because the pyramid then degenerates to the normal
            ray (see :data:`FRICTION_RANGE`).
        max_normal_force: upper bound on the total normal force of the contact, in N, in
            :data:`MAX_NORMAL_FORCE_RANGE` ``(0, inf]`` (inf: unbounded).
        name: label used in plots and messages.
        kind: ``"foot"`` or ``"hand"``; selects the robot's reach limits.

    Raises:
        ShapeError, NonFiniteError, OutOfRangeError, InvalidArgumentError: invalid arguments.
    """

    __slots__ = (
        "_position",
        "_rotation",
        "_half_extents",
        "_friction",
        "_max_normal_force",
        "_name",
        "_kind",
    )

    def __init__(
        self,
        position,
        rotation,
        half_extents=None,
        friction: float = 0.7,
        max_normal_force: float = math.inf,
        name: str = "",
        kind: str = "foot",
    ) -> None:
        self._position = as_point("position", position).copy()
        for axis, coordinate in zip("xyz", self._position, strict=True):
            in_range(f"position.{axis}", coordinate, POSITION_RANGE)
        rot = as_float_array("rotation", rotation, (3, 3)).copy()
        err = float(np.max(np.abs(rot.T @ rot - np.eye(3))))
        if err > _ORTHONORMAL_TOL:
            raise OutOfRangeError(
                f"rotation: columns must be orthonormal (max |R^T R - I| = {err:.3g}); "
                "a zero or unnormalized normal is not allowed"
            )
        if np.linalg.det(rot) <= 0.0:
            raise OutOfRangeError("rotation: must be a proper rotation (det +1), got det -1")
        self._rotation = rot
        if half_extents is None:
            self._half_extents = None
        else:
            he = as_float_array("half_extents", half_extents, (2,)).copy()
            for axis, half in zip("xy", he, strict=True):
                in_range(f"half_extents.{axis}", half, HALF_EXTENTS_RANGE)
            self._half_extents = he
        self._friction = in_range("friction", friction, FRICTION_RANGE)
        self._max_normal_force = in_range(
            "max_normal_force", max_normal_force, MAX_NORMAL_FORCE_RANGE
        )
        if not isinstance(name, str):
            raise InvalidArgumentError(f"name: must be a str, got {type(name).__name__}")
        self._name = name
        if kind not in CONTACT_KINDS:
            raise InvalidArgumentError(f"kind: must be one of {CONTACT_KINDS}, got {kind!r}")
        self._kind = kind
        for array in (self._position, self._rotation, self._half_extents):
            if array is not None:
                array.setflags(write=False)

    @classmethod
    def from_normal(cls, position, normal, tangent=None, **kwargs) -> Contact:
        """Build a contact from its surface normal (see :func:`rotation_from_normal`)."""
        return cls(position, rotation_from_normal(normal, tangent), **kwargs)

    @property
    def position(self) -> np.ndarray:
        """Contact point p_c in the world frame, in m, (3,)."""
        return self._position

    @property
    def rotation(self) -> np.ndarray:
        """Contact frame R_c (3, 3) in the world frame."""
        return self._rotation

    @property
    def normal(self) -> np.ndarray:
        """Unit surface normal (the contact frame's z axis) in the world frame, (3,)."""
        return self._rotation[:, 2]

    @property
    def half_extents(self) -> np.ndarray | None:
        """``(hx, hy)`` in m for a rectangle, ``None`` for a point contact."""
        return self._half_extents

    @property
    def is_point(self) -> bool:
        """True for a point contact (force only)."""
        return self._half_extents is None

    @property
    def friction(self) -> float:
        """Friction coefficient mu of the linearized pyramid."""
        return self._friction

    @property
    def max_normal_force(self) -> float:
        """Upper bound of the total normal force, in N (inf when unbounded)."""
        return self._max_normal_force

    @property
    def name(self) -> str:
        """Label of the contact."""
        return self._name

    @property
    def kind(self) -> str:
        """``"foot"`` or ``"hand"``."""
        return self._kind

    @property
    def local_corners(self) -> np.ndarray:
        """Corners in the contact frame, (4, 3) for a rectangle or (1, 3) (the origin) for a point.

        Order: (+hx, +hy), (-hx, +hy), (-hx, -hy), (+hx, -hy).
        """
        if self._half_extents is None:
            return np.zeros((1, 3))
        hx, hy = self._half_extents
        return np.array([[hx, hy, 0.0], [-hx, hy, 0.0], [-hx, -hy, 0.0], [hx, -hy, 0.0]])

    @property
    def corners(self) -> np.ndarray:
        """Corners in the world frame, in m: (4, 3) for a rectangle, (1, 3) for a point."""
        return self._position + self.local_corners @ self._rotation.T

    @property
    def key(self) -> bytes:
        """Content key (equal for contacts with equal data), used to cache per-stance data."""
        he = self._half_extents if self._half_extents is not None else np.zeros(0)
        return b"|".join(
            [
                self._position.tobytes(),
                self._rotation.tobytes(),
                he.tobytes(),
                np.array([self._friction, self._max_normal_force]).tobytes(),
                self._kind.encode(),
            ]
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Contact):
            return NotImplemented
        return self.key == other.key and self._name == other._name

    def __hash__(self) -> int:
        return hash(self.key)

    def __repr__(self) -> str:
        shape = "point" if self.is_point else f"rect {self._half_extents.tolist()}"
        return (
            f"Contact(name={self._name!r}, kind={self._kind!r}, "
            f"position={self._position.tolist()}, "
            f"normal={np.round(self.normal, 6).tolist()}, {shape}, mu={self._friction}, "
            f"fmax={self._max_normal_force})"
        )


class Stance:
    """A stance ``sigma = {c_k}``: a non-empty set of contacts.

    Args:
        contacts: iterable of :class:`Contact` (at least one).

    Raises:
        InvalidArgumentError: empty stance or a member that is not a Contact.
    """

    __slots__ = ("_contacts", "_key", "name")

    def __init__(self, contacts: Iterable[Contact], name: str = "") -> None:
        if isinstance(contacts, Contact):
            contacts = [contacts]
        try:
            items = tuple(contacts)
        except TypeError:
            raise InvalidArgumentError("contacts: must be an iterable of Contact") from None
        if not items:
            raise InvalidArgumentError("contacts: a stance needs at least one contact")
        for i, c in enumerate(items):
            if not isinstance(c, Contact):
                raise InvalidArgumentError(
                    f"contacts[{i}]: expected a Contact, got {type(c).__name__}"
                )
        self._contacts = items
        self._key = b"#".join(c.key for c in items)
        self.name = str(name)

    @property
    def contacts(self) -> tuple[Contact, ...]:
        """The contacts, in order."""
        return self._contacts

    @property
    def positions(self) -> np.ndarray:
        """Contact points (K, 3) in the world frame, in m."""
        return np.array([c.position for c in self._contacts])

    @property
    def key(self) -> bytes:
        """Content key of the stance (caches are keyed by it)."""
        return self._key

    def __len__(self) -> int:
        return len(self._contacts)

    def __iter__(self) -> Iterator[Contact]:
        return iter(self._contacts)

    def __getitem__(self, index: int) -> Contact:
        return self._contacts[index]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Stance):
            return NotImplemented
        return self._contacts == other._contacts

    def __hash__(self) -> int:
        return hash(self._key)

    def __repr__(self) -> str:
        names = ", ".join(c.name or c.kind for c in self._contacts)
        return f"Stance([{names}])"
