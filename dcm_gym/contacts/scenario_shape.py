"""The shape of a scenario as planning and timing take it: stances and the waypoint map.

Shared by the planning functions (rest VRPs (36), the cost model (38)) and the duration
planner; it needs only :class:`~dcm_gym.contacts.Stance`, so it lives at the contacts layer.
"""

from __future__ import annotations

import numpy as np

from dcm_gym.contacts.contact import Stance
from dcm_gym.errors import InvalidArgumentError, ScenarioError

__all__ = ["validate_scenario"]


def validate_scenario(scenario) -> None:
    """Check that ``scenario`` looks like a :class:`dcm_gym.scenarios.Scenario`.

    Raises:
        InvalidArgumentError: an attribute is missing (for example a name passed instead).
        ScenarioError: stances or the waypoint-to-stance map are malformed.
    """
    for attr in ("stances", "waypoint_stances", "robot", "interpolation", "t_min", "t_max"):
        if not hasattr(scenario, attr):
            raise InvalidArgumentError(
                f"scenario: expected a dcm_gym.scenarios.Scenario, missing attribute {attr!r}"
            )
    stances = list(scenario.stances)
    if not stances or not all(isinstance(s, Stance) for s in stances):
        raise ScenarioError("scenario.stances: expected a non-empty list of Stance")
    ws = np.asarray(scenario.waypoint_stances)
    if ws.ndim != 1 or ws.size < 2 or not np.issubdtype(ws.dtype, np.integer):
        raise ScenarioError(
            "scenario.waypoint_stances: expected an integer array of at least 2 stance indices, "
            f"got {ws!r}"
        )
    if np.any(ws < 0) or np.any(ws >= len(stances)):
        raise ScenarioError(
            f"scenario.waypoint_stances: indices must lie in [0, {len(stances) - 1}] "
            f"(the scenario has {len(stances)} stances), got {ws.tolist()}"
        )
