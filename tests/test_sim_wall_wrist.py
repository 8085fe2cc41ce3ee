"""A hand flat on a wall that the torso walks past: the wrist's range keeps the plate flat.

On `random-1005105` (a `standard` scene, development split) the left hand holds a wall while the
robot walks on past it. With the distal pitch limited to +-2.4 rad and the roll to +-2.2 rad, the
wrist reached its limit, the plate tilted onto one edge and the hand slipped 2-3 cm in every
disturbance case. The truth is the simulation: the policy + descent plan walks with no slip.
"""

import pytest

pytest.importorskip("pybullet")

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.sim import rollout_waypoints  # noqa: E402


@pytest.mark.slow
def test_a_hand_on_a_wall_the_torso_passes_does_not_slip():
    scenario = next(s for s in scenarios.suite("standard") if s.name == "random-1005105")
    V = planning.place(scenario, "policy+descent").V
    verdict = rollout_waypoints(scenario, V)
    assert verdict.durations_feasible
    assert not [e for e in verdict.events if e["cause"] == "slip"], verdict.events
    assert verdict.success, verdict.events
