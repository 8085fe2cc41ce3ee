"""The paper's Fig. 2-style example: a 7-waypoint walking-like VRP sequence."""

from __future__ import annotations

import numpy as np

from dcm_gym.dcm.interpolation import Smoothstep
from dcm_gym.dcm.time_constant import time_constant
from dcm_gym.dcm.trajectory import Trajectory

__all__ = ["EXAMPLE_VRPS", "example_trajectory"]

EXAMPLE_VRPS = np.array(
    [
        [0.0, 0.0, 0.9],
        [0.0, -0.1, 0.9],
        [0.2, -0.1, 0.9],
        [0.3, 0.1, 0.9],
        [0.5, 0.1, 0.92],
        [0.6, -0.1, 0.88],
        [0.7, 0.0, 0.9],
    ]
)
"""VRP waypoints of the example, in m (world frame, z up)."""


def example_trajectory(phase_duration: float = 0.75, order: int = 5) -> Trajectory:
    """Trajectory through :data:`EXAMPLE_VRPS` with equal phases (Fig. 2 of the paper).

    Args:
        phase_duration: duration of each of the 6 phases, in s.
        order: smoothstep order of the VRP interpolation (12).

    Returns:
        The trajectory with ``x_s = v_1``, ``ξ_f = v_n`` and ``b = time_constant(0.9)``.
    """
    return Trajectory(
        EXAMPLE_VRPS,
        xi_f=EXAMPLE_VRPS[-1],
        x_s=EXAMPLE_VRPS[0],
        durations=np.full(len(EXAMPLE_VRPS) - 1, phase_duration),
        b=time_constant(0.9),
        interp=Smoothstep(order),
    )
