"""Whole-body torque controller: DCM tracking, wrench QP (34) distribution, limb tasks.

Each control step:

1. DCM tracking law (Englsberger et al.): with the measured CoM x and DCM ``xi = x + b xdot``
   (eq. (1)) and the reference ``xi_ref``, ``xidot_ref``, command the VRP
   ``v_cmd = xi - b (xidot_ref - k e - k_i int(e))`` with ``e = xi - xi_ref`` (eq. (3) plus
   integral action) so that ``xidot = xidot_ref - k e - k_i int(e)``; the desired CoM force is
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
   target wrench); task-space PD along the collision-free path that
   :class:`~dcm_gym.sim.limbs.LimbPlanner` plans for each swinging limb;
   joint-space posture PD for free limbs; light joint damping. A swinging limb's joints are
   also pushed off their limits in the null space of its Jacobian (which a limb near the
   proximal joint's gimbal lock moves along). Torques are clipped to the joint limits.

No force is applied to the robot except through its joint torques; every contact force comes
from PyBullet's contact solver.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dcm_gym.contacts import Contact, Stance, WrenchFeasibility, contact_wrench_generators
from dcm_gym.errors import InvalidArgumentError, SolverError
from dcm_gym.sim.humanoid import Humanoid, HumanoidState, cross, rotation_error
from dcm_gym.sim.limbs import LimbPath, LimbPlanner
from dcm_gym.sim.schedule import LimbSchedule, SwingPlan

__all__ = ["ControllerGains", "WholeBodyController", "ControlOutput"]


@dataclass(frozen=True)
class ControllerGains:
    """Gains of :class:`WholeBodyController` (SI units).

    Attributes:
        dcm_gain: DCM convergence rate k, 1/s.
        dcm_integral_gain: integral gain k_i of the DCM law, 1/s^2 (0: proportional only).
        max_integral_rate: bound on the integral's correction ``|k_i int(e)|`` of the DCM
            velocity, m/s (anti-windup).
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
        press_depth: the swing target lies this far below the contact surface, m.
        replan_error: a swinging limb further than this from its path gets a new path from
            where it is, m.
        retreat_distance: a limb that releases its last contact moves this far off the
            surface along its normal, m.
        retreat_time: duration of that retreat after the release, s.
        swing_feedforward: share of the path's acceleration times the limb mass added to a
            swinging limb's task force (feedforward of its inertia).
        foot_swing_scale: a foot's swing (and retreat) stiffness is ``swing_stiffness`` times
            this, its damping ``swing_damping`` times the square root (the same damping
            ratio): a swinging foot drives the whole leg, and at the arms' gains it ran 6 cm
            behind a fast step down past a step edge (``stairs_down-1000003``, where its heel
            then struck the skipped step); the arms keep the plain gains.
        support_scale: the controller's QP uses contact rectangles shrunk by this factor (the
            commanded centre of pressure keeps away from the edges of the real feet).
        friction_scale: the controller's QP uses the friction coefficients times this factor.
        boundary_support_scale: the support scale of the QP's second try, for wrenches that
            the first leaves a residual on (a plan at the boundary of its contact cones).
        boundary_friction_scale: the friction scale of that second try. Below 0.8, so that
            even the second try commands no more friction than a world with 20 % less
            friction than the plan's gives (the disturbance case ``friction-x0.8``): at 0.85,
            a peak demand at the end of a hand-and-foot phase had the hand slide 2-4 cm, and
            hands crept 1-2 cm even at the plan's friction.
        margin_residual: residual norm of the first QP above which the second is tried, N.
        hold_stiffness: stiffness keeping a limb in contact where it touched down, N/m (a
            limb with a small commanded wrench would otherwise drift off, e.g. a hand on a wall).
        hold_damping: damping of that hold, N s/m.
        hold_depth: the hold target lies this far inside the surface (a preload of about
            ``hold_stiffness * hold_depth``), m.
        hold_twist_stiffness: stiffness keeping a contact limb's rotation about the contact
            normal at the rotation it touched down with, N m/rad.
        hold_twist_damping: damping of that rotation, N m s/rad.
        hold_tilt_stiffness: stiffness keeping a contact limb's tilt (rotation about the
            contact's tangential axes) at its touch-down rotation, N m/rad.
        hold_tilt_damping: damping of that tilt, N m s/rad.
        null_stiffness: stiffness pushing a moving (swinging or retreating) limb's revolute
            joints out of the band ``null_band`` at their limits in the (damped) null space of
            its Jacobian, N m/rad: near the gimbal lock of the proximal joint (roll at +-90 deg, an
            arm held out sideways) the yaw and pitch turn against each other without moving
            the end, drift into their limits on the way, and the limb lands with joints on
            their stops, which then carry load that no command accounts for (the torso tips
            over); 0: off. Contact limbs do not get it (it would shift their wrenches); it
            ramps in over ``blend_time`` from the start of each path.
        null_damping: damping of that null-space motion, N m s/rad.
        null_band: width of the band at each revolute joint limit where that push acts, rad.
        null_regularization: damping of the Jacobian's pseudo-inverse defining the null-space
            projector ``lambda^2 (J^T J + lambda^2 I)^-1`` (its share along a singular
            direction of J with singular value s is ``lambda^2 / (s^2 + lambda^2)``).
    """

    dcm_gain: float = 5.0
    dcm_integral_gain: float = 20.0
    max_integral_rate: float = 0.6
    torso_stiffness: float = 800.0
    torso_damping: float = 100.0
    max_torso_moment: float = 20.0
    swing_stiffness: float = 3000.0
    swing_damping: float = 90.0
    swing_rot_stiffness: float = 60.0
    swing_rot_damping: float = 1.5
    posture_stiffness: float = 40.0
    posture_damping: float = 2.0
    joint_damping: float = 0.5
    blend_time: float = 0.1
    press_depth: float = 0.004
    replan_error: float = 0.1
    retreat_distance: float = 0.1
    retreat_time: float = 0.4
    swing_feedforward: float = 1.0
    foot_swing_scale: float = 1.5
    support_scale: float = 0.85
    friction_scale: float = 0.6
    hold_stiffness: float = 2000.0
    hold_damping: float = 60.0
    hold_depth: float = 0.01
    hold_twist_stiffness: float = 40.0
    hold_twist_damping: float = 2.0
    hold_tilt_stiffness: float = 40.0
    hold_tilt_damping: float = 2.0
    boundary_support_scale: float = 0.95
    boundary_friction_scale: float = 0.75
    margin_residual: float = 5.0
    null_stiffness: float = 100.0
    null_damping: float = 3.0
    null_band: float = 0.3
    null_centre_stiffness: float = 30.0
    null_regularization: float = 0.02

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0.0):
                raise InvalidArgumentError(f"{name}: expected a finite gain >= 0, got {value!r}")
        if self.foot_swing_scale <= 0.0:
            raise InvalidArgumentError(
                f"foot_swing_scale: expected > 0, got {self.foot_swing_scale!r}"
            )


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


class WholeBodyController:
    """Torque controller tracking a DCM/CoM reference on the :class:`Humanoid`.

    Args:
        humanoid: the robot.
        schedule: the limb contact schedule.
        feasibility: wrench QP (34) provider (its robot gives m, g and b).
        gains: controller gains.
        planner: the limb planner of the swings (default: a :class:`LimbPlanner` against
            every static body of the humanoid's simulation).
    """

    def __init__(
        self,
        humanoid: Humanoid,
        schedule: LimbSchedule,
        feasibility: WrenchFeasibility,
        gains: ControllerGains | None = None,
        planner: LimbPlanner | None = None,
    ) -> None:
        self.humanoid = humanoid
        self.schedule = schedule
        self.feasibility = feasibility
        self.gains = gains if gains is not None else ControllerGains()
        robot = feasibility.robot
        self.mass = robot.mass
        self.b = robot.b
        self.gravity = robot.gravity_vector
        self.planner = planner if planner is not None else LimbPlanner(humanoid.sim, humanoid)
        #: (limb, swing start) -> the LimbPath being tracked.
        self.paths: dict[tuple[str, float], LimbPath] = {}
        #: number of swings planned again because the limb was off its path.
        self.replans = 0
        self._posture: dict[str, np.ndarray] = {}
        self._integral = np.zeros(3)
        #: limb -> (contact key, point, rotation) where its current contact was made.
        self._anchors: dict[str, tuple[bytes, np.ndarray, np.ndarray]] = {}
        self._last_time: float | None = None
        self.torso_rotation = np.eye(3)
        self._generators: dict[tuple[bytes, bool], tuple] = {}
        # content keys of the schedule's stances and contacts, computed once
        self._stance_keys = [stance.key for stance in schedule.stances]
        self._segment_keys = [frozenset(c.key for c in stance) for stance in schedule.stances]
        self._contact_keys = {id(c): c.key for stance in schedule.stances for c in stance}

    # ------------------------------------------------------------------ wrench
    def desired_wrench(
        self, state: HumanoidState, xi_ref, xi_dot_ref, dt: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """DCM tracking force and torso PD moment about the CoM (6,), and the commanded VRP.

        The DCM law is proportional-integral: ``xidot = xidot_ref - k e - k_i int(e)`` with
        ``e = xi - xi_ref``, so that a constant unmodelled force (a mass error, a push) leaves
        no steady DCM offset. ``dt`` (s) advances the integral; its correction is bounded by
        ``max_integral_rate`` (anti-windup).
        """
        g = self.gains
        xi = state.com + self.b * state.com_velocity
        error = xi - np.asarray(xi_ref, dtype=float)
        if g.dcm_integral_gain > 0.0 and dt > 0.0:
            self._integral += error * dt
            correction = g.dcm_integral_gain * self._integral
            size = float(np.linalg.norm(correction))
            if size > g.max_integral_rate:
                self._integral *= g.max_integral_rate / size
        integral = g.dcm_integral_gain * self._integral
        v_cmd = xi - self.b * (xi_dot_ref - g.dcm_gain * error - integral)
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
        """Contact key -> world wrench (6,) at the contact point, and the residual norm.

        The QP (34) runs on the stance with the margins ``support_scale`` and
        ``friction_scale``; where that leaves a residual above ``margin_residual`` (a plan at
        the boundary of its cones), it runs again with the slimmer margins
        ``boundary_support_scale`` and ``boundary_friction_scale``, and the distribution with
        the smaller residual is used.
        """
        g = self.gains
        stance_key = stance.key if stance_key is None else stance_key
        out, residual = self._solve(com, stance, wrench, stance_key, False)
        if residual > g.margin_residual and (
            g.boundary_friction_scale > g.friction_scale
            or g.boundary_support_scale > g.support_scale
        ):
            wide, wide_residual = self._solve(com, stance, wrench, stance_key, True)
            if wide_residual < residual:
                return wide, wide_residual
        return out, residual

    def _solve(
        self, com, stance: Stance, wrench, stance_key: bytes, boundary: bool
    ) -> tuple[dict[bytes, np.ndarray], float]:
        cached = self._generators.get((stance_key, boundary))
        if cached is None:
            margin = self._control_stance(stance, boundary)
            qp = self.feasibility.qp(margin)
            gens, start = [], 0
            for original, contact in zip(stance, margin, strict=True):
                gen = contact_wrench_generators(contact)
                rot = np.asarray(contact.rotation)
                world = np.vstack([rot @ gen[:3], rot @ gen[3:]])
                gens.append((original.key, world, slice(start, start + gen.shape[1])))
                start += gen.shape[1]
            cached = (qp, gens)
            self._generators[(stance_key, boundary)] = cached
        qp, gens = cached
        try:
            solution = qp.solve(np.asarray(com, dtype=float), np.asarray(wrench, dtype=float))
        except SolverError:
            return {key: np.zeros(6) for key, _, _ in gens}, float(np.linalg.norm(wrench))
        out = {key: world @ solution.coefficients[cols] for key, world, cols in gens}
        residual = solution.residual.copy()
        residual[3:] /= self.feasibility.torque_scale
        return out, float(np.linalg.norm(residual))

    def _control_stance(self, stance: Stance, boundary: bool = False) -> Stance:
        """The stance with shrunk rectangles and reduced friction used by the controller."""
        g = self.gains
        support = g.boundary_support_scale if boundary else g.support_scale
        friction = g.boundary_friction_scale if boundary else g.friction_scale
        contacts = []
        for c in stance:
            half = None if c.half_extents is None else support * np.asarray(c.half_extents)
            contacts.append(
                Contact(
                    c.position,
                    c.rotation,
                    half_extents=half,
                    friction=friction * c.friction,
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
    def _swing_task(self, state, limb: str, swing: SwingPlan, t: float) -> np.ndarray:
        """Task-space PD torques of a limb tracking its planned :class:`LimbPath`.

        The path is planned from the limb's measured pose at the first control step of the
        swing, and planned again from where the limb is when it is more than
        ``replan_error`` off its path (pushed by a contact, or slow to follow).
        """
        g = self.gains
        hum = self.humanoid
        key = (limb, swing.start)
        point, _ = hum.end_pose(state, limb)
        path = self.paths.get(key)
        if path is None:
            path = self.planner.plan(
                limb, state, t, swing.end, swing.target, swing.origin, g.press_depth
            )
            self.paths[key] = path
        p_des, _, _ = path.pose(t)
        if (
            float(np.linalg.norm(p_des - point)) > g.replan_error
            and swing.end - t > 0.2
            and t - path.start > 0.1
        ):
            path = self.planner.plan(limb, state, t, swing.end, swing.target, None, g.press_depth)
            self.paths[key] = path
            self.replans += 1
        return self._track(state, limb, path, t)

    def _release_share(self, k: int, t: float, contact) -> float:
        """1, falling linearly to 0 over the blend before a contact is released."""
        sched = self.schedule
        blend = self.gains.blend_time
        if k + 1 >= len(sched.stances) or t <= sched.ends[k] - blend:
            return 1.0
        key = self._contact_keys.get(id(contact)) or contact.key
        if key in self._segment_keys[k + 1]:
            return 1.0
        return float(np.clip((sched.ends[k] - t) / blend, 0.0, 1.0))

    def _retreat_task(self, state, limb: str, t: float) -> np.ndarray | None:
        """Torques moving a limb off the surface it has released for good (else ``None``).

        A limb whose last contact ended less than ``retreat_time`` ago moves
        ``retreat_distance`` along that contact's normal, so that it does not drag along a
        wall or a rail while the body moves on; then the posture task holds it.
        """
        g = self.gains
        runs = self.schedule.intervals.get(limb)
        if not runs:
            return None
        last = runs[-1]
        if not last.end <= t < last.end + g.retreat_time or last.end >= self.schedule.duration:
            return None
        key = (limb, -last.end)  # negative: retreats never collide with swing keys
        path = self.paths.get(key)
        if path is None:
            path = self.planner.retreat(
                limb, state, t, last.end + g.retreat_time, last.contact.normal, g.retreat_distance
            )
            self.paths[key] = path
        self._posture.pop(limb, None)  # the posture is taken where the retreat ends
        return self._track(state, limb, path, t)

    def _track(self, state, limb: str, path: LimbPath, t: float) -> np.ndarray:
        """Task-space PD (and inertia feedforward) torques of a limb following a path."""
        g = self.gains
        hum = self.humanoid
        point, rot = hum.end_pose(state, limb)
        p_des, v_des, r_des = path.pose(t)
        vel, omega = hum.end_velocity(state, limb)
        scale = g.foot_swing_scale if hum.limbs[limb].kind == "foot" else 1.0
        force = scale * g.swing_stiffness * (p_des - point)
        force += np.sqrt(scale) * g.swing_damping * (v_des - vel)
        force += g.swing_feedforward * hum.limbs[limb].mass * path.acceleration(t)
        moment = g.swing_rot_stiffness * rotation_error(r_des, rot) - g.swing_rot_damping * omega
        jac = hum.limb_jacobian(state, limb, point)
        # the null-space push ramps in over a blend: a limb that has just let go of a contact
        # must not be jerked back into the surface it leaves
        ramp = float(np.clip((t - path.start) / max(g.blend_time, 1e-9), 0.0, 1.0))
        return jac.T @ np.concatenate([force, moment]) + ramp * self._null_task(state, limb, jac)

    def _null_task(self, state, limb: str, jac: np.ndarray) -> np.ndarray:
        """Joint-limit avoidance torques (6,) of a limb, projected on its Jacobian's null space.

        ``N (K d(q) - D qd)`` with ``N = lambda^2 (J^T J + lambda^2 I)^-1``, where ``d(q)`` is
        how far each revolute joint is inside the band ``null_band`` at its limits (0 away
        from them; the extension is left alone): it changes neither the end's motion nor its
        wrench where J has full rank, and holds the joints off their stops where it has not.
        """
        g = self.gains
        if g.null_stiffness <= 0.0 and g.null_damping <= 0.0:
            return np.zeros(6)
        hum = self.humanoid
        idx = hum.limb_joints[limb]
        q = state.q[idx]
        lower, upper = hum.joint_lower[idx], hum.joint_upper[idx]
        band = g.null_band
        inside = np.maximum(lower + band - q, 0.0) - np.maximum(q - (upper - band), 0.0)
        revolute = ~hum.prismatic[idx]
        mid = 0.5 * (lower + upper)
        pull = revolute * (
            g.null_stiffness * inside
            + g.null_centre_stiffness * (mid - q)
            - g.null_damping * state.qd[idx]
        )
        lam2 = g.null_regularization**2
        return lam2 * np.linalg.solve(jac.T @ jac + lam2 * np.eye(6), pull)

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
        dt = 0.0 if self._last_time is None else max(float(t) - self._last_time, 0.0)
        self._last_time = float(t)
        wrench, v_cmd = self.desired_wrench(state, xi_ref, xi_dot_ref, dt)
        k = self.schedule.segment_index(t)
        holding = self.schedule.assignment[k]
        # contact holds: small springs keeping limbs on their contacts; the environment's
        # reaction to them is taken out of the wrench the QP distributes
        holds = {}
        reaction = np.zeros(6)
        for limb, contact in holding.items():
            release = self._release_share(k, t, contact)
            point, rot = hum.end_pose(state, limb)
            vel, omega = hum.end_velocity(state, limb)
            normal = np.asarray(contact.normal)
            # the hold keeps the limb where it touched down (tangentially) and presses it
            # hold_depth into the contact plane: a touch-down a little off the contact's
            # centre must not load the friction cone with a spring force towards the centre
            key = self._contact_keys.get(id(contact)) or contact.key
            made = self._anchors.get(limb)
            if made is None or made[0] != key:
                made = self._anchors[limb] = (key, point.copy(), rot)
            _, landed, anchor = made
            position = np.asarray(contact.position)
            target = landed - ((landed - position) @ normal + g.hold_depth) * normal
            hold = g.hold_stiffness * (target - point) - g.hold_damping * vel
            # rotational hold towards the rotation the limb had when it touched down: the QP's
            # moments alone leave a light hand free to spin about its normal or tip over an
            # edge; the normal (torsion) axis gets ``hold_twist_*``, the tangential (tipping)
            # axes ``hold_tilt_*``
            error = rotation_error(anchor, rot)
            along = (error @ normal) * normal
            spin_along = (omega @ normal) * normal
            spin = (
                g.hold_twist_stiffness * along
                - g.hold_twist_damping * spin_along
                + g.hold_tilt_stiffness * (error - along)
                - g.hold_tilt_damping * (omega - spin_along)
            )
            hold, spin = release * hold, release * spin  # let go with the force blend
            holds[limb] = (point, hold, spin)
            reaction[:3] -= hold
            reaction[3:] -= cross(point - state.com, hold) + spin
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
                point, hold, spin = holds[limb]
                moment = w[3:] + cross(np.asarray(contact.position) - point, w[:3])
                jac = hum.limb_jacobian(state, limb, point)
                tau[idx] -= jac.T @ np.concatenate([w[:3] - hold, moment - spin])
                limb_wrenches[limb] = w
                continue
            self._anchors.pop(limb, None)  # a contact made again gets a new anchor
            swing = self.schedule.swing_at(limb, t)
            if swing is not None:
                self._posture.pop(limb, None)
                tau[idx] += self._swing_task(state, limb, swing, t)
                continue
            retreat = self._retreat_task(state, limb, t)
            tau[idx] += retreat if retreat is not None else self._posture_task(state, limb)
        applied = hum.apply_torques(tau)
        return ControlOutput(
            torques=applied,
            wrench=wrench,
            residual_norm=residual,
            limb_wrenches=limb_wrenches,
            commanded_vrp=v_cmd,
        )
