"""Extreme points of a bounded hull (32) without Algorithm 1's N 2^(N-1) enumeration.

The bounded hull is the projection ``Q = {a @ P : a ∈ O_A}`` of the coefficient polytope
``O_A = {lo <= a <= hi, Σ a = 1}``. Its support function in a direction c is a linear program
over ``O_A`` that a greedy fill solves exactly: start from ``a = lo`` and hand the remaining
budget ``1 - Σ lo`` to the coordinates in decreasing order of ``p_i · c``, each up to ``hi_i``.

1. Affine hull. With F the coordinates whose bounds are not degenerate,
   ``aff(Q) = p(lo') + span{p_i - p_j : i, j ∈ F}`` (unless the plane only touches the box, when
   Q is a point). Its dimension r is the numerical rank of those differences; the hull is
   computed in r-dimensional coordinates of that subspace, so flat (walking on flat ground),
   line and point hulls are ordinary cases. Support points for ± every axis seed the work; a
   direction along which Q is thinner than the tolerance is dropped from the subspace.
2. ``method="facets"`` (default, r = 2 or 3). Every edge of ``O_A`` runs along some
   ``e_i - e_j``, so every facet normal of Q is the normal of a triangle (r = 3) or segment
   (r = 2) of the points ``p_i``. For each such candidate the maximizing face is read off the
   sorted weights (above the margin: at the upper bound; the tie group at the margin shares the
   rest); faces of facet dimension are kept and their vertices enumerated exactly (the r! fill
   orders of the tie group, or a 2-D bounded hull of a larger tie group). Every vertex of Q
   lies on a facet, so the union is exactly the vertex set: O(N^3) candidates, no Qhull. A
   vertex is found once from each of its facets, by sums that round differently; the copies
   are merged by the coefficient vertex they come from (which bounds are active), which is
   exact, not by their rounded coordinates.
3. ``method="expansion"`` (any r). Repeat: Qhull of the points found, one support query per
   facet normal; a facet is final when no point of Q lies beyond it by more than the
   tolerance. When every facet is final, ``Conv(points) ⊆ Q ⊆ ∩ facet half-spaces =
   Conv(points)``, so the hull vertices are exactly the extreme points of Q.
"""

from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError, SolverError
from dcm_gym.hulls.algorithm1 import _enumerate_vertices, validate_coefficient_bounds
from dcm_gym.hulls.geometry import affine_hull

__all__ = ["bounded_hull_vertices", "support_points", "DEFAULT_TOLERANCE"]

#: Relative tolerance (fraction of the point set's extent) for ranks and facet progress.
DEFAULT_TOLERANCE = 1e-9
_MAX_ROUNDS = 200
#: A coefficient within this of a bound is at the bound (coefficients lie in [0, 1]).
_AT_BOUND = 1e-12


def _greedy_fill(weights: np.ndarray, lo: np.ndarray, width: np.ndarray, budget: float):
    """Maximizers of ``weights[k] · a`` over ``O_A``, one row per direction (k, N)."""
    order = np.argsort(-weights, axis=1)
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
    """Remove points within about 1e-12 * scale (each coordinate) of an earlier one.

    Pairs are compared directly (neighbours along a generic projection), not by rounding the
    coordinates to a grid: two copies that differ by rounding can fall on either side of a
    grid step. Keeps the order of the points kept.
    """
    if len(points) <= 1:
        return points
    close = scale * 1e-12 + 1e-300
    dim = points.shape[1]
    centred = points - points[0]
    generic = (np.sqrt(2.0) * np.arange(1, dim + 1)) % 1.0  # entries in (0, 1)
    projection = centred @ generic
    order = np.argsort(projection, kind="stable")
    ranked = projection[order]
    # |u · (p - q)| <= |u|_1 * close <= d * close for two close points p, q (+ rounding)
    reach = dim * (close + 4.0 * np.finfo(float).eps * float(np.abs(centred).max()))
    stop = np.searchsorted(ranked, ranked + reach, side="right")
    count = stop - np.arange(len(points)) - 1
    if not np.any(count):
        return points
    first = np.repeat(np.arange(len(points)), count)
    second = first + 1 + np.arange(first.size) - np.repeat(np.cumsum(count) - count, count)
    near = np.all(np.abs(points[order[first]] - points[order[second]]) <= close, axis=1)
    keep = np.ones(len(points), dtype=bool)
    keep[np.maximum(order[first[near]], order[second[near]])] = False
    return points[keep]


@lru_cache(maxsize=64)
def _combinations(m: int, k: int) -> np.ndarray:
    """All k-subsets of range(m) as rows (cached, read-only)."""
    out = np.array(list(itertools.combinations(range(m), k)), dtype=np.intp).reshape(-1, k)
    out.setflags(write=False)
    return out


def _box_plane_vertices(width: np.ndarray, budget: float) -> np.ndarray:
    """Vertices of ``{0 <= f <= width, Σ f = budget}`` (budget > 0), by Algorithm 1."""
    return _enumerate_vertices(np.zeros_like(width), width / budget) * budget


def _extreme_rows(points: np.ndarray) -> np.ndarray:
    """Indices of the extreme points of a small set in a plane or on a line (a face's points)."""
    origin, basis = affine_hull(points)
    if basis.shape[1] == 0:
        return np.array([0])
    coords = (points - origin) @ basis
    if basis.shape[1] == 1:
        return np.array([int(np.argmin(coords[:, 0])), int(np.argmax(coords[:, 0]))])
    try:
        return ConvexHull(coords).vertices
    except QhullError:  # pragma: no cover - affine_hull reported a full-dimensional set
        return np.arange(len(points))


def _facet_vertices(points, lo, width, budget, basis, tol) -> np.ndarray | None:
    """Extreme points of the bounded hull from its facets, found combinatorially (r = 2, 3).

    Coordinates with identical points are merged (their widths add up); the facets' vertices
    are then vertices of the merged coefficient polytope, and each vertex of the hull has
    exactly one of them as preimage (an edge of that polytope runs along ``e_i - e_j`` and
    moves the point by a multiple of ``p_i - p_j`` != 0). A vertex lies on at least r facets
    and is found from each, by sums that round differently, so the rows are identified by
    their combinatorial key (:func:`_distinct_vertices`) rather than by their coordinates.
    Returns None if no facet was found (numerically unexpected; the caller falls back to the
    facet expansion).
    """
    free = width > 0.0
    unique, inverse = np.unique(points[free], axis=0, return_inverse=True)
    merged = np.bincount(inverse.ravel(), weights=width[free], minlength=len(unique))
    coefficients = _facet_coefficients(unique, merged, budget, basis, tol)
    if coefficients is None:
        return None
    coefficients = _distinct_vertices(coefficients, merged, budget)
    if coefficients is None:  # pragma: no cover - a row with two coordinates off their bounds
        return None
    return lo @ points + coefficients @ unique


def _distinct_vertices(coefficients: np.ndarray, caps: np.ndarray, budget: float):
    """One row per vertex of ``{0 <= f <= caps, Σ f = budget}`` among rows found as vertices.

    A vertex has every coordinate at a bound except at most one, so it is named exactly by
    which coordinates are at their upper bound and which one (if any) is in between; the
    in-between value is then ``budget`` minus the upper bounds, one computation per vertex.
    A coordinate within ``_AT_BOUND`` of a bound is at it (the rows come from greedy fills, whose
    last share is rounding noise when the budget runs out exactly at a cap). Keying rows by
    their rounded coordinates instead splits copies whose values straddle a rounding step.

    Returns:
        The distinct rows (K, len(caps)), or None if a row has two coordinates in between.
    """
    upper = coefficients >= caps - _AT_BOUND
    between = ~upper & (coefficients > _AT_BOUND)
    count = between.sum(axis=1)
    if np.any(count > 1):  # pragma: no cover - every row is a greedy fill or a box vertex
        return None
    m = caps.size
    index = np.where(count == 1, np.argmax(between, axis=1), m)
    if m <= 31:  # pack (upper mask, index) into one int64 key per row
        bits = np.int64(1) << np.arange(m, dtype=np.int64)
        keys = (upper @ bits) * np.int64(m + 1) + index
        _, first = np.unique(keys, return_index=True)
    else:
        _, first = np.unique(np.column_stack([upper, index]), axis=0, return_index=True)
    upper, index = upper[first], index[first]
    rows = upper * caps
    rest = budget - rows.sum(axis=1)
    inner = np.flatnonzero(index < m)
    rows[inner, index[inner]] = rest[inner]
    return rows


def _facet_coefficients(unique, merged, budget, basis, tol) -> np.ndarray | None:
    """Coefficient rows (over distinct points) of the facets' vertices (r = 2, 3).

    Every edge of the coefficient polytope runs along some ``e_i - e_j``, so a facet normal c
    of the r-dimensional hull (in the coordinates of ``basis``) has a tie of at least r points
    ``c·p_i = μ`` at the greedy fill's margin: c is the normal of a triangle (r = 3) or of a
    segment (r = 2) of the points. For every such candidate the maximizing face is read off the
    sorted weights (coordinates above the margin at their upper bound, the tie group sharing
    what is left); faces of full facet dimension are kept and their vertices enumerated: the
    r! fill orders of an r-point tie group (an affine bijection onto the facet), or a 2-D
    bounded hull on the tie group (:func:`_face_coefficients`) for larger ties. Every vertex
    of the hull lies on a facet, so the rows cover the vertex set (with repeats).

    Args:
        unique: distinct points as rows, shape (m, d).
        merged: their coefficient widths (upper bounds of the shares), shape (m,), all > 0.
        budget: the total share, ``0 < budget < Σ merged``.
        basis: orthonormal basis (d, r) of the hull's affine subspace.
        tol: relative tolerance (fraction of the extent) of a tie.

    Returns:
        Rows (K, m), or None if no facet was found.
    """
    rank = basis.shape[1]
    y = (unique - unique.mean(axis=0)) @ basis
    m = len(unique)
    scale = float(np.abs(y).max())
    if m < rank + 1 or scale == 0.0:
        return None
    groups = _combinations(m, rank)
    if rank == 3:
        normals = np.cross(y[groups[:, 1]] - y[groups[:, 0]], y[groups[:, 2]] - y[groups[:, 0]])
    else:
        edge = y[groups[:, 1]] - y[groups[:, 0]]
        normals = np.column_stack([-edge[:, 1], edge[:, 0]])
    length = np.linalg.norm(normals, axis=1)
    keep = length > 1e-12 * scale ** (rank - 1)
    normals = normals[keep] / length[keep, None]
    normals = np.vstack([normals, -normals])
    weights = normals @ y.T
    order = np.argsort(-weights, axis=1)
    caps = merged[order]
    before = np.cumsum(caps, axis=1) - caps
    margin = np.sum(before < budget, axis=1) - 1
    rows = np.arange(len(weights))
    mu = weights[rows, order[rows, margin]]
    eps = tol * scale
    tie = np.abs(weights - mu[:, None]) <= eps
    above = weights > mu[:, None] + eps
    remaining = budget - above.astype(float) @ merged
    tie_caps = tie.astype(float) @ merged
    counts = tie.sum(axis=1)
    facet = (counts >= rank) & (remaining > 1e-12) & (remaining < tie_caps - 1e-12)
    if not np.any(facet):
        return None
    # one row per distinct face (the same face is found from every triangle of a larger tie)
    if m <= 31:  # pack (above, tie) masks into one int64 key per face
        bits = np.int64(1) << np.arange(m, dtype=np.int64)
        keys = (above[facet] @ bits) * (np.int64(1) << np.int64(m)) + tie[facet] @ bits
        _, first = np.unique(keys, return_index=True)
    else:
        _, first = np.unique(np.hstack([above[facet], tie[facet]]), axis=0, return_index=True)
    above, tie = above[facet][first], tie[facet][first]
    remaining = budget - above.astype(float) @ merged
    start = above * merged  # the coordinates above the tie group, at their upper bounds
    found = []
    simple = tie.sum(axis=1) == rank
    members = np.argsort(~tie, axis=1, kind="stable")[:, :rank]  # tie members first
    if rank == 3:  # an r-point tie spans a facet only when affinely independent
        span = np.cross(y[members[:, 1]] - y[members[:, 0]], y[members[:, 2]] - y[members[:, 0]])
        simple &= np.linalg.norm(span, axis=1) > 1e-12 * scale**2
    else:
        simple &= np.linalg.norm(y[members[:, 1]] - y[members[:, 0]], axis=1) > 1e-12 * scale
    if np.any(simple):
        members = members[simple]  # (F, r)
        perms = np.array(list(itertools.permutations(range(rank))))
        ordered = members[:, perms]  # (F, r!, r)
        caps = merged[ordered]
        left = np.broadcast_to(remaining[simple][:, None], caps.shape[:2]).copy()
        fills = np.empty_like(caps)
        for step in range(rank):
            fills[:, :, step] = np.minimum(caps[:, :, step], left)
            left -= fills[:, :, step]
        shares = np.repeat(start[simple][:, None, :], len(perms), axis=1)  # (F, r!, m)
        np.put_along_axis(shares, ordered, fills, axis=2)
        found.append(shares.reshape(-1, m))
    for f in np.flatnonzero(~simple):
        members = np.flatnonzero(tie[f])
        share = _face_coefficients(unique[members], merged[members], remaining[f])
        shares = np.repeat(start[f][None, :], len(share), axis=0)
        shares[:, members] = share
        found.append(shares)
    return np.vstack(found)


def _face_coefficients(points: np.ndarray, width: np.ndarray, budget: float) -> np.ndarray:
    """Shares f of the vertices of ``{Σ f_i p_i : 0 <= f <= width, Σ f = budget}`` (a face).

    The face of a tie group lies in a plane or on a line; a planar one is itself a 2-D bounded
    hull and is solved by the same facet enumeration (its edges), a straight one by two support
    points. The points are distinct.
    """
    budget = float(budget)
    _, basis = affine_hull(points)
    lo = np.zeros_like(width)
    if basis.shape[1] == 0:
        return _greedy_fill(np.zeros((1, len(width))), lo, width, budget)
    if basis.shape[1] == 1:
        direction = np.vstack([basis.T, -basis.T]) @ points.T
        return _greedy_fill(direction, lo, width, budget)
    if basis.shape[1] == 2:
        shares = _facet_coefficients(points, width, budget, basis, 1e-10)
        if shares is not None:
            return shares
    sub = _box_plane_vertices(width, budget)  # pragma: no cover - numerically unexpected
    return sub[_extreme_rows(sub @ points)]  # pragma: no cover


def _spread_directions(dim: int, count: int) -> np.ndarray:
    """``count`` roughly evenly spread unit vectors in R^dim (Fibonacci sphere / circle)."""
    if count <= 0:
        return np.zeros((0, dim))
    i = np.arange(count) + 0.5
    if dim == 2:
        angle = 2.0 * np.pi * i / count
        return np.column_stack([np.cos(angle), np.sin(angle)])
    if dim == 3:
        z = 1.0 - 2.0 * i / count
        radius = np.sqrt(1.0 - z * z)
        angle = np.pi * (3.0 - np.sqrt(5.0)) * i
        return np.column_stack([radius * np.cos(angle), radius * np.sin(angle), z])
    directions = np.random.default_rng(0).normal(size=(count, dim))
    return directions / np.linalg.norm(directions, axis=1, keepdims=True)


def bounded_hull_vertices(
    P,
    lower,
    upper,
    *,
    tol: float = DEFAULT_TOLERANCE,
    method: str = "facets",
    seeds: int = 64,
) -> np.ndarray:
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
        method: ``"facets"`` (default): facets enumerated combinatorially from the points'
            triangles, no Qhull (hulls of dimension 2 and 3); ``"expansion"``: Qhull rounds of
            support queries until no facet moves (any dimension; used for dimension > 3).
        seeds: for ``"expansion"``, evenly spread directions queried first (fewer rounds; any
            count >= 0 gives the same hull).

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
    if method not in ("facets", "expansion"):
        raise InvalidArgumentError(f"method: must be 'facets' or 'expansion', got {method!r}")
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

    if method == "facets" and rank in (2, 3):
        vertices = _facet_vertices(points, lo, width, budget, basis, 1e-10)
        if vertices is not None:
            return _dedupe(vertices, extent)
    # Step 3: facet expansion, seeded with support points of evenly spread directions.
    threshold = tol * extent
    spread_dirs = _spread_directions(rank, seeds)
    found = _dedupe(np.vstack([found, support(spread_dirs @ basis.T)]), extent)
    for _ in range(_MAX_ROUNDS):
        try:
            hull = ConvexHull((found - anchor) @ basis)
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
