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

Each waypoint then contributes at least ``proven_i / points_i`` to g wherever V lies in the
box, and ``lower_bound = sum_i proven_i / points_i > 0`` proves that no V of the box has
g = 0 (the scene is infeasible there). The bound sees single points only: a scene whose
infeasibility needs several points or several rows at once (each point feasible on its own
somewhere in the box, never all together) gets the bound 0, which proves nothing.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError

__all__ = [
    "BoxBound",
    "box_lower_bound",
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
            much the box's best value misses the limit); None when nothing is proven.
    """

    lower_bound: float
    region: float
    proven: np.ndarray
    points: np.ndarray
    by_reach: np.ndarray
    witness: dict | None = field(default=None)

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


def box_lower_bound(cost_model, V0, region: float = 0.3) -> BoxBound:
    """A lower bound on g(V) over ``V0 +- region`` from points infeasible in the whole box.

    Args:
        cost_model: a :class:`~dcm_gym.planning.costmodel.CostModel` with Algorithm-1 points
            (the default ``points``).
        V0: (n, 3) the box's centre, m (for example the rest VRPs V_ini (36)).
        region: the box's half extent, m (> 0).

    Returns:
        The :class:`BoxBound`.

    Raises:
        InvalidArgumentError: a non-positive or non-finite region, or a model without
            Algorithm-1 points.
        ShapeError, NonFiniteError: bad V0.
    """
    if not np.isfinite(region) or region <= 0.0:
        raise InvalidArgumentError(f"region: must be finite and > 0 m, got {region}")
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
    witness = None
    for group in cost_model.stance_groups:
        reach = group.reach
        table = None if group.fused is None else group.fused.row_table()
        terms = None if table is None else row_terms(cost_model, table)
        for i in group.waypoints:
            W = waypoint_weights(cost_model, i)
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
    bound = float(np.sum(proven / np.maximum(points, 1)))
    return BoxBound(
        lower_bound=bound,
        region=float(region),
        proven=proven,
        points=points,
        by_reach=by_reach,
        witness=witness,
    )
