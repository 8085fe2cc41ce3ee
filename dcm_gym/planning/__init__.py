"""Optimal VRP placement (paper Section V): rest VRPs (36), the cost g(V) (38), optimizers (39).

- :func:`rest_vrps` / :func:`solve_rest_vrps`: one rest CoM per stance, eq. (36).
- :func:`initial_waypoints`: V_ini, the rest VRPs repeated by the waypoint-to-stance map.
- :class:`CostModel` / :func:`cost`: g(V) of eq. (38) on the Algorithm-1 hull points (in the
  package :mod:`dcm_gym.planning.costmodel`).
- :class:`FeasibilityCertificate`: exact ``g(V) == 0`` test and continuous margins.
- :func:`nelder_mead` (the paper's baseline) and :func:`cmaes`: ``argmin_V g(V)``, eq. (39).
- :func:`robust_placement`: waypoints with all hulls feasible with room to spare.
- :func:`margin_descent`: the same margin objective with its exact gradient (a bundle method).
- :func:`box_lower_bound`: g(V) >= a bound at every V of a box (hull points infeasible there).
- :func:`place`: one API over every placement method, returning a :class:`Placement`.
- :class:`PreparedScenario` / :func:`prepare`: a scene with its rest VRPs and cost model.
- :func:`plan_durations` (in :mod:`dcm_gym.planning.durations`): phase durations for a V.
"""

from __future__ import annotations

import sys

from dcm_gym.planning import costmodel
from dcm_gym.planning.certificate import FeasibilityCertificate, certificate_for
from dcm_gym.planning.costmodel import (
    COST_BACKENDS,
    DEFAULT_MAX_POINTS,
    POINT_SETS,
    CostBreakdown,
    CostModel,
    PointBudgetError,
    algorithm1_point_count,
    cost,
    cost_model,
)
from dcm_gym.planning.descent import MarginDescent, margin_descent
from dcm_gym.planning.infeasibility import BoxBound, box_lower_bound
from dcm_gym.planning.initial import boundary_points, initial_waypoints
from dcm_gym.planning.optimize import (
    OptimizationResult,
    cmaes,
    fminsearch_simplex,
    nelder_mead,
    nelder_mead_steps,
)
from dcm_gym.planning.placement import Placement, method_names, place, register_method
from dcm_gym.planning.rest import (
    RestVrps,
    RestWeights,
    rest_objective,
    rest_vrps,
    scenario_feasibility,
    solve_rest_vrps,
)
from dcm_gym.planning.robust import RobustPlacement, robust_placement
from dcm_gym.planning.scene import PreparedScenario, prepare, prepared, scenario_key

# the former module dcm_gym.planning.cost (now the package costmodel): an import alias for old
# code (``from dcm_gym.planning.cost import CostModel``); ``planning.cost`` is the function g(V)
sys.modules.setdefault(f"{__name__}.cost", costmodel)

__all__ = [
    "BoxBound",
    "COST_BACKENDS",
    "DEFAULT_MAX_POINTS",
    "POINT_SETS",
    "CostBreakdown",
    "CostModel",
    "FeasibilityCertificate",
    "MarginDescent",
    "OptimizationResult",
    "Placement",
    "PointBudgetError",
    "PreparedScenario",
    "RestVrps",
    "RestWeights",
    "RobustPlacement",
    "algorithm1_point_count",
    "boundary_points",
    "box_lower_bound",
    "certificate_for",
    "cmaes",
    "cost",
    "cost_model",
    "fminsearch_simplex",
    "initial_waypoints",
    "margin_descent",
    "method_names",
    "nelder_mead",
    "nelder_mead_steps",
    "place",
    "plan_durations",
    "prepare",
    "prepared",
    "register_method",
    "rest_objective",
    "rest_vrps",
    "robust_placement",
    "scenario_key",
    "scenario_feasibility",
    "solve_rest_vrps",
]


def __getattr__(name: str):
    # the duration planner lives in its own package, dcm_gym.timing; import it on first use
    if name in ("plan_durations", "DurationPlan"):
        from dcm_gym import timing

        return getattr(timing, name)
    raise AttributeError(f"module 'dcm_gym.planning' has no attribute {name!r}")
