"""A plan at the boundary of its friction cones: the controller's QP must be able to use them.

The controller's wrench QP (34) keeps margins from the real contacts (friction times 0.6,
rectangles times 0.85). A g(V) = 0 plan may need more of the cone than that: the QP then leaves
a residual, the torso moment is what it gives up, and the torso tips over while the foot
saturates the reduced cone. The controller retries such wrenches with slimmer margins. The
truth is PyBullet's contact forces (friction ratio of the loaded feet) and the rollout's own
success criteria.
"""

import numpy as np
import pytest

pytest.importorskip("pybullet")

from dcm_gym import scenarios  # noqa: E402
from dcm_gym.sim.executability import rollout_waypoints  # noqa: E402
from tests._contact_forces import record_friction_ratios  # noqa: E402

#: Nelder-Mead's g(V) = 0 waypoints on a development scene (dcm_gym.scenarios.splits: the
#: held-out comparison whose rollouts were debugged): while the right hand holds the rail,
#: the right foot must push forward with about 0.45 of its normal force (friction 0.63).
SCENE = "random-1000032"
V = [
    [0.0368, -0.0455, 0.8639],
    [0.0721, -0.0082, 0.8017],
    [0.2518, 0.0536, 0.8768],
    [0.1358, -0.0381, 0.8269],
    [0.1861, -0.1619, 0.6325],
    [0.2709, -0.0604, 0.8139],
    [0.3869, -0.0552, 0.8245],
    [0.4268, 0.0616, 0.8293],
    [0.4243, -0.0208, 0.6597],
]


def test_a_plan_at_the_friction_boundary_walks_without_slip(monkeypatch):
    scenario = scenarios.load(SCENE)
    # measured tangential / normal force of the right foot's end box
    ratios = record_friction_ratios(monkeypatch, "right_leg", min_normal=50.0)
    verdict = rollout_waypoints(scenario, np.array(V))
    assert verdict.durations_feasible
    assert verdict.success, verdict.detail
    friction = min(c.friction for stance in scenario.stances for c in stance)
    # the foot used more than the 0.6 share of its cone the plain QP allows, and stayed inside
    assert 0.6 * friction < max(ratios) < friction
