"""Linearized friction pyramids and contact wrench cones (Section V, QP (34) constraints).

Conventions: a contact wrench ``w_c = [f; tau]`` is expressed in the contact frame at the
contact point p_c. The friction pyramid of friction coefficient mu is
``{f : |f_x| <= mu f_z, |f_y| <= mu f_z}`` (faces along the contact frame's x and y axes). A
rectangle's wrench cone is the cone spanned by its 4 corners' pyramids: generator
``[g; c x g]`` for each corner c and pyramid edge g. Every generator has unit normal force, so
the total normal force of a combination ``A @ lam`` is ``sum(lam)``.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from dcm_gym._validation import as_float_array, positive_scalar
from dcm_gym.contacts.contact import Contact
from dcm_gym.errors import OutOfRangeError

__all__ = [
    "friction_pyramid_faces",
    "contact_wrench_generators",
    "rectangle_wrench_cone_faces",
    "contact_wrench_faces",
]


def friction_pyramid_faces(friction: float) -> np.ndarray:
    """Face form of the friction pyramid: ``F @ f <= 0`` (plus ``f_z >= 0``, implied).

    Args:
        friction: friction coefficient mu > 0.

    Returns:
        (4, 3) array with rows ``(±1, 0, -mu)`` and ``(0, ±1, -mu)``.
    """
    mu = positive_scalar("friction", friction)
    return np.array([[1.0, 0.0, -mu], [-1.0, 0.0, -mu], [0.0, 1.0, -mu], [0.0, -1.0, -mu]])


_GENERATORS: OrderedDict[bytes, np.ndarray] = OrderedDict()
_FACES: OrderedDict[bytes, tuple[np.ndarray, np.ndarray]] = OrderedDict()
_CACHE_SIZE = 4096


def _shape_key(contact: Contact) -> bytes:
    """Key of what the contact-frame cone depends on: friction and rectangle half extents."""
    he = contact.half_extents
    values = [contact.friction] + ([] if he is None else [float(he[0]), float(he[1])])
    return np.array(values, dtype=float).tobytes()


def _remember(cache: OrderedDict, key: bytes, value):
    cache[key] = value
    if len(cache) > _CACHE_SIZE:
        cache.popitem(last=False)
    return value


def _local_generators(friction: float, corners: np.ndarray) -> np.ndarray:
    mu = positive_scalar("friction", friction)
    # pyramid edges (mu, mu, 1), (-mu, mu, 1), (-mu, -mu, 1), (mu, -mu, 1), unit normal force
    ex = np.array([mu, -mu, -mu, mu])
    ey = np.array([mu, mu, -mu, -mu])
    count = corners.shape[0]
    fx, fy = np.tile(ex, count), np.tile(ey, count)
    fz = np.ones(4 * count)
    cx, cy, cz = (np.repeat(corners[:, i], 4) for i in range(3))
    # corner x edge, written out (np.cross on (4C, 3) arrays is mostly axis bookkeeping)
    return np.vstack([fx, fy, fz, cy * fz - cz * fy, cz * fx - cx * fz, cx * fy - cy * fx])


def contact_wrench_generators(contact: Contact) -> np.ndarray:
    """Generators of the contact wrench cone in the contact frame at p_c.

    They depend only on the contact's friction and shape, so they are built once per shape
    (cached by friction and half extents) and moved to the world frame with a wrench transform
    by the callers (:func:`~dcm_gym.contacts.qp.stance_generators`).

    Args:
        contact: the contact.

    Returns:
        (6, 16) for a rectangle (4 corners x 4 pyramid edges, corner-major) or (6, 4) for a point
        contact (zero torque); each column has unit normal force. Read-only (shared).
    """
    key = _shape_key(contact)
    gens = _GENERATORS.get(key)
    if gens is None:
        gens = _local_generators(contact.friction, np.asarray(contact.local_corners, dtype=float))
        gens.setflags(write=False)
        _remember(_GENERATORS, key, gens)
    return gens


def rectangle_wrench_cone_faces(half_extents, friction: float) -> np.ndarray:
    """Closed-form face (halfspace) form of a rectangle's contact wrench cone.

    The cone spanned by the corner pyramids equals ``{w : H @ w <= 0}`` with the 16 rows of
    Caron, Pham and Nakamura, "Stability of surface contacts for humanoid robots", ICRA 2015
    (``|f_x|, |f_y| <= mu f_z``; ``|tau_x| <= Y f_z``; ``|tau_y| <= X f_z``; and the two
    yaw-torque bounds, each a maximum of 4 linear forms).

    Args:
        half_extents: ``(X, Y)`` in m.
        friction: mu > 0.

    Returns:
        (16, 6) array H in the contact frame at the rectangle's centre.
    """
    he = as_float_array("half_extents", half_extents, (2,))
    if np.any(he <= 0.0):
        raise OutOfRangeError(f"half_extents: must be > 0 m, got {he.tolist()}")
    big_x, big_y = float(he[0]), float(he[1])
    mu = positive_scalar("friction", friction)
    rows = [
        [1, 0, -mu, 0, 0, 0],
        [-1, 0, -mu, 0, 0, 0],
        [0, 1, -mu, 0, 0, 0],
        [0, -1, -mu, 0, 0, 0],
        [0, 0, -big_y, 1, 0, 0],
        [0, 0, -big_y, -1, 0, 0],
        [0, 0, -big_x, 0, 1, 0],
        [0, 0, -big_x, 0, -1, 0],
    ]
    s = mu * (big_x + big_y)
    for sa in (1.0, -1.0):
        for sb in (1.0, -1.0):
            # tau_z >= -s f_z + |Y f_x - mu tau_x| + |X f_y - mu tau_y|
            rows.append([sa * big_y, sb * big_x, -s, -sa * mu, -sb * mu, -1.0])
            # tau_z <= s f_z - |Y f_x + mu tau_x| - |X f_y + mu tau_y|
            rows.append([sa * big_y, sb * big_x, -s, sa * mu, sb * mu, 1.0])
    return np.array(rows, dtype=float)


def contact_wrench_faces(contact: Contact) -> tuple[np.ndarray, np.ndarray]:
    """Face form of a contact's wrench cone in the contact frame: ``H w <= 0``, ``E w = 0``.

    Args:
        contact: the contact.

    Returns:
        ``(H, E)``: inequality rows (m, 6) and equality rows (q, 6); a point contact has the
        4 pyramid faces and ``tau = 0`` as 3 equalities, a rectangle the 16 rows of
        :func:`rectangle_wrench_cone_faces` and no equality.
    """
    key = _shape_key(contact)
    cached = _FACES.get(key)
    if cached is not None:
        return cached[0].copy(), cached[1].copy()
    faces = _contact_wrench_faces(contact)
    _remember(_FACES, key, faces)
    return faces[0].copy(), faces[1].copy()


def _contact_wrench_faces(contact: Contact) -> tuple[np.ndarray, np.ndarray]:
    if contact.is_point:
        h = np.zeros((4, 6))
        h[:, :3] = friction_pyramid_faces(contact.friction)
        e = np.zeros((3, 6))
        e[:, 3:] = np.eye(3)
        return h, e
    return rectangle_wrench_cone_faces(contact.half_extents, contact.friction), np.zeros((0, 6))
