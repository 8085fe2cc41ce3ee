"""The point budget of g(V) (38): Algorithm-1 point counts without enumerating the points.

Algorithm 1 has about ``N 2^(N-1)`` candidates for N = n + 2 coefficients (1.9x more points per
waypoint; 43k at n = 11, 3.6 M at n = 17). :class:`~dcm_gym.planning.costmodel.CostModel` (and
:func:`~dcm_gym.planning.costmodel.cost`) count the Algorithm-1 points of a scene from the
coefficient bounds alone (:func:`algorithm1_point_count`, a meet-in-the-middle count of the
enumeration, no vertex is formed) and raise :class:`PointBudgetError` before enumerating when
the scene has more than ``max_points`` (default :data:`DEFAULT_MAX_POINTS`, 2e6) points.
"""

from __future__ import annotations

import numpy as np

from dcm_gym.errors import InvalidArgumentError
from dcm_gym.hulls.algorithm1 import _subset_sums

__all__ = [
    "DEFAULT_MAX_POINTS",
    "PointBudgetError",
    "algorithm1_point_count",
    "cached_point_total",
    "check_max_points",
    "check_point_budget",
]

#: Default point budget: the most Algorithm-1 points (summed over the waypoints) a
#: :class:`~dcm_gym.planning.costmodel.CostModel` enumerates (2e6 points: about 0.3 GB of
#: coefficient vertices at n = 16).
DEFAULT_MAX_POINTS = 2_000_000

_COUNT_CACHE: dict[bytes, int] = {}
_COUNT_CACHE_SIZE = 64


class PointBudgetError(InvalidArgumentError):
    """A scene has more Algorithm-1 points than the cost model's point budget.

    Raised by :class:`~dcm_gym.planning.costmodel.CostModel` (and
    :func:`~dcm_gym.planning.costmodel.cost`) before any vertex is enumerated; the message
    names the count, the budget, the ``max_points`` keyword and ``points="vertices"``.
    """


def algorithm1_point_count(lower, upper) -> np.ndarray:
    """Number of Algorithm-1 points (coefficient vertices) per bound row, without forming them.

    Counts what ``bounded_simplex_vertices(lower[i], upper[i])`` keeps, with the same rule:
    for the m coordinates with ``lower < upper`` and each free index j, the lo/hi patterns of
    the other m - 1 coordinates whose leftover mass puts ``a_j`` strictly inside its bounds
    (within its bounds, for the first free index). Each count of subset sums in an interval is
    a meet-in-the-middle count (two halves of 2^((m-1)/2) sums, one sorted), so a row costs
    about ``m 2^(m/2) log`` operations instead of ``m 2^(m-1)`` (n = 21: milliseconds).

    Args:
        lower: lower coefficient bounds, (N,) or (n, N), each >= 0.
        upper: upper coefficient bounds, same shape, ``lower <= upper``.

    Returns:
        int64 counts, shape ``lower.shape[:-1]`` (a 0-d array for one row). Equal to the
        enumeration's counts except for candidates within 1e-12 of a bound (sums formed in
        another order), which the bounds of :func:`~dcm_gym.hulls.com_coefficient_bounds` do
        not produce.

    Raises:
        InvalidArgumentError: bounds of different shapes, negative, ``lower > upper``, or a
            row whose box misses the plane ``sum(a) = 1``.
    """
    from dcm_gym.hulls.algorithm1 import SUM_TOLERANCE, validate_coefficient_bounds

    lower = np.asarray(lower, dtype=np.float64)
    upper = np.asarray(upper, dtype=np.float64)
    if lower.shape != upper.shape or lower.ndim not in (1, 2):
        raise InvalidArgumentError(
            f"lower, upper: expected equal shapes (N,) or (n, N), got {lower.shape}, {upper.shape}"
        )
    rows = lower.reshape(-1, lower.shape[-1])
    counts = np.empty(rows.shape[0], dtype=np.int64)
    tol = SUM_TOLERANCE
    for r, (lo, hi) in enumerate(zip(rows, upper.reshape(rows.shape), strict=True)):
        lo, hi = validate_coefficient_bounds(lo, hi)
        width = hi - lo
        free = np.flatnonzero(width > 0.0)
        if free.size < 2:
            counts[r] = 1
            continue
        slack = 1.0 - float(lo.sum())
        total = 0
        for position, j in enumerate(free):
            others = width[np.delete(free, position)]
            half = others.size // 2
            left = _subset_sums(others[:half])
            right = np.sort(_subset_sums(others[half:]))
            # the enumeration keeps a pattern when extra = slack - sum lies in the interval
            if position == 0:
                low_sum, high_sum = slack - width[j] - tol, slack + tol  # closed
                a = np.searchsorted(right, low_sum - left, side="left")
                b = np.searchsorted(right, high_sum - left, side="right")
            else:
                low_sum, high_sum = slack - width[j] + tol, slack - tol  # open
                a = np.searchsorted(right, low_sum - left, side="right")
                b = np.searchsorted(right, high_sum - left, side="left")
            total += int(np.sum(np.maximum(b - a, 0)))
        counts[r] = total
    return counts.reshape(lower.shape[:-1])


def cached_point_total(lower: np.ndarray, upper: np.ndarray) -> int:
    """``algorithm1_point_count(lower, upper).sum()``, memoized by the bounds.

    Scenes with the same n, b, interpolation and duration bounds share them (a generated
    training pool), so the count runs once per shape.
    """
    key = lower.tobytes() + b"|" + upper.tobytes()
    total = _COUNT_CACHE.get(key)
    if total is None:
        total = int(algorithm1_point_count(lower, upper).sum())
        if len(_COUNT_CACHE) >= _COUNT_CACHE_SIZE:
            _COUNT_CACHE.pop(next(iter(_COUNT_CACHE)))
        _COUNT_CACHE[key] = total
    return total


def check_max_points(max_points) -> float:
    """The point budget as a float (``inf`` for ``None``).

    Raises:
        InvalidArgumentError: not an integer (or float) >= 1 or None.
    """
    if max_points is None:
        return np.inf
    if isinstance(max_points, bool) or not isinstance(max_points, int | np.integer | float):
        raise InvalidArgumentError(
            f"max_points: expected an integer >= 1 or None, got {max_points!r}"
        )
    if not max_points >= 1:
        raise InvalidArgumentError(f"max_points: must be >= 1 (or None), got {max_points}")
    return float(max_points)


def check_point_budget(scenario, lower: np.ndarray, upper: np.ndarray, budget: float) -> None:
    """Raise :class:`PointBudgetError` when the scene has more than ``budget`` points.

    Args:
        scenario: the scenario (its ``name`` and ``n_waypoints`` go into the message).
        lower: its lower coefficient bounds (n, n + 2).
        upper: its upper coefficient bounds (n, n + 2).
        budget: the point budget, from :func:`check_max_points`.
    """
    total = cached_point_total(lower, upper)
    if total > budget:
        n = int(scenario.n_waypoints)
        raise PointBudgetError(
            f"max_points: scenario {getattr(scenario, 'name', '?')!r} (n = {n} "
            f"waypoints) has {total:,} Algorithm-1 hull points, above the point budget "
            f"max_points = {int(budget):,}; pass CostModel(..., max_points={total}) (or "
            "None) to enumerate them anyway (about "
            f"{total * (n + 2) * 8 / 2**30:.1f} GiB of vertices), or use "
            'CostModel(scenario, points="vertices") for the exact extreme points of '
            "each hull (the same g = 0 decisions wherever no lower reach limit cuts "
            "into a hull, see the dcm_gym.planning.costmodel.points docstring)"
        )
