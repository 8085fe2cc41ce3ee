"""Algorithm 1 of the paper: convex hull with bounded coefficients, eq. (32).

The bounded hull of N points ``p_i`` (rows of ``P``) is

    P_A = { Σ a_i p_i  |  Σ a_i = 1,  a_i ∈ [lo_i, hi_i] },   0 <= lo_i <= hi_i,

the image under ``a -> a @ P`` of the polytope ``O_A = O_R ∩ A`` (box cut by the plane
``Σ a_i = 1``). A vertex of ``O_A`` has at least N - 1 coordinates at a bound, so Algorithm 1
enumerates, for every "free" index j and every lo/hi assignment of the other N - 1 coordinates,
the candidate ``a_j = 1 - Σ_{i≠j} a_i`` and keeps it when ``lo_j <= a_j <= hi_j``. There are
``N 2^(N-1)`` candidates; here their sums are formed by subset-sum doubling (no candidate matrix
is ever materialized, only the kept vertices), and only coordinates with ``lo_i < hi_i`` are
enumerated (a degenerate coordinate has a single value, so enumerating it twice only produces
duplicates). A vertex with one coordinate strictly between its bounds comes from that free
index only; one with every coordinate at a bound is kept from the first free index only. So
every vertex of ``O_A`` appears exactly once, without a sort.
"""

from __future__ import annotations

import numpy as np

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError, ShapeError

__all__ = [
    "EmptyBoundedHullError",
    "bounded_simplex_vertices",
    "coefficient_vertices",
    "bounded_hull_points",
    "validate_coefficient_bounds",
    "MAX_ENUMERATED",
    "MAX_VERTEX_ENTRIES",
]

#: Tolerance on the convexity condition Σ a_i = 1 (coefficients are O(1) numbers).
SUM_TOLERANCE = 1e-12
#: Largest number of enumerated (non-degenerate) coordinates; 2^(N-1) subset sums are formed.
MAX_ENUMERATED = 30
#: Largest output of Algorithm 1, in float64 entries (M * N; 2^27 entries = 1 GiB).
MAX_VERTEX_ENTRIES = 1 << 27


class EmptyBoundedHullError(InvalidArgumentError):
    """The box of coefficient bounds does not meet the plane Σ a_i = 1 (no convex coefficients).

    Raised when ``Σ lower > 1`` or ``Σ upper < 1`` (beyond a 1e-12 tolerance).
    """


def validate_coefficient_bounds(lower, upper) -> tuple[np.ndarray, np.ndarray]:
    """Check coefficient bounds for eq. (32) and return them as float64 arrays.

    Args:
        lower: lower bounds ``lo_i`` of the convex coefficients, shape (N,), each >= 0.
        upper: upper bounds ``hi_i``, shape (N,), each >= ``lo_i``.

    Returns:
        ``(lower, upper)`` as float64 arrays.

    Raises:
        ShapeError: not 1-D, empty or of different lengths.
        NonFiniteError: NaN or inf present.
        OutOfRangeError: a negative lower bound or ``lower > upper``.
        EmptyBoundedHullError: ``Σ lower > 1`` or ``Σ upper < 1``: no coefficient vector exists.
    """
    lo = as_float_array("lower", lower, (None,))
    hi = as_float_array("upper", upper, (None,))
    if lo.size == 0:
        raise ShapeError("lower: needs at least one coefficient bound")
    if hi.shape != lo.shape:
        raise ShapeError(f"upper: expected shape {lo.shape} like lower, got {hi.shape}")
    if np.any(lo < 0.0):
        i = int(np.flatnonzero(lo < 0.0)[0])
        raise OutOfRangeError(f"lower: convex coefficient bounds must be >= 0, lower[{i}]={lo[i]}")
    if np.any(lo > hi):
        i = int(np.flatnonzero(lo > hi)[0])
        raise OutOfRangeError(
            f"lower: must not exceed upper, lower[{i}]={lo[i]} > upper[{i}]={hi[i]}"
        )
    total_lo, total_hi = float(lo.sum()), float(hi.sum())
    if total_lo > 1.0 + SUM_TOLERANCE:
        raise EmptyBoundedHullError(
            f"lower: sum(lower) = {total_lo:.17g} > 1, the box of bounds misses the plane "
            "sum(a) = 1 (empty bounded hull)"
        )
    if total_hi < 1.0 - SUM_TOLERANCE:
        raise EmptyBoundedHullError(
            f"upper: sum(upper) = {total_hi:.17g} < 1, the box of bounds misses the plane "
            "sum(a) = 1 (empty bounded hull)"
        )
    return lo, hi


def _subset_sums(widths: np.ndarray) -> np.ndarray:
    """All 2^m sums ``Σ_i bit_i(s) widths[i]`` indexed by the bit pattern s (bit i = widths[i])."""
    sums = np.zeros(1 << widths.size)
    size = 1
    for w in widths:
        np.add(sums[:size], w, out=sums[size : 2 * size])
        size *= 2
    return sums


def _enumerate_vertices(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Vertices of ``{lo <= a <= hi, Σ a = 1}`` by Algorithm 1's enumeration (validated input)."""
    n = lo.size
    width = hi - lo
    free = np.flatnonzero(width > 0.0)
    m = free.size
    if m > MAX_ENUMERATED:
        raise InvalidArgumentError(
            f"lower: {m} non-degenerate coefficient bounds; Algorithm 1 would enumerate "
            f"{m} * 2^{m - 1} candidates (limit {MAX_ENUMERATED} coordinates). Use "
            "bounded_hull_vertices for the extreme points instead"
        )
    slack = 1.0 - float(lo.sum())  # budget to distribute over the free coordinates
    if m == 0:
        return lo[None, :].copy()
    if m == 1:
        row = lo.copy()
        row[free[0]] = np.clip(lo[free[0]] + slack, lo[free[0]], hi[free[0]])
        return row[None, :]
    found = []  # (free index, others, kept bit patterns, a_j - lo_j)
    for position, j in enumerate(free):
        others = np.delete(free, position)
        sums = _subset_sums(width[others])  # amount placed on the other free coordinates
        extra = slack - sums  # a_j - lo_j for every lo/hi assignment of the others
        if position == 0:
            # The first free index also keeps candidates with a_j at a bound: vertices whose
            # coordinates are all at bounds, which every free index generates once.
            keep = (extra >= -SUM_TOLERANCE) & (extra <= width[j] + SUM_TOLERANCE)
        else:  # only vertices whose one off-bound coordinate is a_j: no duplicates
            keep = (extra > SUM_TOLERANCE) & (extra < width[j] - SUM_TOLERANCE)
        keep = np.flatnonzero(keep)
        if keep.size:
            found.append((j, others, keep, extra[keep]))
        del sums, extra
    total = sum(len(item[2]) for item in found)
    if total == 0:  # pragma: no cover - excluded by the sum checks of the validation
        raise EmptyBoundedHullError("lower: no vertex found; the bounded hull is empty")
    if total * n > MAX_VERTEX_ENTRIES:
        raise InvalidArgumentError(
            f"lower: the bounded hull has {total:,} coefficient vertices of {n} entries "
            f"({total * n * 8 / 2**30:.1f} GiB, limit {MAX_VERTEX_ENTRIES * 8 / 2**30:.0f} GiB). "
            "Use bounded_hull_vertices for the extreme points instead"
        )
    out = np.empty((total, n))
    out[:] = lo
    row = 0
    for j, others, keep, extra in found:
        block = out[row : row + keep.size]
        for bit, i in enumerate(others):
            block[:, i] += ((keep >> bit) & 1) * width[i]
        # Snap to the box within the tolerance (so that a vertex at a corner is exact).
        block[:, j] = lo[j] + np.clip(extra, 0.0, width[j])
        row += keep.size
    return out


def bounded_simplex_vertices(lower, upper) -> np.ndarray:
    """Vertices ``O`` of the coefficient polytope ``O_A`` of Algorithm 1 (lines 2-4).

    ``O_A = [lo_1, hi_1] x ... x [lo_N, hi_N] ∩ {Σ a_i = 1}``; the bounded hull (32) of points
    ``P`` is ``Conv(O @ P)``. Computed once per bound set, ``O`` turns any point set into the
    hull's generating points with one matrix product (the paper's reason for using Algorithm 1
    in the cost g(V), eq. (38)).

    Args:
        lower: lower coefficient bounds, shape (N,), each >= 0.
        upper: upper coefficient bounds, shape (N,), ``lower <= upper``.

    Returns:
        Array (M, N), one vertex per row, each exactly once (order: grouped by the coordinate
        left off its bounds, then by the lo/hi pattern of the others).
        Each row lies in the box and sums to 1 within 1e-12. Degenerate bounds (``lo = hi``) are
        handled; a box that meets the plane in a single point gives M = 1.

    Raises:
        EmptyBoundedHullError: the box misses the plane (``Σ lower > 1`` or ``Σ upper < 1``).
        InvalidArgumentError: bad shapes, NaN, negative bounds, ``lower > upper``, more than
            :data:`MAX_ENUMERATED` non-degenerate coordinates, or an output larger than
            :data:`MAX_VERTEX_ENTRIES` entries (use ``bounded_hull_vertices`` then).
    """
    lo, hi = validate_coefficient_bounds(lower, upper)
    return _enumerate_vertices(lo, hi)


#: Alias of :func:`bounded_simplex_vertices` (coefficient-space vertices of Algorithm 1).
coefficient_vertices = bounded_simplex_vertices


def bounded_hull_points(P, lower, upper) -> np.ndarray:
    """Points ``Q = O @ P`` of Algorithm 1 whose convex hull is the bounded hull (32).

    Args:
        P: the N points ``p_i`` as rows, shape (N, d) (d = 3 for CoM waypoints).
        lower: lower coefficient bounds, shape (N,).
        upper: upper coefficient bounds, shape (N,).

    Returns:
        Array (M, d): the projections of the vertices of ``O_A``. Every vertex of ``P_A`` is
        among them; some rows may be interior or repeated when ``P`` has coincident points.

    Raises:
        ShapeError: ``P`` is not (N, d) with N = len(lower).
        EmptyBoundedHullError, InvalidArgumentError: as :func:`bounded_simplex_vertices`.
    """
    lo, hi = validate_coefficient_bounds(lower, upper)
    points = as_float_array("P", P, (lo.size, None))
    return _enumerate_vertices(lo, hi) @ points
