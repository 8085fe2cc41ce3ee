"""The module memo of default cost models, and g(V) of eq. (38) as a function of a scenario.

:func:`cost_model` keeps one default :class:`~dcm_gym.planning.costmodel.CostModel`
(Algorithm-1 points, batch backend) per scenario (weakly keyed: it goes with the scenario);
:func:`cost` evaluates g(V) of (38) through it.
"""

from __future__ import annotations

import weakref

from dcm_gym.contacts.scenario_shape import validate_scenario
from dcm_gym.planning.costmodel.budget import DEFAULT_MAX_POINTS
from dcm_gym.planning.costmodel.model import CostModel

__all__ = ["cost", "cost_model"]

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
