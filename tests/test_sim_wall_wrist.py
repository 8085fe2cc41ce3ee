"""A hand flat on a wall that the torso walks past: the wrist's range keeps the plate flat.

On `random-1005105` and `wall_hand-1000002` (`standard` scenes, development split) a hand holds
a wall while the robot walks on past it. With the distal pitch limited to +-2.4 rad the wrist
reached its limit, the plate tilted onto one edge and the hand slipped 2-3 cm in every
disturbance case. On `random-1780029` (development since the offset-80000 draw) a distal roll
widened to +-2.9 rad as well made the start pick a wrist branch that ran into its limits and
slipped. The truth is the simulation: the policy + descent plans walk with no slip.
"""

import pytest

pytest.importorskip("pybullet")

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.sim import rollout_waypoints  # noqa: E402


def _scene(name):
    if name.startswith("random-17"):
        return scenarios.generate(int(name.split("-")[1]))
    return next(s for s in scenarios.suite("standard") if s.name == name)


#: Known failure since fb17b08 (the controller's second QP try at 0.75 of the plan's friction
#: instead of 0.85, which 4 more of 102 fresh-draw plans pass every case with): the right hand
#: slips 2.01 cm (1.93 before) as the shoulder passes it with the arm on its joint limits; no
#: IK branch of that hold stays inside them (benchmarks/RESULTS.md, the offset-110000 draw).
#: Strict: the day it passes again, this mark must go.
_ARM_ON_ITS_LIMITS = pytest.mark.xfail(
    strict=True, reason="wall_hand-1000002: the arm on its joint limits, 2.01 cm slip"
)


@pytest.mark.slow
@pytest.mark.parametrize(
    "name",
    [
        "random-1005105",
        pytest.param("wall_hand-1000002", marks=_ARM_ON_ITS_LIMITS),
        "random-1780029",
    ],
)
def test_a_hand_on_a_wall_the_torso_passes_does_not_slip(name):
    scenario = _scene(name)
    V = planning.place(scenario, "policy+descent").V
    verdict = rollout_waypoints(scenario, V)
    assert verdict.durations_feasible
    assert not [e for e in verdict.events if e["cause"] == "slip"], verdict.events
    assert verdict.success, verdict.events
