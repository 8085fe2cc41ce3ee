"""The VRP cost g(V) of eq. (38): the share of infeasible points in the CoM waypoint hulls.

For VRP waypoints V (n, 3) the CoM waypoint x_i lies, for any phase durations in
``[t_min, t_max]^(n-1)``, in the bounded hull ``Conv(Q_i)``, ``Q_i = O_i @ [V; xi_f; x_s]``
(Algorithm 1). Each point q of Q_i is checked with FEASIBLE(q, sigma_i, w) for the CoM wrench
``w = [m (q - v_i) / b^2 - m g; 0]`` (37), and

    g(V) = sum_i (1 - #F_i / #Q_i)                                                  (38)

Modules, one concept each:

- :mod:`~dcm_gym.planning.costmodel.budget`: the point budget (Algorithm-1 point counts from
  the coefficient bounds, :class:`PointBudgetError`);
- :mod:`~dcm_gym.planning.costmodel.points`: the point sets (``"algorithm1"``, ``"vertices"``,
  ``"samples"``) and the memo of coefficient vertices;
- :mod:`~dcm_gym.planning.costmodel.layout`: the stance-group layout (:class:`StanceGroup`,
  :class:`FusedStance`, :class:`StanceReach`) the certificate reads;
- :mod:`~dcm_gym.planning.costmodel.checks`: the per-point FEASIBLE tests (fused rows, piqp);
- :mod:`~dcm_gym.planning.costmodel.prune`: the pruned batch engine (exact supports first);
- :mod:`~dcm_gym.planning.costmodel.model`: :class:`CostModel`, its backends and evaluation;
- :mod:`~dcm_gym.planning.costmodel.memo`: the cached default model, :func:`cost_model` and
  :func:`cost`.
"""

from __future__ import annotations

from dcm_gym.planning.costmodel.budget import (
    DEFAULT_MAX_POINTS,
    PointBudgetError,
    algorithm1_point_count,
)
from dcm_gym.planning.costmodel.layout import (
    FusedStance,
    StanceGroup,
    StanceReach,
    stance_reach,
)
from dcm_gym.planning.costmodel.memo import cost, cost_model
from dcm_gym.planning.costmodel.model import COST_BACKENDS, POINT_SETS, CostBreakdown, CostModel
from dcm_gym.planning.costmodel.prune import greedy_support

__all__ = [
    "COST_BACKENDS",
    "DEFAULT_MAX_POINTS",
    "POINT_SETS",
    "CostBreakdown",
    "CostModel",
    "FusedStance",
    "PointBudgetError",
    "StanceGroup",
    "StanceReach",
    "algorithm1_point_count",
    "cost",
    "cost_model",
    "greedy_support",
    "stance_reach",
]
