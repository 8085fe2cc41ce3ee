"""The generators of a stance's contact wrenches about a reference point.

Each contact's wrench-cone generators (unit normal force, :mod:`dcm_gym.contacts.cones`) are
turned into the world frame and moved to the reference ``p_ref``: ``[f; (tau - p_ref x f) / L]``,
the columns of :func:`~dcm_gym.contacts.qp.stance_generators` about p_ref, which span the
wrench set of :class:`~dcm_gym.contacts.polytope.WrenchPolytope`.
"""

from __future__ import annotations

import numpy as np

from dcm_gym.contacts.cones import contact_wrench_generators
from dcm_gym.contacts.contact import Stance

__all__: list[str] = []


def _skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrix: ``_skew(v) @ u = v x u``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _wrench_columns(stance: Stance, reference: np.ndarray, torque_scale: float) -> np.ndarray:
    """Generators of the stance's wrenches about ``reference``, one per row: (n, 6).

    ``[f; (tau - p_ref x f) / L]`` of every contact's cone generator (unit normal force), the
    columns of :func:`~dcm_gym.contacts.qp.stance_generators` moved to the reference, built
    per contact from the contact-frame generators (wrench transform with the arm
    ``p_c - p_ref``; no cache, nothing else needs them about p_ref).
    """
    blocks = [contact_wrench_generators(contact) for contact in stance]
    counts = {b.shape[1] for b in blocks}
    rot = np.array([contact.rotation for contact in stance])  # (K, 3, 3)
    arms = stance.positions - reference  # (K, 3)
    if len(counts) == 1:  # all contacts of one kind (all rectangles): one batched product
        local = np.array(blocks)  # (K, 6, m)
        force = rot @ local[:, :3]  # (K, 3, m)
        torque = rot @ local[:, 3:]
        torque[:, 0] += arms[:, 1, None] * force[:, 2] - arms[:, 2, None] * force[:, 1]
        torque[:, 1] += arms[:, 2, None] * force[:, 0] - arms[:, 0, None] * force[:, 2]
        torque[:, 2] += arms[:, 0, None] * force[:, 1] - arms[:, 1, None] * force[:, 0]
        out = np.concatenate([force, torque], axis=1).transpose(0, 2, 1).reshape(-1, 6)
    else:
        out = np.empty((sum(b.shape[1] for b in blocks), 6))
        start = 0
        for k, local in enumerate(blocks):
            end = start + local.shape[1]
            force = rot[k] @ local[:3]
            out[start:end, :3] = force.T
            out[start:end, 3:] = (rot[k] @ local[3:] + _skew(arms[k]) @ force).T
            start = end
    if torque_scale != 1.0:
        out[:, 3:] /= torque_scale
    return out
