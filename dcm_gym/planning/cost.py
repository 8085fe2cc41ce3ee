"""The VRP cost g(V) of eq. (38): the share of infeasible points in the CoM waypoint hulls.

For VRP waypoints V (n, 3), with the paper's boundary choice ``x_s = v_1`` and ``xi_f = v_n``,
the CoM waypoint x_i lies, for any phase durations in ``[t_min, t_max]^(n-1)``, in the bounded
hull ``H_{x_i} = Conv(Q_i)`` with ``Q_i = O_i @ [V; xi_f; x_s]`` (Algorithm 1), where the
coefficient-space vertices ``O_i = bounded_simplex_vertices(lower[i], upper[i])`` depend only on
the coefficient bounds of ``com_coefficient_bounds`` (n, b, interpolation, duration bounds).
They are computed once per :class:`CostModel`, so each evaluation is a matrix product.

Each point q of Q_i is checked with FEASIBLE(q, sigma_i, w) for the CoM wrench
``w = [m (q - v_i) / b^2 - m g; 0]`` (37), and

    g(V) = sum_i (1 - #F_i / #Q_i)                                                  (38)

Counting convention: ``#Q_i`` counts the coefficient-space vertices of Algorithm 1 (duplicates
removed there), i.e. a point is counted once per vertex of O_i even when two vertices map to
the same 3-D point (as they do for the repeated waypoints of ``V_ini``). This keeps #Q_i fixed
and g(V) a plain average over a fixed point set.

Point sets (``points=``): ``"algorithm1"`` (the paper's Q_i), ``"vertices"`` (only the 3-D
extreme points of each hull, from ``bounded_hull_vertices``, recomputed per evaluation) and
``"samples"`` (uniform samples of each hull through a Delaunay split, recomputed per
evaluation with a fixed seed, the alternative the paper mentions and rejects for speed).

Backends (``backend=``):

- ``"batch"`` (default): all waypoints' points come from one product, their wrenches (37)
  are formed once about the world origin, and each stance's points are tested at once against
  its cached wrench polytope ``{A w <= b, E w = e}`` of ``WrenchFeasibility.polytope``, whose
  rows absorb the move to the polytope's reference point (same rows, normalization and
  tolerance as ``feasible_batch``), after a squared-distance reach test; one g(V) is a
  handful of matrix products (the env needs thousands per second). Stances without a
  polytope (too many bounded-force contacts) fall back to piqp per point;
- ``"polytope"``: the same decision through ``WrenchFeasibility.feasible_batch(...,
  backend="polytope")``, one call per stance (the reference of the fused path);
- ``"piqp"``: one piqp QP (34) per point, the paper's way and the reference of both.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.planning._checks import validate_scenario

__all__ = ["CostModel", "CostBreakdown", "cost", "cost_model", "POINT_SETS", "COST_BACKENDS"]

POINT_SETS = ("algorithm1", "vertices", "samples")
COST_BACKENDS = ("batch", "polytope", "piqp")
_FEASIBILITY_BACKEND = {"batch": "polytope", "polytope": "polytope", "piqp": "qp"}

_CHUNK_ENTRIES = 1 << 16  # (points x facets) entries per product in the fused test

_VERTEX_CACHE: dict[bytes, list[np.ndarray]] = {}
_VERTEX_CACHE_SIZE = 64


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
    from dcm_gym.hulls import bounded_simplex_vertices

    key = lower.tobytes() + b"|" + upper.tobytes()
    vertices = _VERTEX_CACHE.get(key)
    if vertices is None:
        vertices = [bounded_simplex_vertices(lower[i], upper[i]) for i in range(lower.shape[0])]
        for o in vertices:
            o.setflags(write=False)
        if len(_VERTEX_CACHE) >= _VERTEX_CACHE_SIZE:
            _VERTEX_CACHE.pop(next(iter(_VERTEX_CACHE)))
        _VERTEX_CACHE[key] = vertices
    return vertices


class CostModel:
    """g(V) of eq. (38) for one scenario, with the Algorithm-1 vertices precomputed.

    Args:
        scenario: the scenario (stances, waypoint map, robot, interpolation, duration bounds).
        points: ``"algorithm1"`` (default, the paper's Q_i), ``"vertices"`` or ``"samples"``.
        backend: ``"batch"`` (default, fused polytope test), ``"polytope"``
            (``feasible_batch`` per stance) or ``"piqp"`` (one QP per point).
        feasibility: a ``WrenchFeasibility`` for the scenario's robot; default a cached one.
        n_samples: points per waypoint for ``points="samples"``.
        seed: seed of the samples (the same samples pattern on every evaluation).

    Raises:
        InvalidArgumentError: unknown ``points`` or ``backend``.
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
    ) -> None:
        from dcm_gym.hulls import com_coefficient_bounds
        from dcm_gym.planning.rest import scenario_feasibility

        if points not in POINT_SETS:
            raise InvalidArgumentError(f"points: must be one of {POINT_SETS}, got {points!r}")
        if backend not in COST_BACKENDS:
            raise InvalidArgumentError(f"backend: must be one of {COST_BACKENDS}, got {backend!r}")
        if isinstance(n_samples, bool) or int(n_samples) < 1:
            raise InvalidArgumentError(f"n_samples: must be >= 1, got {n_samples}")
        validate_scenario(scenario)
        self.scenario = scenario
        self.points = points
        self.backend = backend
        self.n_samples = int(n_samples)
        self.seed = int(seed)
        self.feasibility = scenario_feasibility(scenario) if feasibility is None else feasibility
        self.robot = self.feasibility.robot
        self.n = int(scenario.n_waypoints)
        self.waypoint_stances = np.asarray(scenario.waypoint_stances, dtype=np.int64)
        lower, upper = com_coefficient_bounds(
            self.n, self.robot.b, scenario.interpolation, scenario.t_min, scenario.t_max
        )
        self.lower = np.asarray(lower, dtype=np.float64)
        self.upper = np.asarray(upper, dtype=np.float64)
        self.vertices = _coefficient_vertices(self.lower, self.upper)
        self._n_points = np.array([o.shape[0] for o in self.vertices], dtype=np.int64)
        # per stance: stacked coefficient vertices O_s, the matrix D_s = O_s - E_s with
        # (Q - v_i) = D_s @ P, and the local waypoint index of every row.
        self._stance_groups = []
        for s in range(len(scenario.stances)):
            waypoints = np.flatnonzero(self.waypoint_stances == s)
            if waypoints.size == 0:
                continue
            blocks = [self.vertices[i] for i in waypoints]
            stacked = np.vstack(blocks)
            owner = np.repeat(waypoints, [b.shape[0] for b in blocks])
            relative = stacked.copy()
            relative[np.arange(stacked.shape[0]), owner] -= 1.0
            self._stance_groups.append((s, waypoints, stacked, relative, owner))
        self._fused = (
            [self._fused_data(group[0]) for group in self._stance_groups]
            if backend == "batch"
            else None
        )
        # all stances stacked: one product for the points and one for (q - v) per g(V)
        self._all_points = np.vstack([g[2] for g in self._stance_groups])
        self._all_relative = np.vstack([g[3] for g in self._stance_groups])
        self._all_owner = np.concatenate([g[4] for g in self._stance_groups])
        bounds = np.cumsum([0] + [g[2].shape[0] for g in self._stance_groups])
        self._slices = [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
        self._fused_by_stance = (
            {}
            if self._fused is None
            else {g[0]: d for g, d in zip(self._stance_groups, self._fused, strict=True)}
        )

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
        return {
            # augmented rows: [w0, -1] @ [(A T)^T; b] = A w_ref - b in one product
            "Ab": np.ascontiguousarray(np.vstack([(A @ T).T, b[None, :]])),
            "b": b,
            "E": np.ascontiguousarray((E @ T).T),
            "e": e,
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
            feasible = self._feasible_counts_algorithm1(P)
            n_points = self._n_points
        else:
            points = self.hull_points(P[: self.n])
            n_points = np.array([q.shape[0] for q in points], dtype=np.int64)
            feasible = np.zeros(self.n)
            V = P[: self.n]
            for s, waypoints, *_ in self._stance_groups:
                stance = self.scenario.stances[s]
                q = np.vstack([points[i] for i in waypoints])
                owner = np.repeat(waypoints, [points[i].shape[0] for i in waypoints])
                if self._fused is not None and self._fused_by_stance[s] is not None:
                    ok = self._fused_check(q, q - V[owner], self._fused_by_stance[s])
                else:
                    fallback = "qp" if self._fused is not None else None
                    ok = self._check(q, q - V[owner], stance, fallback)
                feasible += np.bincount(owner, weights=ok, minlength=self.n)
        fractions = feasible / n_points
        fractions = np.clip(fractions, 0.0, 1.0)
        return CostBreakdown(
            cost=float(np.sum(1.0 - fractions)),
            feasible_fractions=fractions,
            n_points=n_points.copy(),
        )

    def cost(self, V) -> float:
        """g(V) of eq. (38), in [0, n]."""
        return self.evaluate(V).cost

    __call__ = cost

    def _feasible_counts_algorithm1(self, P: np.ndarray) -> np.ndarray:
        feasible = np.zeros(self.n)
        if self._fused is not None:
            q = self._all_points @ P
            q_minus_v = self._all_relative @ P
            w = self._origin_wrenches(q, q_minus_v)
            q_sq = np.einsum("kd,kd->k", q, q)
            ok = np.empty(q.shape[0])
            for group, data, rows in zip(
                self._stance_groups, self._fused, self._slices, strict=True
            ):
                if data is None:
                    ok[rows] = self._check(
                        q[rows], q_minus_v[rows], self.scenario.stances[group[0]], "qp"
                    )
                else:
                    ok[rows] = self._fused_rows(q[rows], q_sq[rows], w[rows], data)
            return np.bincount(self._all_owner, weights=ok, minlength=self.n)
        for s, _waypoints, stacked, relative, owner in self._stance_groups:
            q = stacked @ P
            ok = self._check(q, relative @ P, self.scenario.stances[s])
            feasible += np.bincount(owner, weights=ok, minlength=self.n)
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


def cost_model(scenario) -> CostModel:
    """The cached default :class:`CostModel` (Algorithm 1 points, batch backend) of a scenario."""
    validate_scenario(scenario)
    model = _MODELS.get(scenario)
    if model is None:
        model = CostModel(scenario)
        _MODELS[scenario] = model
    return model


def cost(V, scenario) -> float:
    """g(V) of eq. (38) for a scenario, in [0, n] (default :class:`CostModel`, cached).

    Args:
        V: VRP waypoints (n, 3), world frame, m.
        scenario: the scenario.

    Returns:
        The cost.

    Raises:
        ShapeError, NonFiniteError: bad V.
    """
    return cost_model(scenario).cost(V)
