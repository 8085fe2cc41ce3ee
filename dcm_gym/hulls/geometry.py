"""Hull geometry: volumes, point-in-hull tests, and the CoM waypoint hulls of Section IV.

- :func:`trajectory_hull_points`: the generating points of H_x, eq. (29).
- :func:`com_waypoint_hull_points`: the bounded hulls H_{x_i} of Section IV, row i of the XC
  coefficient bounds applied to ``[V; ξ_f; x_s]`` by Algorithm 1.
- :func:`hull_volume`, :func:`points_in_hull`: robust to flat, line and point hulls.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from dcm_gym._validation import as_float_array, as_point, as_points
from dcm_gym.errors import InvalidArgumentError, ShapeError
from dcm_gym.hulls.algorithm1 import _enumerate_vertices, validate_coefficient_bounds

__all__ = [
    "affine_hull",
    "hull_volume",
    "points_in_hull",
    "trajectory_hull_points",
    "stacked_boundary_points",
    "com_waypoint_hull_points",
    "WaypointHulls",
]

_RANK_TOLERANCE = 1e-10
#: Differences below this fraction of the coordinates' magnitude are rounding noise.
_NOISE = 1e-12
#: Entries of the query-by-facet distance array evaluated at once in points_in_hull.
_CHUNK_ENTRIES = 1 << 22


def affine_hull(points, tol: float = _RANK_TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
    """Affine hull of a point set: ``(origin (d,), basis (d, r))`` with orthonormal columns.

    Args:
        points: points as rows, shape (k, d), k >= 1.
        tol: singular values below ``tol * extent`` (the largest coordinate range) count as
            zero; spreads below 1e-12 of the coordinates' magnitude are rounding noise.

    Returns:
        The centroid and an orthonormal basis of the directions the points span (r <= d).
    """
    pts = as_float_array("points", points, (None, None))
    if pts.shape[0] == 0:
        raise ShapeError("points: need at least one point")
    origin = pts.mean(axis=0)
    centred = pts - origin
    extent = float(np.ptp(pts, axis=0).max()) if pts.size else 0.0
    noise = _NOISE * max(1.0, float(np.abs(pts).max())) if pts.size else 0.0
    if extent <= noise:
        return origin, np.zeros((pts.shape[1], 0))
    _, singular, vt = np.linalg.svd(centred, full_matrices=False)
    rank = int(np.sum(singular > (tol * extent + noise) * np.sqrt(pts.shape[0])))
    return origin, vt[:rank].T


def hull_volume(points) -> float:
    """Volume of the convex hull of points in R^d (m^3 for CoM points), 0.0 if degenerate.

    Args:
        points: points as rows, shape (k, d), d >= 1. Fewer than d + 1 points, or points in a
            lower-dimensional affine subspace (relative tolerance 1e-10), give 0.0.

    Returns:
        The d-dimensional volume (length for d = 1, area for d = 2).
    """
    pts = as_float_array("points", points, (None, None))
    dim = pts.shape[1]
    if dim == 0:
        raise ShapeError("points: need at least one coordinate")
    if pts.shape[0] < dim + 1:
        return 0.0
    _, basis = affine_hull(pts)
    if basis.shape[1] < dim:
        return 0.0
    if dim == 1:
        return float(np.ptp(pts[:, 0]))
    try:
        return float(ConvexHull(pts).volume)
    except QhullError:  # nearly flat beyond the rank test: the volume is at rounding level
        return 0.0


def points_in_hull(points, hull_points, tol: float = 1e-9) -> np.ndarray:
    """Whether each point lies in the convex hull of ``hull_points`` (flat/line/point hulls too).

    Args:
        points: query points as rows, shape (k, d).
        hull_points: points whose convex hull is tested, shape (m, d), m >= 1.
        tol: distance tolerance, scaled by ``max(extent, 1)`` where extent is the hull's
            largest coordinate range (so an absolute tolerance, in m, for hulls under 1 m).

    Returns:
        Boolean array (k,).
    """
    hull = as_float_array("hull_points", hull_points, (None, None))
    if hull.shape[0] == 0:
        raise ShapeError("hull_points: need at least one point")
    query = as_float_array("points", points, (None, hull.shape[1]))
    if not (np.isfinite(tol) and tol >= 0.0):
        raise InvalidArgumentError(f"tol: must be a finite number >= 0, got {tol}")
    slack = tol * max(float(np.ptp(hull, axis=0).max()), 1.0)
    origin, basis = affine_hull(hull)
    offset = query - origin
    coords = offset @ basis
    off_plane = np.linalg.norm(offset - coords @ basis.T, axis=1)
    inside = off_plane <= slack
    rank = basis.shape[1]
    if rank == 0:
        return inside
    hull_coords = (hull - origin) @ basis
    if rank == 1:
        lo, hi = hull_coords[:, 0].min(), hull_coords[:, 0].max()
        return inside & (coords[:, 0] >= lo - slack) & (coords[:, 0] <= hi + slack)
    try:
        equations = ConvexHull(hull_coords).equations
    except QhullError as exc:  # pragma: no cover - rank test makes the set full-dimensional
        raise InvalidArgumentError(f"hull_points: Qhull failed on the hull ({exc})") from None
    chunk = max(1, _CHUNK_ENTRIES // len(equations))  # bound the (k, facets) work array
    for start in range(0, len(coords), chunk):
        part = slice(start, start + chunk)
        distances = coords[part] @ equations[:, :rank].T + equations[:, rank]
        inside[part] &= np.all(distances <= slack, axis=1)
    return inside


def stacked_boundary_points(V, xi_f, x_s) -> np.ndarray:
    """``[V; ξ_fᵀ; x_sᵀ]``, shape (n + 2, 3): the points multiplied by XC in eq. (28).

    Args:
        V: VRP waypoints as rows, shape (n, 3), in m (world frame).
        xi_f: final DCM ξ_f, shape (3,), in m.
        x_s: CoM start x_s, shape (3,), in m.
    """
    vrps = as_points("V", V)
    if vrps.shape[0] == 0:
        raise ShapeError("V: need at least one waypoint")
    return np.vstack([vrps, as_point("xi_f", xi_f), as_point("x_s", x_s)])


def trajectory_hull_points(V, xi_f, x_s) -> np.ndarray:
    """Generating points of the CoM trajectory hull H_x of eq. (29), shape (n + 2, 3)."""
    return stacked_boundary_points(V, xi_f, x_s)


@lru_cache(maxsize=256)
def _row_vertices(lower: bytes, upper: bytes) -> np.ndarray:
    """Algorithm 1 vertices of one bound row, cached by the rows' bytes (read-only result)."""
    vertices = _enumerate_vertices(np.frombuffer(lower), np.frombuffer(upper))
    vertices.setflags(write=False)
    return vertices


class WaypointHulls:
    """Precomputed Algorithm 1 vertices for every CoM waypoint (rows of the XC bounds).

    Built once per bound set; :meth:`points` then gives each waypoint's hull points for any
    ``(V, ξ_f, x_s)`` with one matrix product per waypoint.

    Args:
        lower: lower bounds of XC, shape (n, n + 2) (see ``com_coefficient_bounds``).
        upper: upper bounds of XC, shape (n, n + 2).

    Attributes:
        coefficient_vertices: list of n read-only arrays (M_i, n + 2), the vertices ``O`` of
            each row (cached per bound row, so building it again for the same bounds is free).
    """

    def __init__(self, lower, upper) -> None:
        lo = as_float_array("lower", lower, (None, None))
        hi = as_float_array("upper", upper, (None, None))
        if lo.shape[1] != lo.shape[0] + 2:
            raise ShapeError(f"lower: expected shape (n, n + 2), got {lo.shape}")
        if hi.shape != lo.shape:
            raise ShapeError(f"upper: expected shape {lo.shape} like lower, got {hi.shape}")
        vertices = []
        for i in range(lo.shape[0]):
            row_lo, row_hi = validate_coefficient_bounds(lo[i], hi[i])
            vertices.append(_row_vertices(row_lo.tobytes(), row_hi.tobytes()))
        self.coefficient_vertices: list[np.ndarray] = vertices
        self.n_waypoints = lo.shape[0]

    def points(self, V, xi_f, x_s) -> list[np.ndarray]:
        """Hull points of every CoM waypoint: list of n arrays (M_i, 3), in m."""
        stacked = stacked_boundary_points(V, xi_f, x_s)
        if stacked.shape[0] != self.n_waypoints + 2:
            raise ShapeError(
                f"V: expected {self.n_waypoints} waypoints to match the bounds, "
                f"got {stacked.shape[0] - 2}"
            )
        return [vertices @ stacked for vertices in self.coefficient_vertices]


def com_waypoint_hull_points(V, xi_f, x_s, lower, upper) -> list[np.ndarray]:
    """Bounded hulls H_{x_i} of the CoM waypoints (Section IV) by Algorithm 1.

    Args:
        V: VRP waypoints as rows, shape (n, 3), in m.
        xi_f: final DCM ξ_f, shape (3,), in m.
        x_s: CoM start x_s, shape (3,), in m.
        lower: lower bounds of the XC entries, shape (n, n + 2).
        upper: upper bounds of the XC entries, shape (n, n + 2).

    Returns:
        List of n arrays (M_i, 3); ``Conv`` of the i-th is H_{x_i}, which contains every CoM
        waypoint x_i(τ) of eq. (30) for durations τ within the bounds' box.
    """
    return WaypointHulls(lower, upper).points(V, xi_f, x_s)
