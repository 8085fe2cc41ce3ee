"""Small vector helpers shared by the planning core and the simulation."""

from __future__ import annotations

import numpy as np

__all__ = ["cross"]


def cross(a, b) -> np.ndarray:
    """Row-wise cross product of (..., 3) arrays, broadcast.

    Much faster than ``np.cross`` on small arrays (no axis handling).
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)
