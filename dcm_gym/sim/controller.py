"""Whole-body torque controller: DCM tracking, wrench QP (34) distribution, limb tasks.

Each control step:

1. DCM tracking law (Englsberger et al.): with the measured CoM x and DCM ``xi = x + b xdot``
   (eq. (1)) and the reference ``xi_ref``, ``xidot_ref``, command the VRP
   ``v_cmd = xi - b (xidot_ref - k (xi - xi_ref))`` (eq. (3)) so that
   ``xidot = xidot_ref - k (xi - xi_ref)``; the desired CoM force is
   ``f = m (x - v_cmd) / b^2 - m g`` (eq. (2), NOTES.md); the desired moment about the CoM is a
   bounded torso-orientation PD.
2. The wrench QP (34) of :class:`~dcm_gym.contacts.WrenchFeasibility` (piqp) distributes the
   desired CoM wrench over the active contacts, using contact rectangles shrunk to
   ``support_scale`` and friction reduced to ``friction_scale`` so that the commanded centre of
   pressure and forces keep a margin from the real cones. Around lift-off and touch-down the
   distributions of the two neighbouring stances are blended so that contact forces change
   continuously.
3. Joint torques: ``tau = g(q) - sum_c J_c^T w_c`` for limbs in contact (``g`` holds the limbs
   against gravity relative to the torso, ``J_c`` the limb Jacobian at the contact), plus a
   small spring holding each contact limb on its contact (its reaction is removed from the QP's
   target wrench); task-space PD along a smooth (minimum-jerk, raised) path for swinging limbs;
   joint-space posture PD for free limbs; light joint damping. Torques are clipped to the
   joint limits.

No force is applied to the robot except through its joint torques; every contact force comes
from PyBullet's contact solver.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dcm_gym.contacts import Contact, Stance, WrenchFeasibility, contact_wrench_generators
from dcm_gym.errors import SolverError
from dcm_gym.sim.humanoid import Humanoid, HumanoidState, cross, rotation_error
from dcm_gym.sim.schedule import LimbSchedule, SwingPlan

__all__ = ["ControllerGains", "WholeBodyController", "ControlOutput", "swing_point"]


@dataclass(frozen=True)
class ControllerGains:
    """Gains of :class:`WholeBodyController` (SI units).

    Attributes:
        dcm_gain: DCM convergence rate k, 1/s.
        torso_stiffness: torso orientation stiffness, N m/rad.
        torso_damping: torso angular damping, N m s/rad.
        max_torso_moment: bound on the norm of the torso PD moment, N m.
        swing_stiffness: swing end-point stiffness, N/m.
        swing_damping: swing end-point damping, N s/m.
        swing_rot_stiffness: swing end orientation stiffness, N m/rad.
        swing_rot_damping: swing end angular damping, N m s/rad.
        posture_stiffness: joint posture stiffness of free limbs, N m/rad (N/m for extension).
        posture_damping: joint posture damping of free limbs.
        joint_damping: damping on every joint, N m s/rad.
        blend_time: duration of the force blend at lift-off and touch-down, s.
        swing_height: default swing apex above the higher end of the path, m.
        obstacle_clearance: extra apex height above obstacles near the path, m.
        press_depth: the swing target lies this far below the contact surface, m.
        support_scale: the controller's QP uses contact rectangles shrunk by this factor (the
            commanded centre of pressure keeps away from the edges of the real feet).
        friction_scale: the controller's QP uses the friction coefficients times this factor.
        hold_stiffness: stiffness keeping a limb in contact at its contact point, N/m (a
            limb with a small commanded wrench would otherwise drift off, e.g. a hand on a wall).
        hold_damping: damping of that hold, N s/m.
        hold_depth: the hold target lies this far inside the surface (a preload of about
            ``hold_stiffness * hold_depth``), m.
    """

    dcm_gain: float = 4.0
    torso_stiffness: float = 800.0
    torso_damping: float = 100.0
    max_torso_moment: float = 100.0
    swing_stiffness: float = 3000.0
    swing_damping: float = 90.0
    swing_rot_stiffness: float = 60.0
    swing_rot_damping: float = 1.5
    posture_stiffness: float = 40.0
    posture_damping: float = 2.0
    joint_damping: float = 0.5
    blend_time: float = 0.1
    swing_height: float = 0.07
    obstacle_clearance: float = 0.06
    press_depth: float = 0.004
    support_scale: float = 0.75
    friction_scale: float = 0.8
    hold_stiffness: float = 800.0
    hold_damping: float = 25.0
    hold_depth: float = 0.01


@dataclass
class ControlOutput:
    """What one control step commanded (world frame, SI units).

    Attributes:
        torques: applied (clipped) joint torques (24,).
        wrench: desired CoM wrench ``[f; tau]`` (6,) about the measured CoM.
        residual_norm: norm of the QP residual (35), N.
        limb_wrenches: limb -> commanded contact wrench (6,) in world axes at the contact point.
        commanded_vrp: the commanded VRP v_cmd (3,).
    """

    torques: np.ndarray
    wrench: np.ndarray
    residual_norm: float
    limb_wrenches: dict = field(default_factory=dict)
    commanded_vrp: np.ndarray | None = None


#: Per-joint scale of the posture gains (proximal 3, extension, distal 2): the distal joints
#: carry only the light end box.
_POSTURE_SCALE = np.array([1.0, 1.0, 1.0, 1.0, 0.1, 0.1])


def _smooth5(u):
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


def swing_point(swing_from, swing_to, height: float, tau: float, rise: float = 0.3) -> np.ndarray:
    """Point of a raised minimum-jerk swing path at normalized time ``tau`` in [0, 1].

    The end first rises (to ``height`` above the higher end point within the first ``rise``
    share of the swing), moves across between ``rise - 0.05`` and ``1.05 - rise`` (never
    earlier than 5 % or later than 95 %), and descends over the last ``rise`` share; every
    component has zero velocity and acceleration at both ends.

    Args:
        swing_from: start point (3,), m.
        swing_to: end point (3,), m.
        height: apex above ``max(z_from, z_to)``, m.
        tau: normalized time.
        rise: share of the swing spent rising (and descending), in (0.1, 0.5).

    Returns:
        The point (3,), m.
    """
    p0 = np.asarray(swing_from, dtype=float)
    p1 = np.asarray(swing_to, dtype=float)
    begin = max(rise - 0.05, 0.05)
    across = _smooth5((tau - begin) / (1.0 - 2.0 * begin))
    up = _smooth5(tau / rise)
    down = _smooth5((1.0 - tau) / rise)
    top = max(p0[2], p1[2]) + height
    point = p0 + across * (p1 - p0)
    point[2] = p0[2] + up * (top - p0[2]) if tau < 0.5 else p1[2] + down * (top - p1[2])
    return point


def _rodrigues(axis_angle: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(axis_angle))
    if angle < 1e-12:
        return np.eye(3)
    k = axis_angle / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def _log_rotation(rot: np.ndarray) -> np.ndarray:
    cos = np.clip(0.5 * (np.trace(rot) - 1.0), -1.0, 1.0)
    angle = float(np.arccos(cos))
    vee = np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    if angle < 1e-9:
        return 0.5 * vee
    return angle / (2.0 * np.sin(angle)) * vee


class WholeBodyController:
    """Torque controller tracking a DCM/CoM reference on the :class:`Humanoid`.

    Args:
        humanoid: the robot.
        schedule: the limb contact schedule.
        feasibility: wrench QP (34) provider (its robot gives m, g and b).
        gains: controller gains.
        obstacles: scenario obstacle dicts (``type`` hemisphere/sphere/box) that swing paths
            must clear.
    """

    def __init__(
        self,
        humanoid: Humanoid,
        schedule: LimbSchedule,
        feasibility: WrenchFeasibility,
        gains: ControllerGains | None = None,
        obstacles=(),
    ) -> None:
        self.humanoid = humanoid
        self.schedule = schedule
        self.feasibility = feasibility
        self.gains = gains if gains is not None else ControllerGains()
        robot = feasibility.robot
        self.mass = robot.mass
        self.b = robot.b
        self.gravity = robot.gravity_vector
        self.obstacles = list(obstacles)
        self._swing_start: dict[tuple[str, float], tuple[np.ndarray, np.ndarray]] = {}
        self._posture: dict[str, np.ndarray] = {}
        self._swing_height: dict[tuple[str, float], float] = {}
        self.torso_rotation = np.eye(3)
        self._generators: dict[bytes, tuple] = {}
        # content keys of the schedule's stances and contacts, computed once
        self._stance_keys = [stance.key for stance in schedule.stances]
        self._segment_keys = [frozenset(c.key for c in stance) for stance in schedule.stances]
        self._contact_keys = {id(c): c.key for stance in schedule.stances for c in stance}

    # ------------------------------------------------------------------ wrench
    def desired_wrench(
        self, state: HumanoidState, xi_ref, xi_dot_ref
    ) -> tuple[np.ndarray, np.ndarray]:
        """DCM tracking force and torso PD moment about the CoM (6,), and the commanded VRP."""
        g = self.gains
        xi = state.com + self.b * state.com_velocity
        v_cmd = xi - self.b * (xi_dot_ref - g.dcm_gain * (xi - xi_ref))
        force = self.mass * (state.com - v_cmd) / self.b**2 - self.mass * self.gravity
        err = rotation_error(self.torso_rotation, state.base_rotation)
        moment = g.torso_stiffness * err - g.torso_damping * state.base_angular_velocity
        size = float(np.linalg.norm(moment))
        if size > g.max_torso_moment:
            moment *= g.max_torso_moment / size
        return np.concatenate([force, moment]), v_cmd

    def _distribute(
        self, com, stance: Stance, wrench, stance_key: bytes | None = None
    ) -> tuple[dict[bytes, np.ndarray], float]:
        """Contact key -> world wrench (6,) at the contact point, and the residual norm."""
        stance_key = stance.key if stance_key is None else stance_key
        cached = self._generators.get(stance_key)
        if cached is None:
            margin = self._control_stance(stance)
            qp = self.feasibility.qp(margin)
            gens, start = [], 0
            for original, contact in zip(stance, margin, strict=True):
                gen = contact_wrench_generators(contact)
                rot = np.asarray(contact.rotation)
                world = np.vstack([rot @ gen[:3], rot @ gen[3:]])
                gens.append((original.key, world, slice(start, start + gen.shape[1])))
                start += gen.shape[1]
            cached = (qp, gens)
            self._generators[stance_key] = cached
        qp, gens = cached
        try:
            solution = qp.solve(np.asarray(com, dtype=float), np.asarray(wrench, dtype=float))
        except SolverError:
            return {key: np.zeros(6) for key, _, _ in gens}, float(np.linalg.norm(wrench))
        out = {key: world @ solution.coefficients[cols] for key, world, cols in gens}
        residual = solution.residual.copy()
        residual[3:] /= self.feasibility.torque_scale
        return out, float(np.linalg.norm(residual))

    def _control_stance(self, stance: Stance) -> Stance:
        """The stance with shrunk rectangles and reduced friction used by the controller."""
        g = self.gains
        contacts = []
        for c in stance:
            half = None if c.half_extents is None else g.support_scale * np.asarray(c.half_extents)
            contacts.append(
                Contact(
                    c.position,
                    c.rotation,
                    half_extents=half,
                    friction=g.friction_scale * c.friction,
                    max_normal_force=c.max_normal_force,
                    name=c.name,
                    kind=c.kind,
                )
            )
        return Stance(contacts)

    def contact_wrenches(self, t: float, com, wrench) -> tuple[dict[bytes, np.ndarray], float]:
        """Distributed contact wrenches at time t, blended across stance changes."""
        sched = self.schedule
        k = sched.segment_index(t)
        blend = self.gains.blend_time
        current, residual = self._distribute(com, sched.stances[k], wrench, self._stance_keys[k])
        keys = self._segment_keys[k]
        alpha, other = None, None
        if k + 1 < len(sched.stances) and t > sched.ends[k] - blend:
            if self._segment_keys[k + 1] < keys:  # contacts about to break: unload them
                alpha = (t - (sched.ends[k] - blend)) / blend
                other = k + 1
        if other is None and k > 0 and t < sched.starts[k] + blend:
            if self._segment_keys[k - 1] < keys:  # contacts just made: load them gradually
                alpha = 1.0 - (t - sched.starts[k]) / blend
                other = k - 1
        if other is None:
            return current, residual
        alpha = float(np.clip(alpha, 0.0, 1.0))
        second, residual2 = self._distribute(
            com, sched.stances[other], wrench, self._stance_keys[other]
        )
        mixed = {}
        for key, value in current.items():
            mixed[key] = (1.0 - alpha) * value + alpha * second.get(key, np.zeros(6))
        return mixed, (1.0 - alpha) * residual + alpha * residual2

    # ------------------------------------------------------------------ limbs
    def _swing_height_for(self, swing: SwingPlan, p0: np.ndarray, p1: np.ndarray) -> float:
        """Swing apex: the default, or enough to clear the obstacles the end box passes over.

        An obstacle counts when the horizontal footprint of the path (the segment widened by
        the end box's half size and 2 cm) meets the obstacle's footprint; obstacles more than
        0.5 m above the path (walls) are left to the planner.
        """
        g = self.gains
        height = g.swing_height
        half = float(np.max(self.humanoid.limbs[swing.limb].end_half_extents[:2])) + 0.02
        base = max(p0[2], p1[2])
        path = p0[:2] + np.linspace(0.0, 1.0, 41)[:, None] * (p1[:2] - p0[:2])
        for obstacle in self.obstacles:
            top, distance = _obstacle_clearance(obstacle, path)
            if top is None or top - base > 0.5 or top <= base:
                continue
            if distance < half:
                height = max(height, top - base + g.obstacle_clearance)
        return height

    def _swing_task(self, state, limb: str, swing: SwingPlan, t: float) -> np.ndarray:
        """Task-space PD torques of a limb moving along its swing path."""
        g = self.gains
        hum = self.humanoid
        key = (limb, swing.start)
        point, rot = hum.end_pose(state, limb)
        if key not in self._swing_start:
            if swing.origin is not None:
                start = (np.asarray(swing.origin.position), np.asarray(swing.origin.rotation))
            else:
                start = (point.copy(), rot.copy())
            self._swing_start[key] = start
            target = np.asarray(swing.target.position) - g.press_depth * swing.target.normal
            offset = start[0] - target
            normal = np.asarray(swing.target.normal)
            lateral = offset - (offset @ normal) * normal
            if swing.origin is None and offset @ normal > 0.02 and np.linalg.norm(lateral) < 0.05:
                self._swing_height[key] = 0.0  # hovering above the target: straight approach
            else:
                self._swing_height[key] = self._swing_height_for(swing, start[0], target)
        p0, r0 = self._swing_start[key]
        target = np.asarray(swing.target.position) - g.press_depth * swing.target.normal
        r1 = np.asarray(swing.target.rotation)
        span = max(swing.end - swing.start, 1e-6)
        height = self._swing_height[key]
        dt = 1e-3
        tau0 = np.clip((t - swing.start) / span, 0.0, 1.0)
        tau1 = np.clip((t + dt - swing.start) / span, 0.0, 1.0)
        if height == 0.0:
            p_des = p0 + _smooth5(tau0) * (target - p0)
            p_next = p0 + _smooth5(tau1) * (target - p0)
        else:
            rise = 0.3 if height > g.swing_height + 1e-9 else 0.15
            p_des = swing_point(p0, target, height, tau0, rise)
            p_next = swing_point(p0, target, height, tau1, rise)
        v_des = (p_next - p_des) / dt
        rel = _log_rotation(r0.T @ r1)
        r_des = r0 @ _rodrigues(_smooth5(tau0) * rel)
        vel, omega = hum.end_velocity(state, limb)
        force = g.swing_stiffness * (p_des - point) + g.swing_damping * (v_des - vel)
        moment = g.swing_rot_stiffness * rotation_error(r_des, rot) - g.swing_rot_damping * omega
        jac = hum.limb_jacobian(state, limb, point)
        return jac.T @ np.concatenate([force, moment])

    def _posture_task(self, state, limb: str) -> np.ndarray:
        """Joint-space PD of a free limb to the joint positions it had when it became free."""
        g = self.gains
        idx = self.humanoid.limb_joints[limb]
        if limb not in self._posture:
            self._posture[limb] = state.q[idx].copy()
        return (
            g.posture_stiffness * (self._posture[limb] - state.q[idx])
            - g.posture_damping * (state.qd[idx])
        )

    # ------------------------------------------------------------------ step
    def compute(self, t: float, state: HumanoidState, xi_ref, xi_dot_ref) -> ControlOutput:
        """Joint torques for time t (s) given the measured state and the DCM reference."""
        hum = self.humanoid
        g = self.gains
        wrench, v_cmd = self.desired_wrench(state, xi_ref, xi_dot_ref)
        holding = self.schedule.contacts_at(t)
        # contact holds: small springs keeping limbs on their contacts; the environment's
        # reaction to them is taken out of the wrench the QP distributes
        holds = {}
        reaction = np.zeros(6)
        for limb, contact in holding.items():
            point, _ = hum.end_pose(state, limb)
            vel, _ = hum.end_velocity(state, limb)
            target = np.asarray(contact.position) - g.hold_depth * np.asarray(contact.normal)
            hold = g.hold_stiffness * (target - point) - g.hold_damping * vel
            holds[limb] = (point, hold)
            reaction[:3] -= hold
            reaction[3:] -= cross(point - state.com, hold)
        by_key, residual = self.contact_wrenches(t, state.com, wrench - reaction)
        tau = hum.gravity_torques(state) - g.joint_damping * state.qd
        limb_wrenches = {}
        for limb in hum.limbs:
            idx = hum.limb_joints[limb]
            contact: Contact | None = holding.get(limb)
            if contact is not None:
                self._posture.pop(limb, None)
                key = self._contact_keys.get(id(contact)) or contact.key
                w = by_key.get(key, np.zeros(6))
                point, hold = holds[limb]
                moment = w[3:] + cross(np.asarray(contact.position) - point, w[:3])
                jac = hum.limb_jacobian(state, limb, point)
                tau[idx] -= jac.T @ np.concatenate([w[:3] - hold, moment])
                limb_wrenches[limb] = w
                continue
            swing = self.schedule.swing_at(limb, t)
            if swing is not None:
                self._posture.pop(limb, None)
                tau[idx] += self._swing_task(state, limb, swing, t)
            else:
                tau[idx] += self._posture_task(state, limb)
        applied = hum.apply_torques(tau)
        return ControlOutput(
            torques=applied,
            wrench=wrench,
            residual_norm=residual,
            limb_wrenches=limb_wrenches,
            commanded_vrp=v_cmd,
        )


def _obstacle_clearance(obstacle, path: np.ndarray) -> tuple[float | None, float]:
    """Top height (m) of an obstacle dict and its horizontal distance to a path (k, 2), m."""
    kind = str(obstacle.get("type", "")).lower()
    centre = np.asarray(obstacle.get("center", (0.0, 0.0, 0.0)), dtype=float)
    if kind in ("hemisphere", "sphere"):
        radius = float(obstacle["radius"])
        gap = np.linalg.norm(path - centre[:2], axis=1) - radius
        return centre[2] + radius, float(max(gap.min(), 0.0))
    if kind == "box":
        half = np.asarray(obstacle["half_extents"], dtype=float)
        outside = np.maximum(np.abs(path - centre[:2]) - half[:2], 0.0)
        return centre[2] + half[2], float(np.linalg.norm(outside, axis=1).min())
    return None, np.inf
