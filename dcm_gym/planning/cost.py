"""The VRP cost g(V) of eq. (38): the share of infeasible points in the CoM waypoint hulls.

For VRP waypoints V (n, 3), with the paper's boundary choice ``x_s = v_1`` and ``xi_f = v_n``,
the CoM waypoint x_i lies, for any phase durations in ``[t_min, t_max]^(n-1)``, in the bounded
hull ``H_{x_i} = Conv(Q_i)`` with ``Q_i = O_i @ [V; xi_f; x_s]`` (Algorithm 1), where the
coefficient-space vertices ``O_i = bounded_simplex_vertices(lower[i], upper[i])`` depend only on
the coefficient bounds of ``com_coefficient_bounds`` (n, b, interpolation, duration bounds).
They are computed once per :class:`CostModel`, so the points of an evaluation are one matrix
product per waypoint.

Each point q of Q_i is checked with FEASIBLE(q, sigma_i, w) for the CoM wrench
``w = [m (q - v_i) / b^2 - m g; 0]`` (37), and

    g(V) = sum_i (1 - #F_i / #Q_i)                                                  (38)

Counting convention: ``#Q_i`` counts the coefficient-space vertices of Algorithm 1 (duplicates
removed there), i.e. a point is counted once per vertex of O_i even when two vertices map to
the same 3-D point (as they do for the repeated waypoints of ``V_ini``). This keeps #Q_i fixed
and g(V) a plain average over a fixed point set.

Point sets (``points=``):

- ``"algorithm1"`` (default): the paper's Q_i;
- ``"vertices"``: only the exact 3-D extreme points ``K_i`` of each hull, from
  ``bounded_hull_vertices`` (recomputed per evaluation, below 450 up to n = 25), and
  ``g_vert(V) = sum_i (1 - #F(K_i) / #K_i)``. Its value differs from (38) (another point set,
  another share), but its zero test means this. For a fixed stance and v_i the wrench (37),
  moved about q, is affine in q (``q x f = (m/b^2) v_i x q + m g q x e_z``, no quadratic term;
  see :mod:`dcm_gym.planning.certificate`), so the wrench polytope rows and the upper reach
  limits (balls) cut out a convex set of CoMs. Every extreme point feasible therefore makes
  every rows-and-upper-reach test pass on all of ``Conv(Q_i)``, in particular on every
  Algorithm-1 point; and ``K_i`` is a subset of ``Q_i``, so g = 0 on Q_i gives g_vert = 0.
  The one constraint that is not convex is the *lower* reach limit (the CoM must stay out of
  a ball around each contact): the two zero tests can only disagree when such a ball reaches
  into a hull between its extreme points (or, at the rounding level, for an extreme point
  exactly on a constraint boundary, computed once by each path). ``tests/test_cost_budget.py``
  checks both directions waypoint by waypoint on 13 generated and shipped scenes at 5
  perturbation scales (no disagreement occurred). It needs no Algorithm-1 enumeration, so it
  is the point set for scenes beyond the point budget;
- ``"samples"``: uniform samples of each hull through a Delaunay split, recomputed per
  evaluation with a fixed seed, the alternative the paper mentions and rejects for speed.

Point budget: Algorithm 1 has about ``N 2^(N-1)`` candidates for N = n + 2 coefficients
(1.9x more points per waypoint; 43k at n = 11, 3.6 M at n = 17). ``CostModel`` (and
:func:`cost`) count the Algorithm-1 points of a scene from the coefficient bounds alone
(:func:`algorithm1_point_count`, a meet-in-the-middle count of the enumeration, no vertex is
formed) and raise :class:`PointBudgetError` before enumerating when the scene has more than
``max_points`` (default :data:`DEFAULT_MAX_POINTS`, 2e6) points.

Backends (``backend=``):

- ``"batch"`` (default): for ``points="algorithm1"``, exact pruning first. Each polytope row
  is an affine function of the hull coefficients (see above), so its largest and smallest
  values over Q_i are linear programs over the bounded simplex, solved exactly by a greedy
  fill (the certificate's supports); the hull's bounding box (six more supports) bounds the
  CoM-to-contact distances. A row whose largest value is below the tolerance (by
  ``SAFETY``, far above the rounding of the per-point values) holds at every point of Q_i; a
  row whose smallest value is above it fails at every point; likewise for the reach limits.
  A waypoint whose rows and limits are all settled counts #Q_i or 0 feasible points without
  forming a point. For the others only the rows and limits left open are tested per point:
  the points ``P^T @ O_i^T`` in component-major layout (contiguous, cache-sized products that
  avoid the OpenBLAS stalls of ``O_i @ P``), the reach test first, then the open rows on the
  points that passed it. The decision of every point is the one of the fused test
  (``WrenchFeasibility.feasible_batch(..., backend="polytope")``: the same rows, tolerance
  and reach limits; a row value is formed as ``G q + h``, the affine form, instead of from
  the wrench, which can differ only in the last bits for a point exactly on a boundary), so
  g(V) is unchanged (tests/test_cost_speed_exact.py compares it with the unpruned
  ``"polytope"`` path and piqp). Other point sets test all points with the
  cached wrench polytope (rows moved to the polytope's reference point). Stances without a
  polytope (too many bounded-force contacts) fall back to piqp per point;
- ``"polytope"``: the same decision through ``WrenchFeasibility.feasible_batch(...,
  backend="polytope")``, one call per stance (the reference of the fused path);
- ``"piqp"``: one piqp QP (34) per point, the paper's way and the reference of both.

:meth:`CostModel.evaluate_many` evaluates k waypoint sets at once (the supports of all k in
one pass); its values equal k :meth:`CostModel.evaluate` calls (same per-point arithmetic).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.hulls.algorithm1 import _subset_sums
from dcm_gym.planning._checks import validate_scenario

__all__ = [
    "CostModel",
    "CostBreakdown",
    "cost",
    "cost_model",
    "algorithm1_point_count",
    "PointBudgetError",
    "DEFAULT_MAX_POINTS",
    "POINT_SETS",
    "COST_BACKENDS",
]

POINT_SETS = ("algorithm1", "vertices", "samples")
COST_BACKENDS = ("batch", "polytope", "piqp")
_FEASIBILITY_BACKEND = {"batch": "polytope", "polytope": "polytope", "piqp": "qp"}

#: Default point budget: the most Algorithm-1 points (summed over the waypoints) a
#: :class:`CostModel` enumerates (2e6 points: about 0.3 GB of coefficient vertices at n = 16).
DEFAULT_MAX_POINTS = 2_000_000

#: Margin by which a support (largest or smallest row value over a hull, squared reach
#: distance over its bounding box) must clear the tolerance to settle a row for the whole hull;
#: far above the rounding of the per-point values (rows are in units of the weight, O(1)).
SAFETY = 1e-9

_CHUNK_ENTRIES = 1 << 16  # (points x facets) entries per product in the fused test
_CHUNK_POINTS = 1 << 14  # points per block of the pruned per-point test

_VERTEX_CACHE: dict[bytes, list[np.ndarray]] = {}
_VERTEX_CACHE_SIZE = 64


class PointBudgetError(InvalidArgumentError):
    """A scene has more Algorithm-1 points than the cost model's point budget.

    Raised by :class:`CostModel` (and :func:`cost`) before any vertex is enumerated; the
    message names the count, the budget, the ``max_points`` keyword and ``points="vertices"``.
    """


@dataclass(frozen=True)
class CostBreakdown:
    """One evaluation of g(V).

    Attributes:
        cost: g(V) of eq. (38), in [0, n].
        feasible_fractions: ``#F_i / #Q_i`` per waypoint, (n,), each in [0, 1].
        n_points: ``#Q_i`` per waypoint, int (n,).
    """

    cost: float
    feasible_fractions: np.ndarray
    n_points: np.ndarray


def _coefficient_vertices(lower: np.ndarray, upper: np.ndarray) -> list[np.ndarray]:
    """``O_i^T`` (N, M_i), C-contiguous and read-only, per bound row (cached per bound set).

    Kept transposed, one copy: the batch path forms points as ``P^T @ O_i^T``; ``O_i`` is the
    view ``O_i^T.T``.
    """
    from dcm_gym.hulls import bounded_simplex_vertices

    key = lower.tobytes() + b"|" + upper.tobytes()
    vertices = _VERTEX_CACHE.get(key)
    if vertices is None:
        vertices = []
        for i in range(lower.shape[0]):
            o = np.ascontiguousarray(bounded_simplex_vertices(lower[i], upper[i]).T)
            o.setflags(write=False)
            vertices.append(o)
        if len(_VERTEX_CACHE) >= _VERTEX_CACHE_SIZE:
            _VERTEX_CACHE.pop(next(iter(_VERTEX_CACHE)))
        _VERTEX_CACHE[key] = vertices
    return vertices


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


_COUNT_CACHE: dict[bytes, int] = {}


def _cached_point_total(lower: np.ndarray, upper: np.ndarray) -> int:
    """``algorithm1_point_count(lower, upper).sum()``, memoized by the bounds.

    Scenes with the same n, b, interpolation and duration bounds share them (a generated
    training pool), so the count runs once per shape.
    """
    key = lower.tobytes() + b"|" + upper.tobytes()
    total = _COUNT_CACHE.get(key)
    if total is None:
        total = int(algorithm1_point_count(lower, upper).sum())
        if len(_COUNT_CACHE) >= _VERTEX_CACHE_SIZE:
            _COUNT_CACHE.pop(next(iter(_COUNT_CACHE)))
        _COUNT_CACHE[key] = total
    return total


def _greedy_support(c: np.ndarray, lower: np.ndarray, capacity: np.ndarray, slack: np.ndarray):
    """``max c @ lambda`` over ``{lower <= lambda <= lower + capacity, sum(lambda) = 1}``.

    Rows of ``c`` (m, N) with their bounds (m, N) and leftover mass (m, 1): the greedy fill of
    :func:`dcm_gym.planning.certificate.bounded_simplex_support`, which calls it (exact LP value).
    """
    order = np.argsort(-c, axis=-1)
    ranked = np.take_along_axis(c, order, axis=-1)
    caps = np.take_along_axis(capacity, order, axis=-1)
    before = np.cumsum(caps, axis=-1) - caps
    fill = np.clip(slack - before, 0.0, caps)
    return np.einsum("mk,mk->m", c, lower) + np.einsum("mk,mk->m", ranked, fill)


def _check_max_points(max_points) -> float:
    if max_points is None:
        return np.inf
    if isinstance(max_points, bool) or not isinstance(max_points, int | np.integer | float):
        raise InvalidArgumentError(
            f"max_points: expected an integer >= 1 or None, got {max_points!r}"
        )
    if not max_points >= 1:
        raise InvalidArgumentError(f"max_points: must be >= 1 (or None), got {max_points}")
    return float(max_points)


class CostModel:
    """g(V) of eq. (38) for one scenario, with the Algorithm-1 vertices precomputed.

    Args:
        scenario: the scenario (stances, waypoint map, robot, interpolation, duration bounds).
        points: ``"algorithm1"`` (default, the paper's Q_i), ``"vertices"`` or ``"samples"``.
        backend: ``"batch"`` (default, pruned fused polytope test), ``"polytope"``
            (``feasible_batch`` per stance) or ``"piqp"`` (one QP per point).
        feasibility: a ``WrenchFeasibility`` for the scenario's robot; default a cached one.
        n_samples: points per waypoint for ``points="samples"``.
        seed: seed of the samples (the same samples pattern on every evaluation).
        max_points: point budget: the most Algorithm-1 points (all waypoints together) that
            ``points="algorithm1"`` or ``"samples"`` may enumerate; default
            :data:`DEFAULT_MAX_POINTS`, ``None`` for no limit. ``points="vertices"`` has none.

    Raises:
        InvalidArgumentError: unknown ``points`` or ``backend``, bad ``n_samples`` or
            ``max_points``.
        PointBudgetError: the scene has more Algorithm-1 points than ``max_points`` (raised
            from the coefficient bounds alone, before any vertex is enumerated).
    """

    def __init__(
        self,
        scenario,
        points: str = "algorithm1",
        backend: str = "batch",
        *,
        feasibility=None,
        n_samples: int = 64,
        seed: int = 0,
        max_points: int | None = DEFAULT_MAX_POINTS,
    ) -> None:
        from dcm_gym.hulls import com_coefficient_bounds
        from dcm_gym.planning.rest import scenario_feasibility

        if points not in POINT_SETS:
            raise InvalidArgumentError(f"points: must be one of {POINT_SETS}, got {points!r}")
        if backend not in COST_BACKENDS:
            raise InvalidArgumentError(f"backend: must be one of {COST_BACKENDS}, got {backend!r}")
        if isinstance(n_samples, bool) or int(n_samples) < 1:
            raise InvalidArgumentError(f"n_samples: must be >= 1, got {n_samples}")
        budget = _check_max_points(max_points)
        validate_scenario(scenario)
        self.scenario = scenario
        self.points = points
        self.backend = backend
        self.n_samples = int(n_samples)
        self.seed = int(seed)
        self.max_points = max_points
        self.n = int(scenario.n_waypoints)
        lower, upper = com_coefficient_bounds(
            self.n, scenario.robot.b, scenario.interpolation, scenario.t_min, scenario.t_max
        )
        self.lower = np.asarray(lower, dtype=np.float64)
        self.upper = np.asarray(upper, dtype=np.float64)
        self.waypoint_stances = np.asarray(scenario.waypoint_stances, dtype=np.int64)
        if points != "vertices":
            total = _cached_point_total(self.lower, self.upper)
            if total > budget:
                raise PointBudgetError(
                    f"max_points: scenario {getattr(scenario, 'name', '?')!r} (n = {self.n} "
                    f"waypoints) has {total:,} Algorithm-1 hull points, above the point budget "
                    f"max_points = {int(budget):,}; pass CostModel(..., max_points={total}) (or "
                    "None) to enumerate them anyway (about "
                    f"{total * (self.n + 2) * 8 / 2**30:.1f} GiB of vertices), or use "
                    'CostModel(scenario, points="vertices") for the exact extreme points of '
                    "each hull (the same g = 0 decisions wherever no lower reach limit cuts "
                    "into a hull, see the dcm_gym.planning.cost docstring)"
                )
        self.feasibility = scenario_feasibility(scenario) if feasibility is None else feasibility
        self.robot = self.feasibility.robot
        self._vertices_T = (
            _coefficient_vertices(self.lower, self.upper) if points != "vertices" else None
        )
        # O_i (M_i, n + 2) of Algorithm 1 per waypoint, views of the cached O_i^T
        self.vertices = None if self._vertices_T is None else [o.T for o in self._vertices_T]
        if self.vertices is not None:
            self._n_points = np.array([o.shape[0] for o in self.vertices], dtype=np.int64)
        # per stance with waypoints: (stance index, its waypoints)
        self._stance_groups = []
        for s in range(len(scenario.stances)):
            waypoints = np.flatnonzero(self.waypoint_stances == s)
            if waypoints.size:
                self._stance_groups.append((s, waypoints))
        self._fused = (
            [self._fused_data(group[0]) for group in self._stance_groups]
            if backend == "batch"
            else None
        )
        self._fused_by_stance = (
            {}
            if self._fused is None
            else {g[0]: d for g, d in zip(self._stance_groups, self._fused, strict=True)}
        )
        self._pruned = None
        if backend == "batch" and points == "algorithm1":
            self._capacity = np.maximum(self.upper - self.lower, 0.0)
            self._slack = np.maximum(1.0 - self.lower.sum(axis=1), 0.0)

    def __getstate__(self) -> dict:
        """Pickle support (vector envs): the vertex views and derived tables are rebuilt."""
        state = self.__dict__.copy()
        for name in ("vertices", "_pruned", "_all_points", "_all_relative", "_all_owner"):
            state.pop(name, None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._pruned = None
        vertices_T = self.__dict__.get("_vertices_T")
        self.vertices = None if vertices_T is None else [o.T for o in vertices_T]

    # ------------------------------------------------------------------ stacked layouts
    @cached_property
    def _all_owner(self) -> np.ndarray:
        """Waypoint of every stacked point (stance-grouped order), (sum M_i,)."""
        return np.concatenate([np.repeat(w, self._n_points[w]) for _, w in self._stance_groups])

    @cached_property
    def _slices(self) -> list[slice]:
        """Rows of each stance group in the stacked point order."""
        sizes = [int(self._n_points[w].sum()) for _, w in self._stance_groups]
        bounds = np.cumsum([0] + sizes)
        return [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]

    @cached_property
    def _all_points(self) -> np.ndarray:
        """All coefficient vertices stacked in stance-grouped order, (sum M_i, n + 2)."""
        return np.vstack([self.vertices[i] for _, w in self._stance_groups for i in w])

    @cached_property
    def _all_relative(self) -> np.ndarray:
        """``O - E`` with ``(q - v_i) = (O - E) @ P`` for the stacked points, (sum M_i, n + 2)."""
        relative = self._all_points.copy()
        relative[np.arange(relative.shape[0]), self._all_owner] -= 1.0
        return relative

    def _fused_data(self, s: int) -> dict | None:
        """Per-stance constants of the fused batch test (polytope rows, reach limits).

        ``None`` when the stance's polytope cannot be built (too many bounded-force contacts);
        that stance then falls back to one piqp QP per point.
        """
        from dcm_gym.errors import SolverError

        stance = self.scenario.stances[s]
        try:
            polytope = self.feasibility.polytope(stance)
        except SolverError:
            return None
        if polytope is None:
            return None
        if not np.isclose(float(polytope.weight), self.robot.weight, rtol=1e-12, atol=0.0):
            return None
        # the rows test the normalized wrench about p_ref, w_ref = T w0, where w0 = [f; q x f]/mg
        # is the wrench about the world origin: tau_ref = q x f - p_ref x f, torques over L.
        ref = np.asarray(polytope.reference, dtype=np.float64)
        scale = float(polytope.torque_scale)
        T = np.eye(6)
        T[3:, :3] = -np.array([[0, -ref[2], ref[1]], [ref[2], 0, -ref[0]], [-ref[1], ref[0], 0]])
        T[3:, :] /= scale
        A, b = np.asarray(polytope.A, dtype=np.float64), np.asarray(polytope.b, dtype=np.float64)
        E, e = np.asarray(polytope.E, dtype=np.float64), np.asarray(polytope.e, dtype=np.float64)
        reach = stance_reach(stance, self.robot.reach)
        Ab = np.ascontiguousarray(np.vstack([(A @ T).T, b[None, :]]))
        Et = np.ascontiguousarray((E @ T).T)
        # every row as a function of [f; q x f] (normalized): value = w6 @ rows - offsets;
        # equality rows E w = e count as the two inequalities +-(E w - e) <= tolerance
        rows = np.hstack([Ab[:6], Et, -Et]).T if e.size else Ab[:6].T
        offsets = np.concatenate([b, e, -e]) if e.size else b.copy()
        return {
            # augmented rows: [w0, -1] @ [(A T)^T; b] = A w_ref - b in one product
            "Ab": Ab,
            "b": b,
            "E": Et,
            "e": e,
            "force_rows": np.ascontiguousarray(rows[:, :3]),
            "torque_rows": np.ascontiguousarray(rows[:, 3:]),
            "offsets": offsets,
            "positions": np.ascontiguousarray(reach["positions_T"].T),
            "positions_T": reach["positions_T"],
            "positions_sq": reach["positions_sq"],
            "low_sq": reach["low"] ** 2,
            "high_sq": reach["high"] ** 2,
        }

    # ------------------------------------------------------------------ helpers
    def validate(self, V) -> np.ndarray:
        """Check V: shape (n, 3), finite; returns it as float64.

        Raises:
            ShapeError: wrong shape. NonFiniteError: NaN or inf.
        """
        return as_float_array("V", V, (self.n, 3))

    def stacked_points(self, V) -> np.ndarray:
        """``P = [V; xi_f; x_s]`` with ``xi_f = v_n`` and ``x_s = v_1``, (n + 2, 3)."""
        V = self.validate(V)
        return np.vstack([V, V[-1:], V[:1]])

    def hull_points(self, V) -> list[np.ndarray]:
        """The points checked for each waypoint, a list of n arrays (M_i, 3).

        For ``points="algorithm1"`` these are ``Q_i = O_i @ P`` of Algorithm 1.
        """
        P = self.stacked_points(V)
        if self.points == "algorithm1":
            return [o @ P for o in self.vertices]
        if self.points == "vertices":
            from dcm_gym.hulls import bounded_hull_vertices

            return [bounded_hull_vertices(P, self.lower[i], self.upper[i]) for i in range(self.n)]
        rng = np.random.default_rng(self.seed)
        return [_uniform_hull_samples(o @ P, self.n_samples, rng) for o in self.vertices]

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, V) -> CostBreakdown:
        """g(V) of eq. (38) with the per-waypoint feasible fractions.

        Args:
            V: VRP waypoints (n, 3), world frame, m.

        Returns:
            The cost breakdown.

        Raises:
            ShapeError, NonFiniteError: bad V.
        """
        P = self.stacked_points(V)
        if self.points == "algorithm1":
            if self._fused is not None:
                feasible = self._feasible_counts_pruned(P[None])[0]
            else:
                feasible = self._feasible_counts_algorithm1(P)
            return self._breakdown(feasible, self._n_points)
        points = self.hull_points(P[: self.n])
        n_points = np.array([q.shape[0] for q in points], dtype=np.int64)
        feasible = np.zeros(self.n)
        V = P[: self.n]
        for s, waypoints in self._stance_groups:
            stance = self.scenario.stances[s]
            q = np.vstack([points[i] for i in waypoints])
            owner = np.repeat(waypoints, [points[i].shape[0] for i in waypoints])
            if self._fused is not None and self._fused_by_stance[s] is not None:
                ok = self._fused_check(q, q - V[owner], self._fused_by_stance[s])
            else:
                fallback = "qp" if self._fused is not None else None
                ok = self._check(q, q - V[owner], stance, fallback)
            feasible += np.bincount(owner, weights=ok, minlength=self.n)
        return self._breakdown(feasible, n_points)

    def evaluate_many(self, Vs) -> list[CostBreakdown]:
        """:meth:`evaluate` for k waypoint sets at once.

        For the default model (Algorithm-1 points, batch backend) the pruning supports of all
        k sets are computed in one pass; the per-point tests are those of :meth:`evaluate`, so
        every breakdown equals the one ``evaluate(Vs[j])`` returns. Other models loop.

        Args:
            Vs: VRP waypoints (k, n, 3), world frame, m (k >= 0).

        Returns:
            k breakdowns, in order.

        Raises:
            ShapeError, NonFiniteError: bad Vs.
        """
        Vs = as_float_array("Vs", Vs, (None, self.n, 3))
        if not (self.points == "algorithm1" and self._fused is not None):
            return [self.evaluate(V) for V in Vs]
        Ps = np.concatenate([Vs, Vs[:, -1:], Vs[:, :1]], axis=1)
        feasible = self._feasible_counts_pruned(Ps)
        return [self._breakdown(f, self._n_points) for f in feasible]

    def cost(self, V) -> float:
        """g(V) of eq. (38), in [0, n]."""
        return self.evaluate(V).cost

    __call__ = cost

    def cost_many(self, Vs) -> np.ndarray:
        """g(V) of eq. (38) for k waypoint sets (k, n, 3), (k,); see :meth:`evaluate_many`."""
        return np.array([b.cost for b in self.evaluate_many(Vs)], dtype=np.float64)

    def _breakdown(self, feasible: np.ndarray, n_points: np.ndarray) -> CostBreakdown:
        fractions = np.clip(feasible / n_points, 0.0, 1.0)
        return CostBreakdown(
            cost=float(np.sum(1.0 - fractions)),
            feasible_fractions=fractions,
            n_points=n_points.copy(),
        )

    # ------------------------------------------------------------------ pruned batch path
    def _row_table(self) -> dict:
        """Rows of every waypoint with a polytope, stacked in waypoint order (built on demand).

        Rebuilt when the set of stances with a polytope changes (``_fused`` entries set to
        None fall back to piqp per point).
        """
        key = tuple(d is None for d in self._fused)
        if self._pruned is not None and self._pruned["key"] == key:
            return self._pruned
        parts = {"F": [], "T": [], "off": [], "row_wp": [], "pos": [], "low": [], "high": []}
        parts["pair_wp"], parts["pair_contact"] = [], []
        waypoints_with_rows, row_starts, waypoints_fused, pair_starts = [], [], [], []
        data_of = {}
        rows_so_far = pairs_so_far = 0
        for (_s, waypoints), data in zip(self._stance_groups, self._fused, strict=True):
            if data is None:
                continue
            R = data["force_rows"].shape[0]
            contacts = data["positions"].shape[0]
            for i in waypoints:
                data_of[int(i)] = data
                waypoints_fused.append(int(i))
                pair_starts.append(pairs_so_far)
                parts["pair_wp"].append(np.full(contacts, i))
                parts["pair_contact"].append(np.arange(contacts))
                parts["pos"].append(data["positions"])
                parts["low"].append(data["low_sq"])
                parts["high"].append(data["high_sq"])
                pairs_so_far += contacts
                if R == 0:
                    continue
                waypoints_with_rows.append(int(i))
                row_starts.append(rows_so_far)
                parts["F"].append(data["force_rows"])
                parts["T"].append(data["torque_rows"])
                parts["off"].append(data["offsets"])
                parts["row_wp"].append(np.full(R, i))
                rows_so_far += R
        cat = {k: (np.concatenate(v) if v else None) for k, v in parts.items()}
        T = cat["T"] if cat["T"] is not None else np.zeros((0, 3))
        row_wp = cat["row_wp"] if cat["row_wp"] is not None else np.zeros(0, dtype=np.int64)
        table = {
            "key": key,
            "F": cat["F"] if cat["F"] is not None else np.zeros((0, 3)),
            "T": T,
            "tz": np.stack([-T[:, 1], T[:, 0], np.zeros(T.shape[0])], axis=1),
            "off": cat["off"] if cat["off"] is not None else np.zeros(0),
            "row_wp": row_wp,
            "row_lower": self.lower[row_wp],
            "row_capacity": self._capacity[row_wp],
            "row_slack": self._slack[row_wp],
            "row_starts": np.array(row_starts, dtype=np.int64),
            "waypoints_with_rows": np.array(waypoints_with_rows, dtype=np.int64),
            "waypoints": np.array(waypoints_fused, dtype=np.int64),
            "pair_starts": np.array(pair_starts, dtype=np.int64),
            "pair_wp": cat["pair_wp"],
            "pair_contact": cat["pair_contact"],
            "pos": cat["pos"],
            "low_sq": cat["low"],
            "high_sq": cat["high"],
            "data_of": data_of,
        }
        self._pruned = table
        return table

    def _prune(self, Ps: np.ndarray) -> dict:
        """Settle what the supports settle, for k stacked point sets Ps (k, n + 2, 3).

        Returns ``status`` (k, n) int8: 1 every point of Q_i passes, 0 every point fails, -1
        per-point test needed (also for waypoints of stances without a polytope, which the
        caller sends to piqp), with the row values ``G`` (k, rows, 3), ``h`` (k, rows), the
        open rows ``row_open`` (k, rows) and the open reach sides ``low_open``, ``high_open``
        (k, pairs) of the stacked row and (waypoint, contact) tables.
        """
        table = self._row_table()
        k, N = Ps.shape[0], Ps.shape[1]
        n = self.n
        limit = self.feasibility.absolute_tolerance / self.robot.weight
        robot = self.robot
        a = robot.mass / robot.b**2 / robot.weight  # f = a (q - v) + c e_z, normalized
        c = robot.mass * robot.gravity / robot.weight
        status = np.full((k, n), -1, dtype=np.int8)
        fused = table["waypoints"]
        if fused.size == 0:
            return {"status": status, "table": table}
        # bounding boxes of all hulls: supports of +-x, +-y, +-z over each Lambda_i
        coords = np.swapaxes(Ps, 1, 2)  # (k, 3, N)
        c_box = np.concatenate([coords, -coords], axis=1)  # (k, 6, N)
        c_box = np.broadcast_to(c_box[:, None], (k, n, 6, N)).reshape(-1, N)
        shape = (k, n, 6, N)
        box = _greedy_support(
            c_box,
            np.broadcast_to(self.lower[None, :, None], shape).reshape(c_box.shape),
            np.broadcast_to(self._capacity[None, :, None], shape).reshape(c_box.shape),
            np.broadcast_to(self._slack[None, :, None, None], (k, n, 6, 1)).reshape(-1, 1),
        ).reshape(k, n, 6)
        # reach limits of every (waypoint, contact) pair against the hull's bounding box
        pair_wp, pos = table["pair_wp"], table["pos"]
        hi_b, lo_b = box[:, pair_wp, :3], -box[:, pair_wp, 3:]  # (k, pairs, 3)
        far_sq = np.sum(np.maximum((hi_b - pos) ** 2, (lo_b - pos) ** 2), axis=-1)
        near_sq = np.sum(np.maximum(np.maximum(lo_b - pos, pos - hi_b), 0.0) ** 2, axis=-1)
        high_open = far_sq > table["high_sq"] - SAFETY
        low_open = near_sq < table["low_sq"] + SAFETY
        reach_fails = (near_sq > table["high_sq"] + SAFETY) | (far_sq < table["low_sq"] - SAFETY)
        starts = table["pair_starts"]
        wp_fail = np.logical_or.reduceat(reach_fails, starts, axis=1)  # (k, fused)
        wp_open = np.logical_or.reduceat(high_open | low_open, starts, axis=1)
        # rows: value at CoM q for fixed v = F.(a (q - v) + c e_z) + T.(a v x q + c q x e_z) - off
        #   = q . (a F + a T x v + c (-T_y, T_x, 0)) + c F_z - a F.v - off
        F, T = table["F"], table["T"]
        G = h = row_open = None
        with_rows = table["waypoints_with_rows"]
        if with_rows.size:
            v = Ps[:, table["row_wp"]]  # (k, rows, 3)
            cross = np.stack(
                [
                    T[:, 1] * v[..., 2] - T[:, 2] * v[..., 1],
                    T[:, 2] * v[..., 0] - T[:, 0] * v[..., 2],
                    T[:, 0] * v[..., 1] - T[:, 1] * v[..., 0],
                ],
                axis=-1,
            )
            G = a * F + a * cross + c * table["tz"]  # (k, rows, 3)
            h = c * F[:, 2] - a * (F[:, 0] * v[..., 0] + F[:, 1] * v[..., 1] + F[:, 2] * v[..., 2])
            h -= table["off"]
            # over Lambda_i the row is lambda @ (P @ G^T) + h. Relaxation first (lambda >=
            # lower, sum = 1, capacities dropped): largest <= c.lower + slack max(c), smallest
            # >= c.lower + slack min(c); the exact greedy support only where it stays open
            C = np.einsum("krd,knd->krn", G, Ps)
            base = np.einsum("krn,rn->kr", C, table["row_lower"]) + h
            slack = table["row_slack"]
            row_open = base + slack * C.max(axis=2) > limit - SAFETY
            row_fails = base + slack * C.min(axis=2) > limit + SAFETY
            jj, rr = np.nonzero(row_open)
            if jj.size:
                exact = _greedy_support(
                    C[jj, rr],
                    table["row_lower"][rr],
                    table["row_capacity"][rr],
                    slack[rr][:, None],
                )
                row_open[jj, rr] = exact + h[jj, rr] > limit - SAFETY
            column = np.searchsorted(fused, with_rows)
            rows_fail = np.logical_or.reduceat(row_fails, table["row_starts"], axis=1)
            rows_open = np.logical_or.reduceat(row_open, table["row_starts"], axis=1)
            wp_fail[:, column] |= rows_fail
            wp_open[:, column] |= rows_open
        status[:, fused] = np.where(wp_fail, 0, np.where(wp_open, -1, 1))
        return {
            "status": status,
            "table": table,
            "G": G,
            "h": h,
            "row_open": row_open,
            "low_open": low_open,
            "high_open": high_open,
        }

    def _feasible_counts_pruned(self, Ps: np.ndarray) -> np.ndarray:
        """#F_i for k stacked point sets Ps (k, n + 2, 3): pruning, then open rows per point.

        Returns:
            Feasible counts (k, n), floats.
        """
        k, n = Ps.shape[0], self.n
        feasible = np.zeros((k, n))
        if k == 0:
            return feasible
        limit = self.feasibility.absolute_tolerance / self.robot.weight
        pruned = self._prune(Ps)
        status, table = pruned["status"], pruned["table"]
        feasible[status == 1] = np.broadcast_to(self._n_points, (k, n))[status == 1]
        for group, ((s, _waypoints), data) in enumerate(
            zip(self._stance_groups, self._fused, strict=True)
        ):
            if data is None:  # no polytope: piqp per point, as the polytope path does
                rows = self._slices[group]
                stance = self.scenario.stances[s]
                for j in range(k):
                    q = self._all_points[rows] @ Ps[j]
                    ok = self._check(q, self._all_relative[rows] @ Ps[j], stance, "qp")
                    feasible[j] += np.bincount(self._all_owner[rows], weights=ok, minlength=n)
        fused = table["waypoints"]
        with_rows = table["waypoints_with_rows"]
        row_starts = table["row_starts"]
        row_ends = np.append(row_starts[1:], table["row_wp"].size)
        pair_starts = table["pair_starts"]
        pair_ends = np.append(pair_starts[1:], table["pair_wp"].size)
        for j, i in zip(*np.nonzero(status == -1), strict=True):
            col = int(np.searchsorted(fused, i))
            if col >= fused.size or fused[col] != i:
                continue  # a stance without a polytope: counted above
            data = table["data_of"][int(i)]
            pairs = slice(pair_starts[col], pair_ends[col])
            low, high = pruned["low_open"][j, pairs], pruned["high_open"][j, pairs]
            sides = [
                (int(contact), bool(low[contact]), bool(high[contact]))
                for contact in np.flatnonzero(low | high)
            ]
            r = int(np.searchsorted(with_rows, i))
            if r < with_rows.size and with_rows[r] == i:
                block = slice(row_starts[r], row_ends[r])
                rows = np.flatnonzero(pruned["row_open"][j, block]) + row_starts[r]
                G, h = pruned["G"][j, rows], pruned["h"][j, rows]
            else:
                G, h = np.zeros((0, 3)), np.zeros(0)
            feasible[j, i] = self._count_points(Ps[j], i, data, G, h, sides, limit)
        return feasible

    def _count_points(self, P, i, data, G, h, sides, limit) -> int:
        """#F_i by the per-point test of the open rows and reach limits (in point blocks)."""
        OT = self._vertices_T[i]
        M = OT.shape[1]
        PT = np.ascontiguousarray(P.T)
        pos, low_sq, high_sq = data["positions"], data["low_sq"], data["high_sq"]
        threshold = (limit - h)[:, None]
        step = max(1024, min(_CHUNK_POINTS, _CHUNK_ENTRIES // max(G.shape[0], 1)))
        count = 0
        for start in range(0, M, step):
            q = PT @ OT[:, start : start + step]  # (3, m)
            ok = None
            for contact, check_low, check_high in sides:
                d = q - pos[contact][:, None]
                dist_sq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
                good = dist_sq >= low_sq[contact] if check_low else None
                if check_high:
                    high = dist_sq <= high_sq[contact]
                    good = high if good is None else good & high
                ok = good if ok is None else ok & good
            if G.shape[0]:
                if ok is not None:
                    idx = np.flatnonzero(ok)
                    if idx.size < 0.9 * ok.size:
                        q = q[:, idx]
                    else:
                        idx = None
                bad = np.any(G @ q > threshold, axis=0)
                if ok is None:
                    count += q.shape[1] - int(np.count_nonzero(bad))
                elif idx is None:
                    count += int(np.count_nonzero(ok & ~bad))
                else:
                    count += idx.size - int(np.count_nonzero(bad))
            else:
                count += int(np.count_nonzero(ok))
        return count

    # ------------------------------------------------------------------ unpruned paths
    def _feasible_counts_algorithm1(self, P: np.ndarray) -> np.ndarray:
        """#F_i of the ``"polytope"`` and ``"piqp"`` backends (every point of every Q_i)."""
        feasible = np.zeros(self.n)
        for (s, _waypoints), rows in zip(self._stance_groups, self._slices, strict=True):
            ok = self._check(
                self._all_points[rows] @ P, self._all_relative[rows] @ P, self.scenario.stances[s]
            )
            feasible += np.bincount(self._all_owner[rows], weights=ok, minlength=self.n)
        return feasible

    def _origin_wrenches(self, q: np.ndarray, q_minus_v: np.ndarray) -> np.ndarray:
        """``[f; q x f; -1]`` / m g for the CoM wrenches of (37) about the world origin, (k, 7)."""
        robot = self.robot
        weight = robot.weight
        f = q_minus_v * (robot.mass / robot.b**2 / weight)
        f[:, 2] += robot.mass * robot.gravity / weight
        w = np.empty((q.shape[0], 7))
        w[:, :3] = f
        w[:, 3] = q[:, 1] * f[:, 2] - q[:, 2] * f[:, 1]
        w[:, 4] = q[:, 2] * f[:, 0] - q[:, 0] * f[:, 2]
        w[:, 5] = q[:, 0] * f[:, 1] - q[:, 1] * f[:, 0]
        w[:, 6] = -1.0
        return w

    def _fused_rows(self, q: np.ndarray, q_sq: np.ndarray, w: np.ndarray, data: dict):
        """FEASIBLE of (37) for one stance's CoMs q (k, 3): reach test, then polytope rows.

        Same decision as ``WrenchFeasibility.feasible_batch(..., backend="polytope")``: every
        CoM-to-contact distance within the reach of its kind, and the wrench moved to the
        polytope's reference within ``tolerance * m g`` of every row (the move is folded into
        the rows, see :meth:`_fused_data`).
        """
        dist_sq = q_sq[:, None] - 2.0 * (q @ data["positions_T"]) + data["positions_sq"]
        ok = np.all((dist_sq >= data["low_sq"]) & (dist_sq <= data["high_sq"]), axis=1)
        rows = np.flatnonzero(ok) if ok.sum() < 0.9 * ok.size else None
        if rows is not None:  # only the kinematically feasible points need the wrench test
            w = w[rows]
        limit = self.feasibility.absolute_tolerance / self.robot.weight
        dynamic = np.ones(w.shape[0], dtype=bool)
        if data["b"].size:
            Ab = data["Ab"]
            step = max(64, _CHUNK_ENTRIES // Ab.shape[1])  # keep each product cache-sized
            for start in range(0, w.shape[0], step):
                block = w[start : start + step]
                dynamic[start : start + step] = np.max(block @ Ab, axis=1) <= limit
        if data["e"].size:
            dynamic &= np.max(np.abs(w[:, :6] @ data["E"] - data["e"]), axis=1) <= limit
        if rows is None:
            ok &= dynamic
        else:
            ok[rows] = dynamic
        return ok.astype(np.float64)

    def _fused_check(self, q: np.ndarray, q_minus_v: np.ndarray, data: dict) -> np.ndarray:
        """:meth:`_fused_rows` for points given with their ``q - v`` (other point sets)."""
        w = self._origin_wrenches(q, q_minus_v)
        return self._fused_rows(q, np.einsum("kd,kd->k", q, q), w, data)

    def _check(
        self, q: np.ndarray, q_minus_v: np.ndarray, stance, backend: str | None = None
    ) -> np.ndarray:
        """FEASIBLE for CoMs q with wrenches ``[m (q - v)/b^2 - m g; 0]`` (37)."""
        robot = self.robot
        wrenches = np.zeros((q.shape[0], 6))
        wrenches[:, :3] = (robot.mass / robot.b**2) * q_minus_v
        wrenches[:, 2] += robot.mass * robot.gravity
        return self.feasibility.feasible_batch(
            q,
            stance,
            wrenches,
            backend=_FEASIBILITY_BACKEND[self.backend] if backend is None else backend,
        ).astype(np.float64)


def stance_reach(stance, reach) -> dict[str, np.ndarray]:
    """A stance's contact positions and reach limits, as the CoM distance tests use them.

    Args:
        stance: the stance (its ``contacts``, each with ``position`` and ``kind``).
        reach: the robot's ``{kind: (low, high)}`` CoM-to-contact distance limits, m.

    Returns:
        ``positions_T`` (3, c), ``positions_sq`` (c,) squared norms, ``low`` and ``high`` (c,).
    """
    contacts = list(stance.contacts)
    positions = np.array([c.position for c in contacts], dtype=np.float64).reshape(-1, 3)
    return {
        "positions_T": np.ascontiguousarray(positions.T),
        "positions_sq": np.sum(positions**2, axis=1),
        "low": np.array([reach[c.kind][0] for c in contacts], dtype=np.float64),
        "high": np.array([reach[c.kind][1] for c in contacts], dtype=np.float64),
    }


def _uniform_hull_samples(points: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` points drawn uniformly from Conv(points) (Delaunay split, volume-weighted).

    Flat, line or point hulls (no 3-D volume) fall back to random convex combinations of the
    points, which lie in the hull but are not uniform.
    """
    from scipy.spatial import Delaunay, QhullError

    unique = np.unique(np.round(points, 12), axis=0)
    weights_of = None
    if unique.shape[0] >= 4:
        try:
            tri = Delaunay(unique)
            corners = unique[tri.simplices]  # (s, 4, 3)
            volumes = np.abs(np.linalg.det(corners[:, 1:] - corners[:, :1])) / 6.0
            if volumes.sum() > 1e-15:
                weights_of = (tri.simplices, volumes / volumes.sum())
        except QhullError:
            weights_of = None
    if weights_of is None:
        bary = rng.dirichlet(np.ones(unique.shape[0]), size=count)
        return bary @ unique
    simplices, probabilities = weights_of
    chosen = rng.choice(simplices.shape[0], size=count, p=probabilities)
    bary = rng.dirichlet(np.ones(4), size=count)
    return np.einsum("kj,kjd->kd", bary, unique[simplices[chosen]])


_MODELS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def cost_model(scenario, *, max_points: int | None = DEFAULT_MAX_POINTS) -> CostModel:
    """The cached default :class:`CostModel` (Algorithm 1 points, batch backend) of a scenario.

    Args:
        scenario: the scenario.
        max_points: point budget used when the model is built (see :class:`CostModel`).

    Raises:
        PointBudgetError: the scene has more Algorithm-1 points than ``max_points``.
    """
    validate_scenario(scenario)
    model = _MODELS.get(scenario)
    if model is None:
        model = CostModel(scenario, max_points=max_points)
        _MODELS[scenario] = model
    return model


def cost(V, scenario, *, max_points: int | None = DEFAULT_MAX_POINTS) -> float:
    """g(V) of eq. (38) for a scenario, in [0, n] (default :class:`CostModel`, cached).

    Args:
        V: VRP waypoints (n, 3), world frame, m.
        scenario: the scenario.
        max_points: point budget used when the cached model is built (see :class:`CostModel`).

    Returns:
        The cost.

    Raises:
        ShapeError, NonFiniteError: bad V.
        PointBudgetError: the scene has more Algorithm-1 points than ``max_points`` (raised
            before anything is enumerated; ``CostModel(scenario, points="vertices")`` has no
            budget).
    """
    return cost_model(scenario, max_points=max_points).cost(V)
