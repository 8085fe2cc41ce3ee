"""The cost model of g(V) (38): one scenario's Algorithm-1 vertices, stance groups and backends.

:class:`CostModel` builds, once per scenario, what every evaluation of

    g(V) = sum_i (1 - #F_i / #Q_i)                                                  (38)

shares: the coefficient bounds and Algorithm-1 coefficient vertices ``O_i``
(:mod:`~dcm_gym.planning.costmodel.points`, within the point budget of
:mod:`~dcm_gym.planning.costmodel.budget`), the stance-group layout
(:mod:`~dcm_gym.planning.costmodel.layout`) with each stance's fused polytope rows, and the
stacked point tables. An evaluation forms ``P = [V; xi_f; x_s]`` and counts the feasible points
of each Q_i (the CoM wrench of (37) through FEASIBLE) with one backend:

- ``"batch"`` (default): the pruned engine of :mod:`~dcm_gym.planning.costmodel.prune` for
  ``points="algorithm1"``; other point sets test all points with the fused polytope rows
  (:func:`~dcm_gym.planning.costmodel.checks.fused_rows`); stances without a polytope (too
  many bounded-force contacts) fall back to piqp per point;
- ``"polytope"``: ``WrenchFeasibility.feasible_batch(..., backend="polytope")``, one call per
  stance (the reference of the fused path);
- ``"piqp"``: one piqp QP (34) per point, the paper's way and the reference of both.

Counting convention: ``#Q_i`` counts the coefficient-space vertices of Algorithm 1 (duplicates
removed there), i.e. a point is counted once per vertex of O_i even when two vertices map to
the same 3-D point (as they do for the repeated waypoints of ``V_ini``). This keeps #Q_i fixed
and g(V) a plain average over a fixed point set.

:meth:`CostModel.evaluate_many` evaluates k waypoint sets at once (the supports of all k in
one pass); its values equal k :meth:`CostModel.evaluate` calls (same per-point arithmetic).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from dcm_gym._validation import as_float_array
from dcm_gym.contacts.scenario_shape import validate_scenario
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.planning.costmodel import checks
from dcm_gym.planning.costmodel.budget import (
    DEFAULT_MAX_POINTS,
    check_max_points,
    check_point_budget,
)
from dcm_gym.planning.costmodel.layout import StanceGroup, fused_stance, stance_reach
from dcm_gym.planning.costmodel.points import (
    POINT_SETS,
    coefficient_vertices,
    uniform_hull_samples,
)
from dcm_gym.planning.costmodel.prune import PrunedCounts

__all__ = ["COST_BACKENDS", "POINT_SETS", "CostBreakdown", "CostModel"]

COST_BACKENDS = ("batch", "polytope", "piqp")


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


class CostModel(PrunedCounts):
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
            :data:`~dcm_gym.planning.costmodel.budget.DEFAULT_MAX_POINTS`, ``None`` for no
            limit. ``points="vertices"`` has none.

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
        budget = check_max_points(max_points)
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
            check_point_budget(scenario, self.lower, self.upper, budget)
        self.feasibility = scenario_feasibility(scenario) if feasibility is None else feasibility
        self.robot = self.feasibility.robot
        self._vertices_T = (
            coefficient_vertices(self.lower, self.upper) if points != "vertices" else None
        )
        # O_i (M_i, n + 2) of Algorithm 1 per waypoint, views of the cached O_i^T
        self.vertices = None if self._vertices_T is None else [o.T for o in self._vertices_T]
        if self.vertices is not None:
            self._n_points = np.array([o.shape[0] for o in self.vertices], dtype=np.int64)
        # per stance with waypoints: (stance index, its waypoints), and its reach limits
        self._stance_groups = []
        for s in range(len(scenario.stances)):
            waypoints = np.flatnonzero(self.waypoint_stances == s)
            if waypoints.size:
                self._stance_groups.append((s, waypoints))
        self._reach = [
            stance_reach(scenario.stances[s], self.robot.reach) for s, _ in self._stance_groups
        ]
        self._fused = (
            [
                fused_stance(scenario.stances[s], self.feasibility, reach)
                for (s, _), reach in zip(self._stance_groups, self._reach, strict=True)
            ]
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

    # ------------------------------------------------------------------ stance-group layout
    @property
    def stance_groups(self) -> tuple[StanceGroup, ...]:
        """The stances with waypoints, in stance order, each a frozen :class:`StanceGroup`.

        Read-only: built from the model's tables on each access. ``rows`` index the stacked
        Algorithm-1 points of :meth:`group_points` (``None`` for ``points="vertices"``).
        """
        if self.vertices is None:
            rows = [None] * len(self._stance_groups)
        else:
            rows = self._slices
        return tuple(
            StanceGroup(
                stance=s,
                waypoints=waypoints,
                rows=r,
                fused=self._fused_by_stance.get(s),
                reach=reach,
            )
            for (s, waypoints), r, reach in zip(self._stance_groups, rows, self._reach, strict=True)
        )

    def coefficient_vertices_T(self, i: int) -> np.ndarray:
        """``O_i^T`` (n + 2, M_i) of waypoint i, read-only: ``Q_i^T = P^T @ O_i^T``.

        Raises:
            InvalidArgumentError: a model without Algorithm-1 vertices (``points="vertices"``).
        """
        if self._vertices_T is None:
            raise InvalidArgumentError(
                'coefficient_vertices_T: a CostModel(points="vertices") has no Algorithm-1 '
                "coefficient vertices"
            )
        return self._vertices_T[i]

    def group_points(self, group: StanceGroup, P: np.ndarray):
        """A stance group's Algorithm-1 points for the stacked points P (n + 2, 3).

        Returns:
            ``(q, q_minus_v, owner)``: the CoMs ``Q_i`` of the group's waypoints stacked in
            waypoint order (m, 3), their ``q - v_i`` (m, 3) and their waypoints ``i`` (m,).
        """
        rows = group.rows
        return self._all_points[rows] @ P, self._all_relative[rows] @ P, self._all_owner[rows]

    def origin_wrenches(self, q: np.ndarray, q_minus_v: np.ndarray) -> np.ndarray:
        """``[f; q x f; -1]`` / m g for the CoM wrenches of (37) about the world origin, (k, 7).

        The rows of a :class:`~dcm_gym.planning.costmodel.layout.FusedStance` apply to them.
        """
        return checks.origin_wrenches(self.robot, q, q_minus_v)

    _origin_wrenches = origin_wrenches  # the former private name (benchmarks/bench_cost.py)

    def check(
        self, q: np.ndarray, q_minus_v: np.ndarray, stance, backend: str | None = None
    ) -> np.ndarray:
        """FEASIBLE for CoMs q with wrenches ``[m (q - v)/b^2 - m g; 0]`` (37), 1.0 or 0.0.

        Args:
            q: CoMs (k, 3), m.
            q_minus_v: ``q - v_i`` (k, 3), m.
            stance: the stance.
            backend: ``feasible_batch`` backend (``"polytope"`` or ``"qp"``); default the one
                of the model's backend.
        """
        if backend is None:
            backend = checks.FEASIBILITY_BACKEND[self.backend]
        return checks.feasible(self.feasibility, q, q_minus_v, stance, backend)

    @property
    def _limit(self) -> float:
        """The feasibility tolerance in units of the weight (the rows' scale)."""
        return self.feasibility.absolute_tolerance / self.robot.weight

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
        return [uniform_hull_samples(o @ P, self.n_samples, rng) for o in self.vertices]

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
                ok = self.check(q, q - V[owner], stance, fallback)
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

    # ------------------------------------------------------------------ unpruned paths
    def _feasible_counts_algorithm1(self, P: np.ndarray) -> np.ndarray:
        """#F_i of the ``"polytope"`` and ``"piqp"`` backends (every point of every Q_i)."""
        feasible = np.zeros(self.n)
        for group in self.stance_groups:
            q, q_minus_v, owner = self.group_points(group, P)
            ok = self.check(q, q_minus_v, self.scenario.stances[group.stance])
            feasible += np.bincount(owner, weights=ok, minlength=self.n)
        return feasible

    def _fused_rows(self, q: np.ndarray, q_sq: np.ndarray, w: np.ndarray, data) -> np.ndarray:
        """:func:`~dcm_gym.planning.costmodel.checks.fused_rows` at the model's tolerance."""
        return checks.fused_rows(q, q_sq, w, data, self._limit)

    def _fused_check(self, q: np.ndarray, q_minus_v: np.ndarray, data) -> np.ndarray:
        """:meth:`_fused_rows` for points given with their ``q - v`` (other point sets)."""
        w = self.origin_wrenches(q, q_minus_v)
        return self._fused_rows(q, np.einsum("kd,kd->k", q, q), w, data)
