"""The per-point checks of g(V) (38): FEASIBLE(q, sigma_i, w) for the CoM wrench of (37).

Each point q of Q_i is checked with FEASIBLE(q, sigma_i, w) for the CoM wrench
``w = [m (q - v_i) / b^2 - m g; 0]`` (37), and

    g(V) = sum_i (1 - #F_i / #Q_i)                                                  (38)

Two implementations of FEASIBLE:

- :func:`feasible`: ``WrenchFeasibility.feasible_batch`` with the ``"polytope"`` backend (the
  stance's wrench polytope) or ``"qp"`` (one piqp QP (34) per point, the paper's way);
- :func:`fused_rows`: the same decision as the ``"polytope"`` backend for the wrenches
  :func:`origin_wrenches` forms about the world origin, with the polytope's move to its
  reference point folded into the rows of a :class:`~dcm_gym.planning.costmodel.layout.FusedStance`
  (a reach test first, then the rows on the points that passed it).
"""

from __future__ import annotations

import numpy as np

__all__ = ["FEASIBILITY_BACKEND", "feasible", "fused_rows", "origin_wrenches"]

#: ``WrenchFeasibility.feasible_batch`` backend of each cost backend.
FEASIBILITY_BACKEND = {"batch": "polytope", "polytope": "polytope", "piqp": "qp"}

_CHUNK_ENTRIES = 1 << 16  # (points x facets) entries per product in the fused test


def origin_wrenches(robot, q: np.ndarray, q_minus_v: np.ndarray) -> np.ndarray:
    """``[f; q x f; -1]`` / m g for the CoM wrenches of (37) about the world origin, (k, 7).

    Args:
        robot: the robot (``mass``, ``b``, ``gravity``, ``weight``).
        q: CoMs (k, 3), m.
        q_minus_v: ``q - v_i`` for each CoM (k, 3), m.
    """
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


def fused_rows(q: np.ndarray, q_sq: np.ndarray, w: np.ndarray, data, limit: float) -> np.ndarray:
    """FEASIBLE of (37) for one stance's CoMs q (k, 3): reach test, then polytope rows.

    Same decision as ``WrenchFeasibility.feasible_batch(..., backend="polytope")``: every
    CoM-to-contact distance within the reach of its kind, and the wrench moved to the
    polytope's reference within ``tolerance * m g`` of every row (the move is folded into
    the rows, see :class:`~dcm_gym.planning.costmodel.layout.FusedStance`).

    Args:
        q: CoMs (k, 3), m.
        q_sq: their squared norms (k,).
        w: their wrenches from :func:`origin_wrenches` (k, 7).
        data: the stance's ``FusedStance``.
        limit: the tolerance in units of the weight (``absolute_tolerance / weight``).

    Returns:
        1.0 for a feasible point, else 0.0, (k,).
    """
    reach = data.reach
    dist_sq = q_sq[:, None] - 2.0 * (q @ reach.positions_T) + reach.positions_sq
    ok = np.all((dist_sq >= reach.low_sq) & (dist_sq <= reach.high_sq), axis=1)
    rows = np.flatnonzero(ok) if ok.sum() < 0.9 * ok.size else None
    if rows is not None:  # only the kinematically feasible points need the wrench test
        w = w[rows]
    dynamic = np.ones(w.shape[0], dtype=bool)
    if data.b.size:
        Ab = data.Ab
        step = max(64, _CHUNK_ENTRIES // Ab.shape[1])  # keep each product cache-sized
        for start in range(0, w.shape[0], step):
            block = w[start : start + step]
            dynamic[start : start + step] = np.max(block @ Ab, axis=1) <= limit
    if data.e.size:
        dynamic &= np.max(np.abs(w[:, :6] @ data.E - data.e), axis=1) <= limit
    if rows is None:
        ok &= dynamic
    else:
        ok[rows] = dynamic
    return ok.astype(np.float64)


def feasible(feasibility, q: np.ndarray, q_minus_v: np.ndarray, stance, backend: str):
    """FEASIBLE for CoMs q with wrenches ``[m (q - v)/b^2 - m g; 0]`` (37).

    Args:
        feasibility: the ``WrenchFeasibility`` (its robot gives m, b, g).
        q: CoMs (k, 3), m.
        q_minus_v: ``q - v_i`` for each CoM (k, 3), m.
        stance: the stance.
        backend: ``feasible_batch`` backend, ``"polytope"`` or ``"qp"``.

    Returns:
        1.0 for a feasible point, else 0.0, (k,).
    """
    robot = feasibility.robot
    wrenches = np.zeros((q.shape[0], 6))
    wrenches[:, :3] = (robot.mass / robot.b**2) * q_minus_v
    wrenches[:, 2] += robot.mass * robot.gravity
    return feasibility.feasible_batch(q, stance, wrenches, backend=backend).astype(np.float64)
