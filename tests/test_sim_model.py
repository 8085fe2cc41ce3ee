"""The simulated humanoid: mass, CoM, kinematics and gravity torques against PyBullet itself."""

import numpy as np
import pytest

pytest.importorskip("pybullet")

from dcm_gym.errors import InvalidArgumentError  # noqa: E402
from dcm_gym.sim import Humanoid, HumanoidSpec, Simulation  # noqa: E402
from dcm_gym.sim.humanoid import matrix_to_quaternion, quaternion_to_matrix  # noqa: E402
from dcm_gym.sim.spec import LIMB_NAMES  # noqa: E402


@pytest.fixture(scope="module")
def robot():
    sim = Simulation()
    sim.add_ground()
    humanoid = Humanoid(sim, HumanoidSpec.from_robot(76.0, 0.9))
    yield sim, humanoid
    sim.close()


def _standing(humanoid):
    spec = humanoid.spec
    base = np.array([0.0, 0.0, spec.hip_height + spec.torso_offset])
    humanoid.reset_configuration(base, np.zeros(humanoid.n_joints))
    return humanoid.read_state()


def test_mass_and_standing_com_match_the_robot_model(robot):
    sim, humanoid = robot
    masses = [sim.physics.getDynamicsInfo(humanoid.body, j)[0] for j in range(-1, 24)]
    assert sum(masses) == pytest.approx(76.0, rel=1e-9)
    state = _standing(humanoid)
    # whole-body CoM computed plainly from PyBullet's link CoMs
    links = sim.physics.getLinkStates(humanoid.body, list(range(24)))
    base = sim.physics.getBasePositionAndOrientation(humanoid.body)[0]
    points = np.array([base] + [s[0] for s in links])
    com = np.average(points, axis=0, weights=masses)
    np.testing.assert_allclose(state.com, com, atol=1e-9)
    assert com[2] == pytest.approx(0.9, abs=1e-3)
    for leg in ("right_leg", "left_leg"):
        sole, _ = humanoid.end_pose(state, leg)
        assert sole[2] == pytest.approx(0.0, abs=1e-6)


def test_limb_jacobian_matches_pybullet(robot):
    sim, humanoid = robot
    rng = np.random.default_rng(3)
    spec = humanoid.spec
    base = np.array([0.0, 0.0, spec.hip_height + spec.torso_offset])
    q = rng.normal(0.0, 0.3, 24)
    q[3::6] = rng.uniform(-0.1, 0.1, 4)
    humanoid.reset_configuration(base, q)
    state = humanoid.read_state()
    for limb in LIMB_NAMES:
        point, rot = humanoid.end_pose(state, limb)
        link = humanoid.end_link[limb]
        local = state.frame_rotation[link].T @ (point - state.frame_position[link])
        lin, ang = sim.physics.calculateJacobian(
            humanoid.body, link, local.tolist(), q.tolist(), [0.0] * 24, [0.0] * 24
        )
        lin, ang = np.array(lin)[:, 6:], np.array(ang)[:, 6:]
        idx = humanoid.limb_joints[limb]
        jac = humanoid.limb_jacobian(state, limb, point)
        np.testing.assert_allclose(jac[:3], lin[:, idx], atol=1e-6)
        np.testing.assert_allclose(jac[3:], ang[:, idx], atol=1e-6)


def test_limb_jacobian_matches_finite_differences(robot):
    _, humanoid = robot
    spec = humanoid.spec
    base = np.array([0.0, 0.0, spec.hip_height + spec.torso_offset])
    q = np.full(24, 0.1)
    humanoid.reset_configuration(base, q)
    state = humanoid.read_state()
    limb = "left_arm"
    idx = humanoid.limb_joints[limb]
    p0, _ = humanoid.end_pose(state, limb)
    jac = humanoid.limb_jacobian(state, limb, p0)
    eps = 1e-3  # PyBullet reports link frames in single precision
    for col, j in enumerate(idx):
        points = []
        for sign in (1.0, -1.0):
            dq = q.copy()
            dq[j] += sign * eps
            humanoid.reset_configuration(base, dq)
            points.append(humanoid.end_pose(humanoid.read_state(), limb)[0])
        np.testing.assert_allclose((points[0] - points[1]) / (2 * eps), jac[:3, col], atol=2e-3)


def test_gravity_torques_equal_the_weighted_com_jacobians(robot):
    sim, humanoid = robot
    rng = np.random.default_rng(5)
    spec = humanoid.spec
    base = np.array([0.0, 0.0, spec.hip_height + spec.torso_offset])
    q = rng.normal(0.0, 0.3, 24)
    humanoid.reset_configuration(base, q)
    state = humanoid.read_state()
    expected = np.zeros(24)
    for j in range(24):
        local = state.frame_rotation[j].T @ (state.link_com[j] - state.frame_position[j])
        lin, _ = sim.physics.calculateJacobian(
            humanoid.body, j, local.tolist(), q.tolist(), [0.0] * 24, [0.0] * 24
        )
        expected += np.array(lin)[2, 6:] * humanoid.link_masses[j] * 9.81
    np.testing.assert_allclose(humanoid.gravity_torques(state), expected, atol=1e-6)


def test_quaternion_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(20):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        rot = quaternion_to_matrix(quat)
        np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)
        back = np.array(matrix_to_quaternion(rot))
        assert min(np.abs(back - quat).max(), np.abs(back + quat).max()) < 1e-9


def test_spec_rejects_bad_robot():
    with pytest.raises(InvalidArgumentError, match="com_height"):
        HumanoidSpec.from_robot(76.0, 3.0)
    with pytest.raises(ValueError, match="mass"):
        HumanoidSpec.from_robot(-1.0, 0.9)


def test_render_and_close_are_safe():
    sim = Simulation()
    sim.add_ground()
    frame = sim.render(32, 24)
    assert frame.shape == (24, 32, 3) and frame.dtype == np.uint8
    with pytest.raises(InvalidArgumentError, match="already exists"):
        sim.add_ground()
    sim.close()
    sim.close()
    assert not sim.connected


def test_world_supports_every_contact():
    """Each scenario contact gets a surface: ground, a box top, a column or a plate."""
    import types

    from dcm_gym.contacts import Contact, Stance
    from dcm_gym.sim import build_world, ground_height

    low = Contact([0.5, -0.1, -0.05], np.eye(3), half_extents=(0.11, 0.05), name="low")
    high = Contact([0.0, 0.1, 0.2], np.eye(3), half_extents=(0.11, 0.05), name="high")
    wall = Contact.from_normal(
        [0.2, 0.4, 1.0], [0.0, -1.0, 0.0], half_extents=(0.05, 0.04), name="w", kind="hand"
    )
    scenario = types.SimpleNamespace(stances=[Stance([low, high, wall])], obstacles=[])
    assert ground_height(scenario) == pytest.approx(-0.05)
    sim = Simulation()
    try:
        build_world(sim, scenario)
        for contact in (low, high, wall):
            # a ray from 5 cm off the surface along -normal hits a static body at the surface
            start = np.asarray(contact.position) + 0.05 * np.asarray(contact.normal)
            end = np.asarray(contact.position) - 0.05 * np.asarray(contact.normal)
            hit = sim.physics.rayTest(start.tolist(), end.tolist())[0]
            assert hit[0] >= 0, contact.name
            np.testing.assert_allclose(hit[3], contact.position, atol=1e-3)
    finally:
        sim.close()


def test_a_hand_plate_has_a_5_cm_rim_trimmed_to_a_rail():
    """A free-standing hand support is a plate 5 cm wider than the hand on every side; a hand on
    a box rail gets a plate that ends where the rail's face ends (no wall that is not there).
    Truth: PyBullet's closest points of the built plates to points 1 mm under the contact."""
    import types

    from dcm_gym.contacts import Contact, Stance
    from dcm_gym.sim import build_world

    wall = Contact.from_normal(
        [0.2, 0.4, 1.0], [0.0, -1.0, 0.0], half_extents=(0.05, 0.04), name="w", kind="hand"
    )
    # a hand on the top of a 10 cm wide rail, tilted 0.2 rad about x: not the rail's top face
    tilt = np.array([0.0, np.sin(0.2), np.cos(0.2)])
    rail = {"type": "box", "center": [0.3, -0.35, 0.85], "half_extents": [0.2, 0.05, 0.05]}
    on_rail = Contact.from_normal(
        [0.3, -0.35, 0.9], tilt, half_extents=(0.05, 0.04), name="r", kind="hand"
    )
    scenario = types.SimpleNamespace(stances=[Stance([wall, on_rail])], obstacles=[rail])

    def hits(sim, contact, offset) -> bool:
        """Is the point 1 mm under the contact plane at a contact-frame offset in a plate?"""
        point = np.asarray(contact.position) + np.asarray(contact.rotation) @ offset
        point = point - 0.001 * np.asarray(contact.normal)
        probe = sim.physics.createCollisionShape(sim.physics.GEOM_SPHERE, radius=1e-4)
        plates = [body for name, body in sim.bodies.items() if name.startswith("support")]
        return any(
            c[8] < 0.0
            for body in plates
            for c in sim.physics.getClosestPoints(
                bodyA=-1,
                bodyB=body,
                distance=0.01,
                collisionShapeA=probe,
                collisionShapePositionA=point.tolist(),
            )
        )

    sim = Simulation()
    try:
        build_world(sim, scenario)
        for k, half in enumerate(wall.half_extents):
            for sign in (1.0, -1.0):
                axis = np.zeros(3)
                axis[k] = sign
                assert hits(sim, wall, (half + 0.048) * axis), (k, sign)
                assert not hits(sim, wall, (half + 0.052) * axis), (k, sign)
        # across the rail the plate ends at the rail's faces (5.1 cm from the rail's centre
        # line along the tilted hand), along it the 5 cm rim stays
        rotation = np.asarray(on_rail.rotation)
        across = int(np.argmax(np.abs(rotation[1, :2])))
        along = 1 - across
        for sign in (1.0, -1.0):
            axis = np.zeros(3)
            axis[across] = sign
            assert hits(sim, on_rail, 0.048 * axis), sign
            assert not hits(sim, on_rail, 0.056 * axis), sign
            axis = np.zeros(3)
            axis[along] = sign
            assert hits(sim, on_rail, (on_rail.half_extents[along] + 0.048) * axis), sign
            assert not hits(sim, on_rail, (on_rail.half_extents[along] + 0.052) * axis), sign
    finally:
        sim.close()
