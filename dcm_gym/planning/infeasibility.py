"""A lower bound on g(V) of eq. (38) over a box of waypoints: proofs that a scene cannot reach 0.

Every Algorithm-1 hull point of waypoint i is ``q = o @ P`` with fixed coefficients ``o``
(``P = [V; xi_f = v_n; x_s = v_1]``, folded onto V: ``q = sum_j w_j v_j``), so over the box
``V0 - r <= V <= V0 + r`` each coordinate of q ranges over an interval, and q over an
axis-aligned box, exactly (the coordinates are separable). A point is infeasible at **every**
V of the box when

- **reach**: the distance from a contact to the nearest point of q's box exceeds the upper
  reach limit, or the distance to its farthest corner is below the lower limit; or
- **one wrench row**: the row's minimum over the box is above the tolerance. With
  ``f = k (q - v_i) + c e_z`` and ``tau = q x f`` (eq. (37), in units of the weight) a row is
  ``R(q, v_i) = R0 + Lq . q + Lv . v_i + q^T M v_i``, and writing ``q = w_i v_i + q'``, where
  ``q'`` collects the other waypoints, gives ``q^T M v_i = q'^T M v_i`` (``v x v = 0``): a
  function of two independent boxes, linear in ``q'`` for fixed ``v_i`` and linear in
  ``v_i`` for fixed ``q'``. Its minimum is at a corner of ``v_i``'s box and, there, at the
  corner of ``q'``'s box that the row's gradient picks: exact, 8 corners per row.

Points that are each reachable somewhere in the box may still never be reachable together.
The upper reach limits are convex in V (``|W_m V - p_c| <= high``), so
:func:`joint_reach_proof` asks whether any V of the box keeps a set of points within reach of
every contact at once: a linear program over V on tangent cuts ``u . (W_m V - p_c) <= high``
(each implied by the ball, so the LP relaxes the convex set), minimizing the largest cut
excess ``s`` and adding the cuts of the points its solution still leaves out of reach
(Kelley's cutting planes). ``s > 0`` at the optimum means that no V of the box keeps them all
within reach; the proof is the LP's dual multipliers ``y >= 0``, checked without the solver:
``min over the box of sum_k y_k (a_k . V - b_k) / sum_k y_k > 0`` (a separable minimum, exact)
contradicts every cut holding with ``s = 0``.

Each waypoint then contributes at least ``max(proven_i, joint_i) / points_i`` to g wherever
V lies in the box (``joint_i`` = 1 when its points cannot be within reach together), and a
bound > 0 proves that no V of the box has g = 0 (the scene is infeasible there); when only
all waypoints' points together are out of reach, the bound is the least ``1 / points_i``.
What is left unproven: the lower reach limits (non-convex) and wrench rows of several points
at once.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError

__all__ = [
    "BoxBound",
    "ReachProof",
    "box_lower_bound",
    "certified_margin",
    "joint_reach_proof",
    "coordinate_box",
    "reach_excess",
    "row_minima",
    "row_terms",
    "waypoint_row_minima",
    "waypoint_weights",
]

#: Margin a proof needs beyond a limit (m for reach, weight units for rows): rounding safety.
PROOF_MARGIN = 1e-9

_CORNERS = np.array(list(itertools.product((0.0, 1.0), repeat=3)))


@dataclass(frozen=True)
class BoxBound:
    """Outcome of :func:`box_lower_bound`.

    Attributes:
        lower_bound: g(V) >= this at every V of the box (0: nothing proven).
        region: the box's half extent around V0, m.
        proven: points of each waypoint proven infeasible over the whole box (n,).
        points: Algorithm-1 points of each waypoint (n,).
        by_reach: of ``proven``, those a reach limit excludes (n,).
        witness: the first proven point: ``waypoint``, ``point`` (its index among the
            waypoint's points), ``kind`` (``"reach"`` or ``"row"``) and ``excess`` (by how
            much the box's best value misses the limit); None when no single point is proven.
        joint: waypoints whose points cannot all be within reach together anywhere in the
            box (:func:`joint_reach_proof`), each with its certified margin, m.
        joint_all: the certified margin of all waypoints' points together (when no single
            waypoint gives a proof), else None.
    """

    lower_bound: float
    region: float
    proven: np.ndarray
    points: np.ndarray
    by_reach: np.ndarray
    witness: dict | None = field(default=None)
    joint: dict[int, float] = field(default_factory=dict)
    joint_all: float | None = None

    @property
    def infeasible(self) -> bool:
        """True when no V of the box has g = 0."""
        return self.lower_bound > 0.0


def coordinate_box(W: np.ndarray, low: np.ndarray, high: np.ndarray):
    """Exact range of ``q = W @ V`` per coordinate over ``low <= V <= high``.

    Args:
        W: (k, n) weights of k points on the n waypoints.
        low: (n, 3) the box's lower corner.
        high: (n, 3) its upper corner.

    Returns:
        ``(q_low, q_high)``, each (k, 3).
    """
    positive, negative = np.maximum(W, 0.0), np.minimum(W, 0.0)
    return positive @ low + negative @ high, positive @ high + negative @ low


def reach_excess(q_low, q_high, position, low, high) -> np.ndarray:
    """How far the best point of each box misses a contact's reach limits (k,), m.

    ``> 0``: every point of the box is farther than ``high`` from ``position`` or nearer than
    ``low``. The nearest point of a box is the position clipped into it; the farthest is the
    corner that is, per coordinate, on the far side.

    Args:
        q_low: (k, 3) lower corners of the boxes.
        q_high: (k, 3) their upper corners.
        position: (3,) the contact.
        low: the lower reach limit, m.
        high: the upper reach limit, m.
    """
    nearest = np.linalg.norm(np.clip(position, q_low, q_high) - position, axis=1)
    farthest = np.linalg.norm(
        np.maximum(np.abs(q_low - position), np.abs(q_high - position)), axis=1
    )
    return np.maximum(nearest - high, low - farthest)


def row_minima(rows, weights_i, q_low, q_high, v_low, v_high) -> np.ndarray:
    """Exact minimum of every row over the box, per point (k, r).

    Args:
        rows: ``(R0 (r,), Lq (3, r), Lv (3, r), M (3, 3, r))``: the rows as
            ``R0 + Lq . q + Lv . v + q^T M v``.
        weights_i: (k,) the weight ``w_i`` of ``v_i`` in each point (``q = w_i v_i + q'``).
        q_low: (k, 3) lower corner of the box of ``q'`` (the other waypoints' part).
        q_high: (k, 3) its upper corner.
        v_low: (3,) lower corner of the box of ``v_i``.
        v_high: (3,) its upper corner.
    """
    R0, Lq, Lv, M = rows
    best = None
    for corner in _CORNERS:
        v = v_low + corner * (v_high - v_low)
        gradient = Lq + np.einsum("abr,b->ar", M, v)  # d R / d q' at this v, (3, r)
        constant = R0 + v @ Lv + weights_i[:, None] * (v @ Lq)[None, :]  # (k, r)
        linear = np.minimum(
            q_low[:, :, None] * gradient[None], q_high[:, :, None] * gradient[None]
        ).sum(axis=1)
        value = constant + linear
        best = value if best is None else np.minimum(best, value)
    return best


def waypoint_row_minima(rows, W: np.ndarray, i: int, low, high) -> np.ndarray:
    """Exact minimum over the box of every row at every point of waypoint i, (k, r).

    Args:
        rows: the stance's rows as ``(R0, Lq, Lv, M)`` (see :func:`row_minima`).
        W: (k, n) the points' weights on V (``q = W @ V``).
        i: the waypoint (its VRP ``v_i`` enters the wrench (37)).
        low: (n, 3) the box's lower corner.
        high: (n, 3) its upper corner.
    """
    others = W.copy()
    others[:, i] = 0.0  # q' = q - w_i v_i: the other waypoints only, independent of v_i
    p_low, p_high = coordinate_box(others, low, high)
    return row_minima(rows, W[:, i], p_low, p_high, low[i], high[i])


def waypoint_weights(cost_model, i: int) -> np.ndarray:
    """Waypoint i's Algorithm-1 points as weights on V, (M_i, n): ``q = W @ V``."""
    from dcm_gym.planning.margin_gradient import fold_coefficients

    OT = cost_model.coefficient_vertices_T(i)  # (n + 2, M_i) on P = [V; v_n; v_1]
    return np.array([fold_coefficients(OT[:, m], cost_model.n) for m in range(OT.shape[1])])


def row_terms(model, table: np.ndarray):
    """A row table's ``R0, Lq, Lv, M`` from the model's origin wrench (eq. (37)).

    Exact: each row is linear in the wrench ``[f; q x f; -1]`` with ``f`` affine in ``q - v``,
    so it is quadratic in (q, v) with no ``q q`` or ``v v`` product (``q x q = 0``); the
    terms are read off at the origin and the unit vectors.
    """

    def rows(q, v):
        q, v = np.atleast_2d(q), np.atleast_2d(v)
        return model.origin_wrenches(q, q - v) @ table

    zero, unit = np.zeros(3), np.eye(3)
    R0 = rows(zero, zero)[0]
    Lq = np.stack([rows(unit[a], zero)[0] - R0 for a in range(3)])
    Lv = np.stack([rows(zero, unit[b])[0] - R0 for b in range(3)])
    M = np.stack(
        [
            np.stack([rows(unit[a], unit[b])[0] - R0 - Lq[a] - Lv[b] for b in range(3)])
            for a in range(3)
        ]
    )
    return R0, Lq, Lv, M


def _check_region(region) -> None:
    if not np.isfinite(region) or region <= 0.0:
        raise InvalidArgumentError(f"region: must be finite and > 0 m, got {region}")


def box_lower_bound(cost_model, V0, region: float = 0.3, *, joint_reach: bool = True) -> BoxBound:
    """A lower bound on g(V) over ``V0 +- region`` from points infeasible in the whole box.

    Args:
        cost_model: a :class:`~dcm_gym.planning.costmodel.CostModel` with Algorithm-1 points
            (the default ``points``).
        V0: (n, 3) the box's centre, m (for example the rest VRPs V_ini (36)).
        region: the box's half extent, m (> 0).
        joint_reach: also look for waypoints whose points cannot be within reach together
            (:func:`joint_reach_proof`), for each waypoint with no single point proven, then
            for all waypoints at once.

    Returns:
        The :class:`BoxBound`.

    Raises:
        InvalidArgumentError: a non-positive or non-finite region, or a model without
            Algorithm-1 points.
        ShapeError, NonFiniteError: bad V0.
    """
    _check_region(region)
    if cost_model.vertices is None:
        raise InvalidArgumentError(
            'cost_model: a CostModel(points="vertices") has no Algorithm-1 points to bound'
        )
    n = cost_model.n
    V0 = as_float_array("V0", V0, (n, 3))
    low, high = V0 - region, V0 + region
    limit = cost_model.feasibility.absolute_tolerance / cost_model.robot.weight
    proven = np.zeros(n, dtype=np.int64)
    by_reach = np.zeros(n, dtype=np.int64)
    points = np.zeros(n, dtype=np.int64)
    weights: dict[int, np.ndarray] = {}
    witness = None
    for group in cost_model.stance_groups:
        reach = group.reach
        table = None if group.fused is None else group.fused.row_table()
        terms = None if table is None else row_terms(cost_model, table)
        for i in group.waypoints:
            W = weights[int(i)] = waypoint_weights(cost_model, i)
            points[i] = W.shape[0]
            q_low, q_high = coordinate_box(W, low, high)
            reach_miss = np.full(W.shape[0], -np.inf)
            for c, position in enumerate(reach.positions_T.T):
                miss = reach_excess(q_low, q_high, position, reach.low[c], reach.high[c])
                reach_miss = np.maximum(reach_miss, miss)
            row_miss = np.full(W.shape[0], -np.inf)
            if terms is not None:
                row_miss = waypoint_row_minima(terms, W, i, low, high).max(axis=1) - limit
            reach_ok = reach_miss > PROOF_MARGIN
            hit = reach_ok | (row_miss > PROOF_MARGIN)
            proven[i], by_reach[i] = int(hit.sum()), int(reach_ok.sum())
            if witness is None and hit.any():
                m = int(np.flatnonzero(hit)[0])
                kind = "reach" if reach_ok[m] else "row"
                excess = reach_miss[m] if reach_ok[m] else row_miss[m]
                witness = {"waypoint": int(i), "point": m, "kind": kind, "excess": float(excess)}
    joint: dict[int, float] = {}
    if joint_reach:
        for i in range(n):
            if proven[i] == 0:
                found = joint_reach_proof(cost_model, V0, region, [i], weights=weights)
                if found.proven:
                    joint[i] = found.margin
    counted = np.maximum(proven, [1 if i in joint else 0 for i in range(n)])
    bound = float(np.sum(counted / np.maximum(points, 1)))
    joint_all = None
    if joint_reach and bound == 0.0:
        found = joint_reach_proof(cost_model, V0, region, range(n), weights=weights)
        if found.proven:
            joint_all = found.margin
            bound = float(1.0 / points.max())  # some point of some waypoint is out of reach
    return BoxBound(
        lower_bound=bound,
        region=float(region),
        proven=proven,
        points=points,
        by_reach=by_reach,
        witness=witness,
        joint=joint,
        joint_all=joint_all,
    )


@dataclass(frozen=True)
class ReachProof:
    """Outcome of :func:`joint_reach_proof`.

    Attributes:
        proven: no V of the box keeps every point of the waypoints within the upper reach
            limit of every contact of its stance.
        margin: the certified margin (> 0 when proven): every V of the box leaves some cut
            exceeded by at least this much, m; the LP's optimum when not proven.
        rounds: linear programs solved.
        cuts: the cuts ``(A (k, 3n), b (k,))``, ``A @ V.ravel() <= b`` for every V that keeps
            the points within reach.
        multipliers: the dual multipliers ``y >= 0`` of the cuts that certify the margin.
    """

    proven: bool
    margin: float
    rounds: int
    cuts: tuple[np.ndarray, np.ndarray]
    multipliers: np.ndarray


def certified_margin(A: np.ndarray, b: np.ndarray, y: np.ndarray, low, high) -> float:
    """``min over the box of y . (A V - b) / sum(y)``: exact, no solver (a separable minimum).

    When it is > 0, no V of the box satisfies every ``A V <= b`` (the y-weighted sum of the
    rows would be <= 0 there).
    """
    total = float(np.sum(y))
    if total <= 0.0:
        return -np.inf
    c = y @ A
    return float((np.sum(np.minimum(c * low, c * high)) - y @ b) / total)


def joint_reach_proof(
    cost_model,
    V0,
    region: float,
    waypoints,
    *,
    max_rounds: int = 100,
    cuts_per_round: int = 40,
    weights: dict | None = None,
) -> ReachProof:
    """Whether any V of ``V0 +- region`` keeps the waypoints' points all within reach.

    See the module docstring: Kelley's cutting planes on the upper reach limits, the answer
    certified by the LP's dual multipliers (:func:`certified_margin`).

    Args:
        cost_model: a CostModel with Algorithm-1 points.
        V0: (n, 3) the box's centre, m.
        region: the box's half extent, m (> 0).
        waypoints: the waypoints whose points are tested together.
        max_rounds: linear programs at most, >= 1.
        cuts_per_round: cuts added per round (the most violated point-contact pairs), >= 1.
        weights: waypoint index -> its :func:`waypoint_weights`, where already computed
            (:func:`box_lower_bound` passes its own); the others are computed here.

    Raises:
        InvalidArgumentError: bad region, round or cut counts, or no waypoint.
    """
    from scipy.optimize import linprog

    _check_region(region)
    for name, value in (("max_rounds", max_rounds), ("cuts_per_round", cuts_per_round)):
        if isinstance(value, bool) or int(value) < 1:
            raise InvalidArgumentError(f"{name}: must be >= 1, got {value}")
    wanted = sorted({int(i) for i in waypoints})
    n = cost_model.n
    if not wanted or wanted[0] < 0 or wanted[-1] >= n:
        raise InvalidArgumentError(f"waypoints: expected indices in [0, {n}), got {wanted}")
    V0 = as_float_array("V0", V0, (n, 3))
    low, high = (V0 - region).ravel(), (V0 + region).ravel()
    known = {} if weights is None else weights
    blocks, positions, limits = [], [], []
    for group in cost_model.stance_groups:
        contacts = group.reach.positions_T.T
        for i in group.waypoints:
            if int(i) not in wanted:
                continue
            W = known.get(int(i))
            if W is None:
                W = waypoint_weights(cost_model, int(i))
            for c, position in enumerate(contacts):
                blocks.append(W)
                positions.append(np.broadcast_to(position, W.shape[:1] + (3,)))
                limits.append(np.full(W.shape[0], group.reach.high[c]))
    W, positions, limits = np.vstack(blocks), np.vstack(positions), np.concatenate(limits)
    rows: list[np.ndarray] = []
    bounds: list[float] = []
    V = V0.copy()
    empty = (np.zeros((0, 3 * n)), np.zeros(0))
    for rounds in range(int(max_rounds)):
        offset = W @ V - positions
        distance = np.linalg.norm(offset, axis=1)
        excess = distance - limits
        worst = np.argsort(-excess)[: int(cuts_per_round)]
        worst = worst[excess[worst] > PROOF_MARGIN]
        if worst.size == 0:  # V keeps every point within reach: nothing to prove
            A, b = (np.array(rows), np.array(bounds)) if rows else empty
            return ReachProof(False, float(excess.max()), rounds, (A, b), np.zeros(len(b)))
        for k in worst:
            u = offset[k] / distance[k]  # the tangent cut at the point's direction
            rows.append(np.kron(W[k], u))  # on V.ravel(): q_a = sum_j W_j V[j, a]
            bounds.append(limits[k] + u @ positions[k])
        A, b = np.array(rows), np.array(bounds)
        # min s subject to A V - b <= s, V in the box
        found = linprog(
            np.r_[np.zeros(3 * n), 1.0],
            A_ub=np.hstack([A, -np.ones((len(b), 1))]),
            b_ub=b,
            bounds=[*zip(low, high, strict=True), (None, None)],
            method="highs",
        )
        if found.status != 0:
            break
        y = np.maximum(-np.asarray(found.ineqlin.marginals), 0.0)
        margin = certified_margin(A, b, y, low, high)
        if margin > PROOF_MARGIN:
            return ReachProof(True, margin, rounds + 1, (A, b), y)
        V = found.x[: 3 * n].reshape(n, 3)
    A, b = (np.array(rows), np.array(bounds)) if rows else empty
    return ReachProof(False, -np.inf, int(max_rounds), (A, b), np.zeros(len(b)))
