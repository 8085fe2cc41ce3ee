"""Bounded convex hulls of CoM waypoints (paper Section IV).

- Algorithm 1 (:func:`bounded_simplex_vertices`, :func:`bounded_hull_points`) and a fast exact
  extreme-point method (:func:`bounded_hull_vertices`) for the bounded hull of eq. (32).
- Sound and tight bounds of the XC entries of eq. (28) over a box of phase durations
  (:func:`com_coefficient_bounds`).
- Hull geometry (:func:`hull_volume`, :func:`points_in_hull`) and the CoM waypoint hulls
  (:func:`com_waypoint_hull_points`, :class:`WaypointHulls`).
- Figures of Section IV: :func:`dcm_gym.hulls.figures.write_hull_figures` (imported on demand;
  needs matplotlib).
"""

from __future__ import annotations

from dcm_gym.hulls.algorithm1 import (
    EmptyBoundedHullError,
    bounded_hull_points,
    bounded_simplex_vertices,
    coefficient_vertices,
)
from dcm_gym.hulls.bounds import com_coefficient_bounds
from dcm_gym.hulls.geometry import (
    WaypointHulls,
    affine_hull,
    com_waypoint_hull_points,
    hull_volume,
    points_in_hull,
    trajectory_hull_points,
)
from dcm_gym.hulls.vertices import bounded_hull_vertices, support_points

__all__ = [
    "EmptyBoundedHullError",
    "WaypointHulls",
    "affine_hull",
    "bounded_hull_points",
    "bounded_hull_vertices",
    "bounded_simplex_vertices",
    "coefficient_vertices",
    "com_coefficient_bounds",
    "com_waypoint_hull_points",
    "hull_volume",
    "points_in_hull",
    "support_points",
    "trajectory_hull_points",
]
