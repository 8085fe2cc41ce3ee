"""The controller's wrench QP keeps a friction margin even where the plan leaves it none.

A plan at g(V) = 0 may need, for a moment, more of a contact's friction cone than the
controller's usual margin (friction x0.6) allows; the QP's second try then widens the cone, but
only to 0.75 of the plan's friction: the world's friction may be 20 % lower than the plan's
(the disturbance case ``friction-x0.8``), and a hand commanded beyond that slides on its wall.
The truth is PyBullet: the hand's measured contact forces and the rollout's success criteria.
"""

import numpy as np
import pytest

pytest.importorskip("pybullet")

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.sim import disturbances  # noqa: E402
from dcm_gym.sim.executability import rollout_waypoints  # noqa: E402
from tests._contact_forces import record_friction_ratios  # noqa: E402

#: policy + descent's g(V) = 0 waypoints on a development scene (dcm_gym.scenarios.splits: a
#: failure named by the fresh draw at offset 100000): the left hand on a wall carries up to
#: 0.83 of the plan's friction at the end of its hand-and-foot phase when the second try may
#: use 0.85 of it, and slides 2.4 cm under friction x0.8.
SCENE = "random-1800043"
V = [
    [0.0001, 0.0, 0.8393],
    [-0.0, 0.0001, 0.8448],
    [0.0137, 0.0323, 0.843],
    [0.0144, 0.0329, 0.8448],
    [0.0188, -0.0491, 0.8499],
    [0.2425, 0.07, 0.8726],
    [0.243, 0.0699, 0.8738],
    [0.2555, -0.0126, 0.8772],
    [0.2544, -0.0121, 0.8815],
]


def test_a_hand_at_its_plans_friction_boundary_holds_with_20_percent_less_friction(monkeypatch):
    scenario = scenarios.load(SCENE)
    assert planning.cost(np.array(V), scenario) == 0.0
    case = {d.name: d for d in disturbances("standard")}["friction-x0.8"]
    # measured tangential / normal force of the left hand, loaded
    ratios = record_friction_ratios(monkeypatch, "left_arm", min_normal=60.0)
    verdict = rollout_waypoints(scenario, np.array(V), disturbance=case)
    assert verdict.durations_feasible
    hand = next(c for stance in scenario.stances for c in stance if c.kind == "hand")
    # the hand was loaded beyond the usual margin's share of its cone (0.6 of the plan's
    # friction): the plan is at the boundary the second try is for
    assert ratios and max(ratios) > 0.6 * hand.friction
    # ... and held: the hand moved less than 2 cm on its wall (slip is the rollout's own
    # measure, PyBullet's end-box pose), nothing fell or touched
    assert verdict.success, verdict.detail
    assert verdict.max_slip < 0.02
