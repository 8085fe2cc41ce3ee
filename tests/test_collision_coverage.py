"""The humanoid's collision bodies cover its links: no part of the robot is left without geometry.

Truth independent of the collision shapes: the limb segments come from a forward kinematics
written here from the spec's numbers (attachment point, segment lengths, joint axes, telescope
extension); whether a point is inside a link's geometry is asked of PyBullet itself
(``getClosestPoints`` of a 0.1 mm sphere probe against that one link), the collision detection
that produces the rollouts' contact forces. Every link is checked at its joint limits.
"""

from __future__ import annotations

import itertools
import os
import tempfile

import numpy as np
import pytest

pybullet = pytest.importorskip("pybullet")

from pybullet_utils.bullet_client import BulletClient  # noqa: E402

from dcm_gym.sim.spec import LIMB_NAMES, HumanoidSpec  # noqa: E402

#: Radius of the point probe, m.
PROBE = 1e-4
#: A surface point may lie this far outside a shape (PyBullet's collision margins), m.
TOLERANCE = 1e-3
#: Share of a segment's radius at which its surface is sampled (inside the visual cylinder).
SURFACE = 0.95


def _rotation(axis: str, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _kinematics(limb, q):
    """Proximal joint, distal joint and end-box rotation of a limb (torso at the origin).

    The chain as the spec describes it: a spherical joint (yaw z, roll x, pitch y) at
    ``attach``, the segment along -z of the pitch frame, ``upper_length + extension +
    lower_length`` long, then distal pitch (y) and roll (x).
    """
    proximal = np.asarray(limb.attach, dtype=float)
    rot = _rotation("z", q[0]) @ _rotation("x", q[1]) @ _rotation("y", q[2])
    length = limb.upper_length + q[3] + limb.lower_length
    distal = proximal - length * rot[:, 2]
    end = rot @ _rotation("y", q[4]) @ _rotation("x", q[5])
    return proximal, distal, end


def _ring(axis: np.ndarray, radius: float) -> np.ndarray:
    """6 points at ``radius`` around a unit axis (offsets, (6, 3))."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    angles = np.linspace(0.0, 2.0 * np.pi, 6, endpoint=False)
    return radius * (np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v)


def _segment_points(start, stop, radius: float, step: float = 0.01) -> np.ndarray:
    """Points of the solid cylinder from start to stop: its axis and its surface (k, 3)."""
    start, stop = np.asarray(start, dtype=float), np.asarray(stop, dtype=float)
    length = float(np.linalg.norm(stop - start))
    if length < 1e-9:
        return start[None, :]
    axis = (stop - start) / length
    shares = np.linspace(0.0, 1.0, max(int(np.ceil(length / step)), 1) + 1)
    centres = start + shares[:, None] * (stop - start)
    ring = _ring(axis, SURFACE * radius)
    return np.vstack([centres, (centres[:, None, :] + ring[None, :, :]).reshape(-1, 3)])


class Robot:
    """The spec's URDF loaded in a DIRECT PyBullet, its base at the origin (never stepped)."""

    def __init__(self, spec: HumanoidSpec) -> None:
        self.spec = spec
        self.client = BulletClient(connection_mode=pybullet.DIRECT)
        handle, path = tempfile.mkstemp(suffix=".urdf")
        try:
            with os.fdopen(handle, "w") as stream:
                stream.write(spec.to_urdf())
            self.body = self.client.loadURDF(
                path, [0, 0, 0], flags=pybullet.URDF_USE_INERTIA_FROM_FILE
            )
        finally:
            os.unlink(path)
        self.probe = self.client.createCollisionShape(pybullet.GEOM_SPHERE, radius=PROBE)
        self.links = {
            self.client.getJointInfo(self.body, j)[12].decode(): j
            for j in range(self.client.getNumJoints(self.body))
        }
        self.links["torso"] = -1

    def pose(self, limb_index: int, q) -> None:
        for k, value in enumerate(q):
            self.client.resetJointState(self.body, 6 * limb_index + k, float(value))

    def uncovered(self, link: str, points: np.ndarray) -> np.ndarray:
        """The points (k, 3) that lie outside every collision shape of one link."""
        index = self.links[link]
        out = []
        for point in points:
            found = self.client.getClosestPoints(
                bodyA=-1,
                bodyB=self.body,
                distance=0.05,
                linkIndexB=index,
                collisionShapeA=self.probe,
                collisionShapePositionA=list(point),
            )
            distance = min((c[8] for c in found), default=np.inf) + PROBE
            if distance > TOLERANCE:
                out.append(point)
        return np.array(out).reshape(-1, 3)

    def close(self) -> None:
        self.client.disconnect()


@pytest.fixture(scope="module", params=[(76.0, 0.9), (55.0, 0.7)], ids=["toro", "small"])
def robot(request):
    out = Robot(HumanoidSpec.from_robot(*request.param))
    yield out
    out.close()


def _poses(robot: Robot, limb_index: int):
    """Joint vectors of one limb: every extension limit and 0, with proximal and distal limits."""
    joints = range(6 * limb_index, 6 * limb_index + 6)
    limits = [robot.client.getJointInfo(robot.body, j)[8:10] for j in joints]
    for extension in (limits[3][0], 0.0, limits[3][1]):
        for k, (pitch, roll) in enumerate(
            itertools.product((limits[2][0], limits[2][1]), (limits[1][0], limits[1][1]))
        ):
            distal = (limits[4][k % 2], limits[5][k // 2])
            yield (limits[0][k % 2], roll, pitch, extension, *distal)
        yield (0.0, 0.0, 0.0, extension, 0.0, 0.0)


def test_the_pose_of_the_kinematics_here_is_pybullets(robot):
    """The hand-written kinematics agree with PyBullet's link frames (else the test is moot)."""
    for index in range(len(LIMB_NAMES)):
        limb = robot.spec.limbs[index]
        for q in _poses(robot, index):
            robot.pose(index, q)
            proximal, distal, end = _kinematics(limb, q)
            states = robot.client.getLinkStates(robot.body, [6 * index + 2, 6 * index + 5])
            np.testing.assert_allclose(states[0][4], proximal, atol=1e-6)
            np.testing.assert_allclose(states[1][4], distal, atol=1e-6)
            rot = np.array(robot.client.getMatrixFromQuaternion(states[1][5])).reshape(3, 3)
            np.testing.assert_allclose(rot, end, atol=1e-6)


@pytest.mark.parametrize("index", range(len(LIMB_NAMES)), ids=LIMB_NAMES)
def test_every_limb_link_covers_its_segment_at_its_joint_limits(robot, index):
    """Upper and lower segments (the telescope at every extension), wrist or ankle, end box.

    The upper link's capsule covers the segment from the proximal joint to where the upper
    segment ends (or to the distal joint when the telescope is shorter); the lower link's
    covers the rest of the proximal-to-distal segment, the gap an extension opens included;
    the end link covers the distal joint to its box and the box.
    """
    limb = robot.spec.limbs[index]
    upper_radius, lower_radius = (0.05, 0.04) if limb.kind == "foot" else (0.035, 0.028)
    hx, hy, hz = limb.end_half_extents
    corners = np.array(list(itertools.product((-hx, hx), (-hy, hy), (0.0, 2 * hz))))
    missing = []
    for q in _poses(robot, index):
        robot.pose(index, q)
        proximal, distal, end = _kinematics(limb, q)
        length = float(np.linalg.norm(distal - proximal))
        axis = (distal - proximal) / length
        split = proximal + min(limb.upper_length, length) * axis
        start = proximal + min(limb.upper_length + min(q[3], 0.0), length) * axis
        box_top = distal - (limb.end_height - 2 * hz) * end[:, 2]
        sole = distal - limb.end_height * end[:, 2]
        parts = {
            f"{limb.name}_pitch_link": _segment_points(proximal, split, upper_radius),
            f"{limb.name}_extend_link": _segment_points(start, distal, lower_radius),
            f"{limb.name}_distal_roll_link": np.vstack(
                [
                    _segment_points(distal, box_top, 0.0),
                    sole + (SURFACE * corners) @ end.T,
                ]
            ),
        }
        for link, points in parts.items():
            left = robot.uncovered(link, points)
            if len(left):
                missing.append((link, np.round(q, 2).tolist(), len(left), len(points)))
    assert not missing, f"points without collision geometry (link, q, uncovered, of): {missing}"


def test_torso_collision_box_is_its_inertial_box(robot):
    """PyBullet's torso collision box has the half extents its inertia (a solid box) implies."""
    client, body = robot.client, robot.body
    mass, _, inertia = client.getDynamicsInfo(body, -1)[:3]
    ixx, iyy, izz = inertia
    # I_xx = m (hy^2 + hz^2) / 3, ... solved for the half extents
    implied = np.sqrt(
        3.0 / (2.0 * mass) * np.array([iyy + izz - ixx, ixx + izz - iyy, ixx + iyy - izz])
    )
    boxes = [s for s in client.getCollisionShapeData(body, -1) if s[2] == pybullet.GEOM_BOX]
    assert len(boxes) == 1
    np.testing.assert_allclose(0.5 * np.asarray(boxes[0][3]), implied, rtol=1e-5)
    np.testing.assert_allclose(boxes[0][5], [0.0, 0.0, 0.0], atol=1e-6)
    # the planner's torso clearance checks the same box
    np.testing.assert_allclose(robot.spec.torso_boxes()[0][1], implied, rtol=1e-5)


def test_the_swing_planner_probes_the_body_that_collides():
    """The limb planner's probes (its model of a swinging limb) cover the segment with the
    simulated body's radii: from the distal joint to a quarter of the upper segment short of
    the proximal joint, at every extension limit."""
    from dcm_gym.sim import Humanoid, Simulation
    from dcm_gym.sim.limbs import LimbPlanner

    spec = HumanoidSpec.from_robot(76.0, 0.9)
    sim = Simulation()
    try:
        humanoid = Humanoid(sim, spec)
        planner = LimbPlanner(sim, humanoid)
        physics = sim.physics
        probe = physics.createCollisionShape(pybullet.GEOM_SPHERE, radius=PROBE)
        missing = []
        for index, limb in enumerate(spec.limbs):
            upper_radius, lower_radius = (0.05, 0.04) if limb.kind == "foot" else (0.035, 0.028)
            lo, hi = limb.extension_range
            for extension, pitch in itertools.product((lo, 0.0, hi), (-0.6, 0.4)):
                q = np.zeros(24)
                q[6 * index + 2], q[6 * index + 3] = pitch, extension
                humanoid.reset_configuration([0.0, 0.0, 2.0], q)
                state = humanoid.read_state()
                point, rotation = humanoid.end_pose(state, limb.name)
                proximal, distal, _ = _kinematics(limb, q[6 * index : 6 * index + 6])
                proximal, distal = proximal + [0, 0, 2.0], distal + [0, 0, 2.0]
                length = float(np.linalg.norm(distal - proximal))
                axis = (proximal - distal) / length
                split = max(length - limb.upper_length, 0.0)
                top = max(length - 0.25 * limb.upper_length, 0.0)
                points = np.vstack(
                    [
                        _segment_points(distal, distal + split * axis, lower_radius),
                        _segment_points(distal + split * axis, distal + top * axis, upper_radius),
                    ]
                )
                bodies = [
                    physics.createMultiBody(0.0, shape, -1, list(position), list(quat))
                    for shape, position, quat in planner.probes(
                        limb.name, point, rotation, state.frame_position[6 * index]
                    )[1:]  # the segment probes (the end box is the end box)
                ]
                for p in points:
                    best = min(
                        (
                            c[8]
                            for body in bodies
                            for c in physics.getClosestPoints(
                                bodyA=-1,
                                bodyB=body,
                                distance=0.05,
                                collisionShapeA=probe,
                                collisionShapePositionA=list(p),
                            )
                        ),
                        default=np.inf,
                    )
                    if best + PROBE > TOLERANCE:
                        missing.append((limb.name, extension, pitch, np.round(p, 3).tolist()))
                for body in bodies:
                    physics.removeBody(body)
    finally:
        sim.close()
    assert not missing, f"{len(missing)} segment points outside the planner's probes: {missing[:5]}"
