"""Grasp map G_sigma(x) of eq. (33): contact wrenches -> total wrench at the CoM."""

from __future__ import annotations

import numpy as np

from dcm_gym._validation import as_point
from dcm_gym.contacts.contact import Contact, Stance

__all__ = ["skew", "contact_grasp_matrix", "grasp_matrix"]


def skew(vector) -> np.ndarray:
    """Cross-product matrix: ``skew(a) @ b == np.cross(a, b)``; (3,) -> (3, 3)."""
    a = np.asarray(vector, dtype=float)
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def contact_grasp_matrix(contact: Contact, x) -> np.ndarray:
    """Block ``G_k(x) = [[R_k, 0], [skew(p_k - x) R_k, R_k]]`` of eq. (33), (6, 6).

    Maps a contact wrench ``[f_k; tau_k]`` (contact frame, at p_k) to the wrench about the point
    ``x`` in world axes.

    Args:
        contact: the contact.
        x: reference point (the CoM) in the world frame, in m, (3,).
    """
    xa = as_point("x", x)
    rot = contact.rotation
    out = np.zeros((6, 6))
    out[:3, :3] = rot
    out[3:, :3] = skew(contact.position - xa) @ rot
    out[3:, 3:] = rot
    return out


def grasp_matrix(stance: Stance, x) -> np.ndarray:
    """Grasp map ``G_sigma(x) = [G_1(x) ... G_K(x)]`` of eq. (33), (6, 6K).

    ``w_x = G_sigma(x) @ w_sigma`` with the contact wrenches stacked in stance order.

    Args:
        stance: the stance.
        x: CoM position in the world frame, in m, (3,).
    """
    xa = as_point("x", x)
    return np.hstack([contact_grasp_matrix(c, xa) for c in stance])
