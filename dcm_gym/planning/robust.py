"""VRP placement with a feasibility margin: minimize the worst certificate margin.

g(V) of eq. (38) is a count: flat wherever every hull point is feasible, so an optimizer of g
stops at the first V it finds with g = 0, typically right on the edge of the feasible set.
The margins of :class:`dcm_gym.planning.certificate.FeasibilityCertificate` are continuous and
negative inside it; minimizing

    ``h(V) = max_i m_i(V) + weight * mean_i max(m_i(V), -cap)``

over the box ``V_ini +- region`` pushes every waypoint's hull into the feasible set with room to
spare (``h < 0`` proves ``g(V) = 0``). Such margin-optimal placements are the demonstrations
the learned placement policy is pretrained on (:mod:`dcm_gym.training.imitation`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from dcm_gym._validation import as_float_array
from dcm_gym.errors import InvalidArgumentError

__all__ = ["RobustPlacement", "margin_objective", "robust_placement"]


@dataclass(frozen=True)
class RobustPlacement:
    """A margin-optimal VRP placement.

    Attributes:
        V: (n, 3) waypoints, m, inside ``V0 +- region``.
        margins: (n,) certificate margins at V (``<= 0``: all hull points feasible).
        objective: h(V).
        cost: g(V) of (38).
        evaluations: margin evaluations.
        seconds: wall time, s.
    """

    V: np.ndarray
    margins: np.ndarray
    objective: float
    cost: float
    evaluations: int
    seconds: float


def margin_objective(margins: np.ndarray, weight: float, cap: float) -> float:
    """``h(V) = max_i m_i + weight * mean_i max(m_i, -cap)`` of the margins ``m_i(V)``."""
    return float(np.max(margins) + weight * np.mean(np.maximum(margins, -cap)))


def robust_placement(
    scenario,
    V0=None,
    *,
    region: float = 0.3,
    max_evaluations: int = 1000,
    weight: float = 0.1,
    cap: float = 0.05,
    cost_model=None,
) -> RobustPlacement:
    """Minimize the margin objective h(V) with Nelder-Mead inside ``V0 +- region``.

    Args:
        scenario: the scenario.
        V0: start and box centre, (n, 3); default V_ini (rest VRPs (36)).
        region: half extent of the box around V0, m (> 0).
        max_evaluations: margin evaluations allowed (>= 1).
        weight: weight of the mean term of h (>= 0).
        cap: margins below ``-cap`` no longer count in the mean term (>= 0).
        cost_model: a default-point, batch-backend CostModel; default the cached one.

    Returns:
        The :class:`RobustPlacement`.

    Raises:
        InvalidArgumentError: non-positive region or budget, negative weight or cap.
        ShapeError, NonFiniteError: bad V0.
    """
    from dcm_gym.planning.certificate import certificate_for
    from dcm_gym.planning.costmodel import cost_model as default_model
    from dcm_gym.planning.initial import initial_waypoints

    if not np.isfinite(region) or region <= 0.0:
        raise InvalidArgumentError(f"region: must be finite and > 0 m, got {region}")
    if isinstance(max_evaluations, bool) or int(max_evaluations) < 1:
        raise InvalidArgumentError(f"max_evaluations: must be >= 1, got {max_evaluations}")
    if weight < 0.0 or cap < 0.0:
        raise InvalidArgumentError(f"weight, cap: must be >= 0, got {weight}, {cap}")
    model = default_model(scenario) if cost_model is None else cost_model
    certificate = certificate_for(model)
    V0 = initial_waypoints(scenario) if V0 is None else as_float_array("V0", V0, (model.n, 3))
    low, high = V0 - region, V0 + region
    shape = V0.shape

    def h(margins: np.ndarray) -> float:
        return margin_objective(margins, weight, cap)

    def objective(x: np.ndarray) -> float:
        return h(certificate.waypoint_margins(np.clip(x.reshape(shape), low, high)))

    start = time.perf_counter()
    result = minimize(
        objective,
        V0.ravel(),
        method="Nelder-Mead",
        options={"maxfev": int(max_evaluations), "adaptive": True, "xatol": 1e-5, "fatol": 1e-7},
    )
    V = np.clip(result.x.reshape(shape), low, high)
    margins = certificate.waypoint_margins(V)
    seconds = time.perf_counter() - start
    return RobustPlacement(
        V=V,
        margins=margins,
        objective=h(margins),
        cost=float(model.cost(V)),
        evaluations=int(result.nfev),
        seconds=seconds,
    )
