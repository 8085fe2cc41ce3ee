"""The humanoid at runtime: loaded into PyBullet from its spec, read out and torque controlled.

:class:`Humanoid` loads the URDF of a :class:`~dcm_gym.sim.spec.HumanoidSpec` (written to a
temporary file) and gives the controller its measured :class:`HumanoidState`, the kinematics
it uses (Jacobians, gravity torques, computed from PyBullet's link frames; the joint frame of
every joint is its child link's URDF frame), torque commands and the pose resets of the start
state. The rotation helpers (quaternions, rotation errors, a fast cross product) live here too.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass

import numpy as np
import pybullet

from dcm_gym._linalg import cross
from dcm_gym._validation import positive_scalar
from dcm_gym.errors import InvalidArgumentError
from dcm_gym.sim.client import Simulation
from dcm_gym.sim.spec import JOINT_AXES, HumanoidSpec

__all__ = [
    "Humanoid",
    "HumanoidState",
    "quaternion_to_matrix",
    "cross",
    "matrix_to_quaternion",
    "rotation_error",
]


def quaternion_to_matrix(quaternion) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of PyBullet quaternions ``(x, y, z, w)`` (..., 4)."""
    q = np.asarray(quaternion, dtype=float)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, xw, yw, zw = x * y, x * z, y * z, x * w, y * w, z * w
    out[..., 0, 0] = 1 - 2 * (yy + zz)
    out[..., 0, 1] = 2 * (xy - zw)
    out[..., 0, 2] = 2 * (xz + yw)
    out[..., 1, 0] = 2 * (xy + zw)
    out[..., 1, 1] = 1 - 2 * (xx + zz)
    out[..., 1, 2] = 2 * (yz - xw)
    out[..., 2, 0] = 2 * (xz - yw)
    out[..., 2, 1] = 2 * (yz + xw)
    out[..., 2, 2] = 1 - 2 * (xx + yy)
    return out


@dataclass
class HumanoidState:
    """Measured state of the humanoid at one instant (world frame, SI units).

    Attributes:
        q: joint positions (24,), rad or m.
        qd: joint velocities (24,).
        base_position: torso CoM position (3,).
        base_rotation: torso rotation matrix (3, 3).
        base_angular_velocity: torso angular velocity (3,), rad/s.
        link_com: link CoM positions (24, 3).
        link_com_velocity: link CoM velocities (24, 3).
        frame_position: URDF link (joint) frame origins (24, 3).
        frame_rotation: URDF link frame rotations (24, 3, 3).
        link_angular_velocity: link angular velocities (24, 3).
        com: whole-body CoM (3,).
        com_velocity: whole-body CoM velocity (3,).
        joint_axes: world joint axes (24, 3).
    """

    q: np.ndarray
    qd: np.ndarray
    base_position: np.ndarray
    base_rotation: np.ndarray
    base_angular_velocity: np.ndarray
    link_com: np.ndarray
    link_com_velocity: np.ndarray
    frame_position: np.ndarray
    frame_rotation: np.ndarray
    link_angular_velocity: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    joint_axes: np.ndarray


class Humanoid:
    """The humanoid loaded into a :class:`Simulation`, torque controlled.

    Building it writes the URDF of ``spec`` to a temporary file, loads it, removes the file,
    disables the default velocity motors (``VELOCITY_CONTROL`` with zero force) and zeroes link
    damping so that the controller's torques are the only actuation.

    Args:
        sim: the simulation.
        spec: robot geometry (default :meth:`HumanoidSpec.from_robot`).
        end_friction: friction coefficient of the feet and hands.
        name: body name in ``sim.bodies``.
    """

    def __init__(
        self,
        sim: Simulation,
        spec: HumanoidSpec | None = None,
        end_friction: float = 1.0,
        name: str = "humanoid",
    ) -> None:
        self.sim = sim
        self.spec = spec if spec is not None else HumanoidSpec.from_robot()
        self.physics = sim.physics
        handle, path = tempfile.mkstemp(suffix=".urdf", prefix="dcm_gym_humanoid_")
        try:
            with os.fdopen(handle, "w") as stream:
                stream.write(self.spec.to_urdf())
            self.body = sim.load_urdf(name, path, [0.0, 0.0, self.spec.hip_height + 0.3])
        finally:
            os.unlink(path)
        self.n_joints = self.physics.getNumJoints(self.body)
        if self.n_joints != 6 * len(self.spec.limbs):
            raise InvalidArgumentError(f"humanoid: expected 24 joints, got {self.n_joints}")
        self.joint_indices = list(range(self.n_joints))
        self.limb_joints = {
            limb.name: np.arange(6 * k, 6 * k + 6) for k, limb in enumerate(self.spec.limbs)
        }
        self.limbs = {limb.name: limb for limb in self.spec.limbs}
        self.end_link = {name: int(idx[-1]) for name, idx in self.limb_joints.items()}
        self.joint_axes = np.array([JOINT_AXES[j % 6] for j in range(self.n_joints)])
        self.prismatic = np.array([j % 6 == 3 for j in range(self.n_joints)])
        self.link_masses = np.array(
            [self.physics.getDynamicsInfo(self.body, j)[0] for j in range(self.n_joints)]
        )
        self.base_mass = self.physics.getDynamicsInfo(self.body, -1)[0]
        self.total_mass = float(self.base_mass + self.link_masses.sum())
        self.torque_limits = np.concatenate(
            [np.asarray(limb.torque_limits) for limb in self.spec.limbs]
        )
        lows, highs = [], []
        for j in range(self.n_joints):
            info = self.physics.getJointInfo(self.body, j)
            lows.append(info[8])
            highs.append(info[9])
        self.joint_lower = np.array(lows)
        self.joint_upper = np.array(highs)
        for link in range(-1, self.n_joints):
            self.physics.changeDynamics(
                self.body, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0
            )
        for limb in self.spec.limbs:
            self.physics.changeDynamics(
                self.body,
                self.end_link[limb.name],
                lateralFriction=positive_scalar("end_friction", end_friction),
                spinningFriction=0.01,
                rollingFriction=0.0,
            )
        self.physics.setJointMotorControlArray(
            self.body,
            self.joint_indices,
            pybullet.VELOCITY_CONTROL,
            forces=[0.0] * self.n_joints,
        )

    def set_torso_mass(self, mass: float) -> None:
        """Change the simulated torso mass (kg, inertia scaled with it); the CoM follows it."""
        mass = positive_scalar("mass", mass)
        inertia = np.asarray(self.physics.getDynamicsInfo(self.body, -1)[2]) * (
            mass / self.base_mass
        )
        self.physics.changeDynamics(self.body, -1, mass=mass, localInertiaDiagonal=inertia.tolist())
        self.base_mass = float(self.physics.getDynamicsInfo(self.body, -1)[0])
        self.total_mass = float(self.base_mass + self.link_masses.sum())

    # ------------------------------------------------------------------ state
    def read_state(self) -> HumanoidState:
        """Read joint, link and base states and the whole-body CoM from PyBullet."""
        phys = self.physics
        joints = phys.getJointStates(self.body, self.joint_indices)
        q = np.array([s[0] for s in joints])
        qd = np.array([s[1] for s in joints])
        links = phys.getLinkStates(
            self.body, self.joint_indices, computeLinkVelocity=1, computeForwardKinematics=1
        )
        link_com = np.array([s[0] for s in links])
        frame_pos = np.array([s[4] for s in links])
        frame_rot = quaternion_to_matrix([s[5] for s in links])
        link_vel = np.array([s[6] for s in links])
        link_ang = np.array([s[7] for s in links])
        base_pos, base_quat = phys.getBasePositionAndOrientation(self.body)
        base_lin, base_ang = phys.getBaseVelocity(self.body)
        base_pos = np.asarray(base_pos)
        base_lin = np.asarray(base_lin)
        m = self.link_masses
        com = (self.base_mass * base_pos + m @ link_com) / self.total_mass
        com_vel = (self.base_mass * base_lin + m @ link_vel) / self.total_mass
        return HumanoidState(
            q=q,
            qd=qd,
            base_position=base_pos,
            base_rotation=quaternion_to_matrix(base_quat),
            base_angular_velocity=np.asarray(base_ang),
            link_com=link_com,
            link_com_velocity=link_vel,
            frame_position=frame_pos,
            frame_rotation=frame_rot,
            link_angular_velocity=link_ang,
            com=com,
            com_velocity=com_vel,
            joint_axes=np.einsum("kij,kj->ki", frame_rot, self.joint_axes),
        )

    def end_point_offset(self, limb: str) -> np.ndarray:
        """Contact-face centre of a limb's end box in its end link frame, m."""
        return np.array([0.0, 0.0, -self.limbs[limb].end_height])

    def end_pose(self, state: HumanoidState, limb: str) -> tuple[np.ndarray, np.ndarray]:
        """World position of the contact-face centre and the rotation of a limb's end box."""
        link = self.end_link[limb]
        rot = state.frame_rotation[link]
        return state.frame_position[link] + rot @ self.end_point_offset(limb), rot

    def end_velocity(self, state: HumanoidState, limb: str) -> tuple[np.ndarray, np.ndarray]:
        """Linear velocity of the contact-face centre and angular velocity of an end box."""
        link = self.end_link[limb]
        point, _ = self.end_pose(state, limb)
        omega = state.link_angular_velocity[link]
        return state.link_com_velocity[link] + cross(omega, point - state.link_com[link]), omega

    def limb_jacobian(self, state: HumanoidState, limb: str, point) -> np.ndarray:
        """Geometric Jacobian (6, 6) of a world point on the limb's end link w.r.t. its joints.

        Rows are ``[linear; angular]`` velocity in world axes; columns the limb's joints. The
        floating base does not enter: these are the joint columns of the full Jacobian.
        """
        idx = self.limb_joints[limb]
        axes = state.joint_axes[idx]
        origins = state.frame_position[idx]
        prism = self.prismatic[idx]
        lin = np.where(prism[:, None], axes, cross(axes, np.asarray(point) - origins))
        ang = np.where(prism[:, None], 0.0, axes)
        return np.vstack([lin.T, ang.T])

    def gravity_torques(self, state: HumanoidState) -> np.ndarray:
        """Joint torques (24,) that hold every limb against gravity relative to the torso.

        For joint j with world axis a_j at o_j and the mass m and CoM c of the links it carries,
        ``tau_j = a_j . ((c - o_j) x m g e_z)`` (revolute) or ``a_j . m g e_z`` (prismatic).
        """
        shape = (len(self.limb_joints), 6)
        masses = self.link_masses.reshape(shape)
        moments = (self.link_masses[:, None] * state.link_com).reshape(shape + (3,))
        sub_mass = np.cumsum(masses[:, ::-1], axis=1)[:, ::-1].reshape(-1)
        sub_moment = np.cumsum(moments[:, ::-1], axis=1)[:, ::-1].reshape(-1, 3)
        weight = sub_mass * self.sim.gravity
        # a . (r x (W e_z)) = W (a_x r_y - a_y r_x) with r = c - o = (moment - m o) / m
        rel = sub_moment - sub_mass[:, None] * state.frame_position
        axes = state.joint_axes
        revolute = self.sim.gravity * (axes[:, 0] * rel[:, 1] - axes[:, 1] * rel[:, 0])
        return np.where(self.prismatic, axes[:, 2] * weight, revolute)

    # ------------------------------------------------------------------ commands
    def apply_torques(self, tau) -> np.ndarray:
        """Clip to the effort limits, apply as TORQUE_CONTROL and return the clipped torques."""
        tau = np.clip(np.asarray(tau, dtype=float), -self.torque_limits, self.torque_limits)
        self.physics.setJointMotorControlArray(
            self.body, self.joint_indices, pybullet.TORQUE_CONTROL, forces=tau.tolist()
        )
        return tau

    def reset_configuration(self, base_position, q, base_rotation=None) -> None:
        """Set the base pose and joint positions with zero velocity (before a rollout only)."""
        quat = [0.0, 0.0, 0.0, 1.0]
        if base_rotation is not None:
            quat = matrix_to_quaternion(np.asarray(base_rotation))
        self.physics.resetBasePositionAndOrientation(self.body, list(base_position), quat)
        self.physics.resetBaseVelocity(self.body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        for j, value in enumerate(np.asarray(q, dtype=float)):
            self.physics.resetJointState(self.body, j, float(value), 0.0)

    def reset_velocity(self, base_linear, joint_velocities) -> None:
        """Set the torso's linear velocity and the joint velocities, keeping the positions.

        The torso does not rotate. For the initial state, before a rollout only.
        """
        self.physics.resetBaseVelocity(self.body, list(base_linear), [0.0, 0.0, 0.0])
        q = [s[0] for s in self.physics.getJointStates(self.body, self.joint_indices)]
        for j, (position, velocity) in enumerate(zip(q, joint_velocities, strict=True)):
            self.physics.resetJointState(self.body, j, float(position), float(velocity))

    def solve_limb_ik(
        self,
        limb: str,
        base_position,
        q,
        target_position,
        target_rotation,
        iterations: int = 60,
    ) -> np.ndarray:
        """Damped least-squares IK of one limb's end box (used to set up the initial pose).

        Args:
            limb: limb name.
            base_position: torso CoM position (torso upright), m.
            q: current joint vector (24,), updated copy returned.
            target_position: world contact-face centre target, m.
            target_rotation: world end-box rotation target (3, 3).
            iterations: Gauss-Newton iterations.

        Returns:
            The joint vector with the limb's joints solved (within joint limits).
        """
        q = np.array(q, dtype=float)
        idx = self.limb_joints[limb]
        target_position = np.asarray(target_position, dtype=float)
        target_rotation = np.asarray(target_rotation, dtype=float)
        for _ in range(iterations):
            self.reset_configuration(base_position, q)
            state = self.read_state()
            point, rot = self.end_pose(state, limb)
            err = np.concatenate([target_position - point, rotation_error(target_rotation, rot)])
            if np.linalg.norm(err) < 1e-7:
                break
            jac = self.limb_jacobian(state, limb, point)
            step = jac.T @ np.linalg.solve(jac @ jac.T + 1e-6 * np.eye(6), err)
            q[idx] = np.clip(q[idx] + step, self.joint_lower[idx], self.joint_upper[idx])
        return q


def rotation_error(target, current) -> np.ndarray:
    """Small-angle rotation vector (world axes) taking ``current`` to ``target``, rad."""
    delta = target @ current.T
    return 0.5 * np.array(
        [delta[2, 1] - delta[1, 2], delta[0, 2] - delta[2, 0], delta[1, 0] - delta[0, 1]]
    )


def matrix_to_quaternion(rot: np.ndarray) -> list[float]:
    """PyBullet quaternion ``(x, y, z, w)`` of a rotation matrix (3, 3)."""
    trace = np.trace(rot)
    if trace > 0:
        s = 0.5 / np.sqrt(trace + 1.0)
        w = 0.25 / s
        x = (rot[2, 1] - rot[1, 2]) * s
        y = (rot[0, 2] - rot[2, 0]) * s
        z = (rot[1, 0] - rot[0, 1]) * s
    else:
        i = int(np.argmax(np.diag(rot)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + rot[i, i] - rot[j, j] - rot[k, k])
        v = np.zeros(3)
        v[i] = 0.25 * s
        v[j] = (rot[j, i] + rot[i, j]) / s
        v[k] = (rot[k, i] + rot[i, k]) / s
        w = (rot[k, j] - rot[j, k]) / s
        x, y, z = v
    quat = np.array([x, y, z, w])
    return (quat / np.linalg.norm(quat)).tolist()
