"""The final waypoints of Nelder-Mead and of the shipped policy walk in PyBullet on every
shipped scene (scenario friction, every link colliding, fixed success criteria).

The truth is the simulation itself; the waypoints come from the optimizers as a user gets them
(the policy's with its nearest certified step, ``TrainedPolicy.place``'s default). The policy's
toro_hemisphere plan used to be a strict xfail: its full proposal crouches the CoM and leans it
towards the hand support until the chest presses on the support's edge.
"""

import pytest

pytest.importorskip("pybullet")

from dcm_gym import planning, scenarios  # noqa: E402
from dcm_gym.sim import rollout_waypoints  # noqa: E402

SHIPPED = ("toro_hemisphere", "wall_support", "flat_walk", "stairs_up")


@pytest.mark.parametrize("name", SHIPPED)
def test_nelder_mead_waypoints_walk(name):
    scenario = scenarios.load(name)
    V = planning.nelder_mead(scenario, max_iterations=200).V
    verdict = rollout_waypoints(scenario, V)
    assert verdict.durations_feasible
    assert verdict.success, verdict.events


@pytest.mark.parametrize("name", SHIPPED)
def test_policy_waypoints_walk(name):
    pytest.importorskip("stable_baselines3")
    from dcm_gym.training.policy import load_shipped_policy

    scenario = scenarios.load(name)
    V = load_shipped_policy().place(scenario).V
    verdict = rollout_waypoints(scenario, V)
    assert verdict.durations_feasible
    assert verdict.success, verdict.events
