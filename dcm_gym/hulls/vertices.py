"""Extreme points of a bounded hull (32) without Algorithm 1's N 2^(N-1) enumeration.

The bounded hull is the projection ``Q = {a @ P : a ∈ O_A}`` of the coefficient polytope
``O_A = {lo <= a <= hi, Σ a = 1}``. Its support function in a direction c is a linear program
over ``O_A`` that a greedy fill solves exactly: start from ``a = lo`` and hand the remaining
budget ``1 - Σ lo`` to the coordinates in decreasing order of ``p_i · c``, each up to ``hi_i``.

The hull is found by facet expansion with this oracle:

1. The affine hull of ``Q`` is known in closed form: with F the coordinates whose bounds are not
   degenerate, ``aff(Q) = p(lo') + span{p_i - p_j : i, j ∈ F}`` (unless the plane only touches the
   box, when Q is a point). Its dimension r (0 to 3) is the numerical rank of those differences;
   the hull is computed in r-dimensional coordinates of that subspace, so flat, line and point
   hulls need no special treatment beyond r.
2. Seed points: support points for ± every axis of the subspace; while they do not span it,
   query the normal of their span (both signs). A direction along which Q is thinner than the
   tolerance is dropped from the subspace.
3. Repeat: take the convex hull of the points found (Qhull), query the support point for every
   facet normal; a facet is final when no point of Q lies beyond it by more than the tolerance.
   Stop when every facet is final. Then ``Conv(points) ⊆ Q ⊆ ∩ facet half-spaces = Conv(points)``,
   so the hull vertices are exactly the extreme points of Q (up to the tolerance).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError, SolverError
from dcm_gym.hulls.algorithm1 import validate_coefficient_bounds

__all__ = ["bounded_hull_vertices", "support_points", "DEFAULT_TOLERANCE"]

#: Relative tolerance (fraction of the point set's extent) for ranks and facet progress.
DEFAULT_TOLERANCE = 1e-9
_MAX_ROUNDS = 200


def _greedy_fill(weights: np.ndarray, lo: np.ndarray, width: np.ndarray, budget: float):
    """Maximizers of ``weights[k] · a`` over ``O_A``, one row per direction (k, N)."""
    order = np.argsort(-weights, axis=1, kind="stable")
    caps = width[order]
    before = np.cumsum(caps, axis=1) - caps
    fill = np.clip(budget - before, 0.0, caps)
    a = np.empty_like(weights)
    np.put_along_axis(a, order, fill, axis=1)
    a += lo
    return a


def support_points(P, lower, upper, directions) -> np.ndarray:
    """Points of the bounded hull (32) that maximize ``c · q`` for each direction c.

    Args:
        P: points as rows, shape (N, d).
        lower: lower coefficient bounds, shape (N,).
        upper: upper coefficient bounds, shape (N,).
        directions: directions c as rows, shape (k, d).

    Returns:
        Array (k, d) of maximizers (on ties, one point of the maximizing face).
    """
    lo, hi = validate_coefficient_bounds(lower, upper)
    points = as_float_array("P", P, (lo.size, None))
    dirs = as_float_array("directions", directions, (None, points.shape[1]))
    a = _greedy_fill(dirs @ points.T, lo, hi - lo, 1.0 - float(lo.sum()))
    return a @ points


def _dedupe(points: np.ndarray, scale: float) -> np.ndarray:
    """Remove points closer than about 1e-12 * scale to an earlier one (keeps order of first)."""
    if len(points) <= 1:
        return points
    key = np.round(points / (scale * 1e-12 + 1e-300))
    _, index = np.unique(key, axis=0, return_index=True)
    return points[np.sort(index)]


def bounded_hull_vertices(P, lower, upper, *, tol: float = DEFAULT_TOLERANCE) -> np.ndarray:
    """Extreme points of the bounded hull (32), by support-function facet expansion.

    The same hull as ``Conv(bounded_hull_points(P, lower, upper))`` (Algorithm 1), computed
    without enumerating its ``N 2^(N-1)`` candidates (see the module docstring). Works for
    degenerate hulls: flat (walking on flat ground), line and point.

    Args:
        P: the N points as rows, shape (N, d), d >= 1 (3 for CoM waypoints), in m.
        lower: lower coefficient bounds, shape (N,), each >= 0.
        upper: upper coefficient bounds, shape (N,), ``lower <= upper``.
        tol: relative tolerance (fraction of the hull's extent) below which a point beyond a
            facet, or a thickness, counts as zero.

    Returns:
        Array (K, d): the extreme points (K = 1 for a point hull, 2 for a segment).

    Raises:
        EmptyBoundedHullError, InvalidArgumentError: as
            :func:`~dcm_gym.hulls.algorithm1.bounded_simplex_vertices`.
        SolverError: the expansion did not settle (not expected; reports the round count).
    """
    lo, hi = validate_coefficient_bounds(lower, upper)
    points = as_float_array("P", P, (lo.size, None))
    if not (np.isfinite(tol) and 0.0 < tol < 1e-2):
        raise InvalidArgumentError(f"tol: must lie in (0, 0.01), got {tol}")
    dim = points.shape[1]
    width = hi - lo
    budget = 1.0 - float(lo.sum())

    def support(directions: np.ndarray) -> np.ndarray:
        return _greedy_fill(directions @ points.T, lo, width, budget) @ points

    anchor = support(np.zeros((1, dim)))[0]
    free = np.flatnonzero(width > 0.0)
    spread = float(np.ptp(points, axis=0).max()) if len(points) > 1 else 0.0
    if (
        free.size < 2
        or budget <= 0.0
        or float(width.sum()) - budget <= 0.0
        or spread == 0.0
        or dim == 0
    ):
        return anchor[None, :]
    # Affine hull of Q: span of p_i - p_j over the free coordinates (step 1).
    differences = points[free[1:]] - points[free[0]]
    _, singular, vt = np.linalg.svd(differences, full_matrices=False)
    rank = int(np.sum(singular > tol * spread))
    basis = vt[:rank].T  # (d, r), orthonormal columns
    if rank == 0:
        return anchor[None, :]

    # Step 2: seeds spanning the subspace; drop directions along which Q is too thin.
    found = support(np.vstack([basis.T, -basis.T]))
    extent = float(np.ptp(found @ basis, axis=0).max())
    if extent <= 1e-12 * max(1.0, float(np.abs(points).max())):  # a point up to rounding
        return anchor[None, :]
    for _ in range(rank + 1):
        coords = (found - anchor) @ basis
        centred = coords - coords.mean(axis=0)
        _, s, vt_local = np.linalg.svd(centred, full_matrices=True)
        local_rank = int(np.sum(s > tol * extent))
        if local_rank == basis.shape[1]:
            break
        normals = vt_local[local_rank:]  # directions (in subspace coords) not yet spanned
        probe = support(np.vstack([normals @ basis.T, -(normals @ basis.T)]))
        thickness = np.ptp(np.vstack([coords, (probe - anchor) @ basis]) @ normals.T, axis=0)
        found = np.vstack([found, probe])
        thin = thickness <= tol * extent
        if np.any(thin):  # Q is flat along these directions: remove them from the subspace
            keep = np.vstack([vt_local[:local_rank], normals[~thin]])
            basis = basis @ keep.T
    rank = basis.shape[1]
    found = _dedupe(found, extent)
    if rank == 1:
        coords = ((found - anchor) @ basis)[:, 0]
        ends = found[[int(np.argmin(coords)), int(np.argmax(coords))]]
        return _dedupe(ends, extent)

    # Step 3: facet expansion.
    threshold = tol * extent
    for _ in range(_MAX_ROUNDS):
        coords = (found - anchor) @ basis
        try:
            hull = ConvexHull(coords)
        except QhullError as exc:  # pragma: no cover - the seeds span the subspace
            raise SolverError(f"bounded_hull_vertices: Qhull failed ({exc})") from None
        normals = hull.equations[:, :rank]
        offsets = hull.equations[:, rank]
        candidates = support(normals @ basis.T)
        excess = np.einsum("ij,ij->i", (candidates - anchor) @ basis, normals) + offsets
        moved = excess > threshold
        if not np.any(moved):
            return found[hull.vertices]
        found = _dedupe(np.vstack([found[hull.vertices], candidates[moved]]), extent)
    raise SolverError(  # pragma: no cover
        f"bounded_hull_vertices: facet expansion did not settle after {_MAX_ROUNDS} rounds"
    )
