"""A foot that skips a step on the way down lands without touching the skipped step.

On `stairs_down-1001001` (a `hard` scene, development split) the left foot goes from the top
step straight to the ground, past the middle step whose edge lies a few centimetres behind
the target heel. With a 9 cm straight descent, the foot ran 4-5 cm behind its path in the fast
part of the swing and its heel landed on that edge (122 N, unplanned contact).

On `stairs_down-1000003` (a `standard` scene, development split) the right foot does the same
in 0.46 s, its heel 3.5 cm past the middle step's edge at touch-down; tracked with the arms'
swing gains it ran 6 cm behind its path as it came down and struck that edge (129 N): a
foot's swing gains are ``ControllerGains.foot_swing_scale`` (1.5) times the arms'.

The truth is the simulation: the policy + descent plan walks, and no link touches the
skipped step.
"""

import pytest

pytest.importorskip("pybullet")

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.sim import rollout_waypoints  # noqa: E402


@pytest.mark.slow
@pytest.mark.parametrize(
    ("suite", "name"), [("hard", "stairs_down-1001001"), ("standard", "stairs_down-1000003")]
)
def test_a_foot_skipping_a_step_down_clears_the_skipped_step(suite, name):
    scenario = next(s for s in scenarios.suite(suite) if s.name == name)
    V = planning.place(scenario, "policy+descent").V
    verdict = rollout_waypoints(scenario, V)
    assert verdict.durations_feasible
    touched = [e for e in verdict.events if e["cause"] == "unplanned contact"]
    assert not touched, touched
    assert verdict.success, verdict.events
