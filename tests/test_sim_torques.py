"""Torque saturation of the simulated humanoid: what PyBullet applies, not what is returned.

``Humanoid.apply_torques`` must clip commands to the joint effort limits. The rollouts never
come near the limits, so the clip is checked directly here: commands far beyond the limits
(and mixed ones) are sent through the method, and the resulting motion after a few physics
steps is compared with the motion of an identical robot driven through raw PyBullet calls with
the torques clipped in the test to the effort limits PyBullet read from the URDF
(``getJointInfo``), not to the package's ``torque_limits`` array.
"""

import numpy as np
import pytest

pybullet = pytest.importorskip("pybullet")

from dcm_gym.sim import Humanoid, HumanoidSpec, Simulation  # noqa: E402

STEPS = 5


def _motion(command, through_method: bool):
    """Joint positions and velocities after STEPS steps of a constant command, in free fall.

    No ground: no contacts, so the motion is a function of the applied torques only.
    """
    sim = Simulation()
    try:
        humanoid = Humanoid(sim, HumanoidSpec.from_robot(76.0, 0.9))
        q = np.zeros(humanoid.n_joints)
        q[3::6] = 0.05  # telescopic joints inside their range
        humanoid.reset_configuration([0.0, 0.0, 2.0], q)
        effort = np.array(
            [sim.physics.getJointInfo(humanoid.body, j)[10] for j in range(humanoid.n_joints)]
        )
        tau = command(effort)
        for _ in range(STEPS):
            if through_method:
                returned = humanoid.apply_torques(tau)
            else:
                returned = None
                sim.physics.setJointMotorControlArray(
                    humanoid.body,
                    list(range(humanoid.n_joints)),
                    pybullet.TORQUE_CONTROL,
                    forces=list(map(float, tau)),
                )
            sim.physics.stepSimulation()
        states = sim.physics.getJointStates(humanoid.body, list(range(humanoid.n_joints)))
        base = sim.physics.getBaseVelocity(humanoid.body)
        motion = np.concatenate([[s[0] for s in states], [s[1] for s in states], *base])
        return motion, effort, returned
    finally:
        sim.close()


def _signs(n):
    return np.where(np.arange(n) % 3 == 1, -1.0, 1.0)


@pytest.mark.parametrize("factor", [1.5, 40.0])
def test_commands_beyond_the_limits_apply_exactly_the_limits(factor):
    def huge(effort):
        return factor * effort * _signs(effort.size)

    def at_limit(effort):
        return effort * _signs(effort.size)

    got, effort, returned = _motion(huge, through_method=True)
    want, _, _ = _motion(at_limit, through_method=False)
    unclipped, _, _ = _motion(huge, through_method=False)
    assert np.all(effort > 0)
    np.testing.assert_array_equal(returned, effort * _signs(effort.size))
    # PyBullet itself does not saturate TORQUE_CONTROL: the unclipped command moves differently
    assert np.max(np.abs(unclipped - want)) > 1e-3
    np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12)


def test_mixed_commands_clip_only_the_saturated_joints():
    rng = np.random.default_rng(7)
    scale = rng.uniform(-3.0, 3.0, 24)

    def command(effort):
        return scale * effort

    def clipped(effort):
        return np.clip(scale, -1.0, 1.0) * effort

    assert np.any(np.abs(scale) < 1.0) and np.any(np.abs(scale) > 1.0)
    got, effort, returned = _motion(command, through_method=True)
    want, _, _ = _motion(clipped, through_method=False)
    np.testing.assert_array_equal(returned, np.clip(scale, -1.0, 1.0) * effort)
    np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12)
