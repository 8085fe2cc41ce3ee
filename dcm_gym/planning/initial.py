"""Initial VRP waypoints V_ini of Section VI: the rest VRPs repeated by the waypoint map."""

from __future__ import annotations

import numpy as np

from dcm_gym.planning.rest import rest_vrps

__all__ = ["initial_waypoints", "boundary_points"]


def initial_waypoints(scenario) -> np.ndarray:
    """V_ini: the rest VRP of each waypoint's stance, (n, 3), world frame, m.

    The paper builds ``V_ini = [v1 v1 v2 v2 v3 v4 v4]`` for the map ``[0, 0, 1, 1, 2, 3, 3]``.

    Args:
        scenario: the scenario (``.waypoint_stances`` selects the rows of the rest VRPs (36)).

    Returns:
        The initial waypoints, a fresh array.
    """
    return rest_vrps(scenario)[np.asarray(scenario.waypoint_stances, dtype=np.int64)]


def boundary_points(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The paper's boundary choice ``(xi_f, x_s) = (v_n, v_1)`` of Section V.

    Args:
        V: VRP waypoints (n, 3).

    Returns:
        ``(xi_f, x_s)``, each (3,).
    """
    return V[-1].copy(), V[0].copy()
