"""A swinging arm near the gimbal lock of its shoulder: the controller keeps it off its limits.

The shoulder is a yaw-roll-pitch chain; with the roll at +-90 deg (an arm held out sideways to a
rail at chest height) the yaw and pitch axes align and turn against each other without moving
the hand. Tracked only in task space, they drift into their stops during the swing, the hand
lands with two joints on their limits, the limits carry load that no command accounts for, and
the torso tips over. The truth is PyBullet: the joint states along the swing and the rollout's
own success criteria.
"""

import numpy as np
import pytest

pytest.importorskip("pybullet")

from dcm_gym import scenarios  # noqa: E402
from dcm_gym.sim import controller as controller_module  # noqa: E402
from dcm_gym.sim.executability import rollout_waypoints  # noqa: E402

#: A g(V) = 0 placement (the shipped policy's of commit 26c5f03) on a development scene: the
#: left arm starts hovering over the rail h0 in gimbal lock (roll 1.6 rad).
SCENE = "random-1000038"
V = [
    [0.0002, 0.0, 0.7328],
    [-0.0002, 0.0, 0.7482],
    [0.0447, 0.1267, 0.7539],
    [0.0465, 0.128, 0.7558],
    [0.0615, 0.1336, 0.7783],
    [0.2912, 0.1279, 0.8467],
    [0.2945, 0.1278, 0.8607],
    [0.3538, -0.0039, 0.8844],
    [0.36, -0.0027, 0.8851],
]


def test_an_arm_starting_in_gimbal_lock_lands_off_its_limits_and_the_plan_walks(monkeypatch):
    scenario = scenarios.load(SCENE)
    seen = []  # (time, the left arm's smallest revolute-joint distance to its limits, rad)
    compute = controller_module.WholeBodyController.compute

    def spy(self, t, state, xi_ref, xi_dot_ref):
        hum = self.humanoid
        idx = hum.limb_joints["left_arm"]
        revolute = idx[~hum.prismatic[idx]]
        q = state.q[revolute]
        gap = np.minimum(q - hum.joint_lower[revolute], hum.joint_upper[revolute] - q)
        seen.append((float(t), float(np.min(gap))))
        return compute(self, t, state, xi_ref, xi_dot_ref)

    monkeypatch.setattr(controller_module.WholeBodyController, "compute", spy)
    verdict = rollout_waypoints(scenario, np.array(V))
    assert verdict.durations_feasible
    times, gaps = np.array(seen).T
    # the hand touches the rail at the first switch; from then on the joints must stay off
    # their stops (PyBullet's joint states)
    assert np.min(gaps[times > 0.4]) > 0.05
    assert verdict.success, verdict.detail


#: Nelder-Mead's g(V) = 0 waypoints on a development scene whose left hand lets go of its wall
#: with the shoulder roll 0.23 rad from its limit (inside the band the null-space push acts in).
RELEASE_SCENE = "random-1000042"
RELEASE_V = [
    [0.0382, 0.0105, 0.8754],
    [0.0351, 0.008, 0.8811],
    [0.0695, 0.0546, 0.872],
    [0.0903, 0.0963, 0.8584],
    [0.0845, -0.0232, 0.7357],
    [0.3562, 0.0729, 0.8911],
    [0.2765, 0.0742, 0.8836],
    [0.2958, -0.0035, 0.793],
    [0.3595, 0.0199, 0.9635],
]


def test_a_hand_letting_go_is_not_pushed_back_into_its_wall():
    """At the release the hand's torques switch from its contact wrench to its retreat path; a
    null-space push at full strength from the first step presses it back into the wall it left
    (59 N, an unplanned contact); ramped in, the hand leaves cleanly (PyBullet's forces)."""
    verdict = rollout_waypoints(scenarios.load(RELEASE_SCENE), np.array(RELEASE_V))
    assert verdict.durations_feasible
    assert verdict.max_unplanned_force < 50.0, verdict.detail
    assert verdict.success, verdict.detail
