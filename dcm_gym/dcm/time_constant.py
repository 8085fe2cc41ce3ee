"""The DCM time constant b of Section II."""

from __future__ import annotations

import math

from dcm_gym._validation import positive_scalar

__all__ = ["time_constant", "GRAVITY"]

GRAVITY = 9.81
"""Default gravitational acceleration, in m/s^2."""


def time_constant(delta_z: float, gravity: float = GRAVITY) -> float:
    """Time constant ``b = sqrt(delta_z / g)`` of the DCM dynamics (1)-(3).

    Args:
        delta_z: height of the CoM above the VRP at rest (the paper's Δz), in m, > 0.
        gravity: gravitational acceleration magnitude, in m/s^2, > 0.

    Returns:
        b in s.
    """
    return math.sqrt(positive_scalar("delta_z", delta_z) / positive_scalar("gravity", gravity))
