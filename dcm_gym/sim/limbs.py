"""Limb motion planning: collision-free paths of a free hand or foot to its next contact.

A swing starts wherever the limb actually is (its measured end pose), lifts off along the
normal of the contact it leaves, travels through knots whose clearance to every world body is
checked with PyBullet closest-point queries and pushed out where it is too small, reaches an
approach point ``approach`` above its target and comes down along the target's normal, like
IHMC's collision-free swing calculator. Besides the end box, the limb's segment (a straight
line from its proximal joint to its distal joint on this robot) is probed with capsules of the
simulated body's radii, so a shin does not clip a step edge and a forearm does not drag along
a wall.

The required clearance tapers to a fraction near lift-off and touch-down, where the limb is
close to a surface by design: over the first quarter of the path after lift-off, but only over
its last tenth before the approach point (itself ``approach`` off the target), because a fast
limb coming down from an obstacle lags centimetres behind its path. For the same reason a foot
stepping down far (skipping a step) starts its straight descent higher, above the edges it
passes (``foot_step_down``). The timing along the path
is minimum-jerk in arc length; the orientation turns from the start to the target orientation
before the approach, so the last centimetres are a straight, already aligned descent.

The planner decides where and when; :class:`~dcm_gym.sim.controller.WholeBodyController` only
tracks the :class:`LimbPath`, and asks for a new one when the limb is off its path.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet

from dcm_gym.sim.humanoid import matrix_to_quaternion

__all__ = ["LimbPath", "LimbPlanner", "smooth5", "interpolate_rotation"]


def _quaternion_z_to(axis: np.ndarray) -> list[float]:
    """PyBullet quaternion ``(x, y, z, w)`` of the shortest rotation taking +z to a unit axis."""
    x, y, z = (float(v) for v in axis)
    if z < -1.0 + 1e-9:
        return [1.0, 0.0, 0.0, 0.0]
    # q = (e_z x a, 1 + e_z . a), normalized
    q = np.array([-y, x, 0.0, 1.0 + z])
    return (q / np.linalg.norm(q)).tolist()


def smooth5(u):
    """Quintic smoothstep ``10u^3 - 15u^4 + 6u^5`` of u clipped to [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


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
    if np.pi - angle < 1e-6:  # half turn: axis from the symmetric part
        axis = np.sqrt(np.maximum(0.5 * (np.diag(rot) + 1.0), 0.0))
        return angle * axis / max(float(np.linalg.norm(axis)), 1e-12)
    return angle / (2.0 * np.sin(angle)) * vee


def interpolate_rotation(start: np.ndarray, end: np.ndarray, share: float) -> np.ndarray:
    """Rotation ``share`` (in [0, 1]) of the way from ``start`` to ``end`` (geodesic)."""
    return start @ _rodrigues(float(np.clip(share, 0.0, 1.0)) * _log_rotation(start.T @ end))


@dataclass(frozen=True)
class LimbPath:
    """A planned end-box path of one limb (world frame, SI units).

    Attributes:
        limb: limb name.
        start: start time, s.
        end: end time (touch-down), s.
        points: dense polyline of the contact-face centre (k, 3), m; ``points[-1]`` is the
            target (pressed slightly into the surface).
        arc: cumulative arc-length share of each point (k,), from 0 to 1.
        rotation_start: end-box rotation at the start (3, 3).
        rotation_end: end-box rotation at the target (3, 3).
        aligned_at: arc share at which the target orientation is reached (the approach).
        clearance: smallest clearance of the end box and segment to the world over the
            checked knots, m (negative: a penetration the planner could not remove).
        required: the clearance asked for in the middle of the path, m.
    """

    limb: str
    start: float
    end: float
    points: np.ndarray
    arc: np.ndarray
    rotation_start: np.ndarray
    rotation_end: np.ndarray
    aligned_at: float
    clearance: float
    required: float

    @property
    def clear(self) -> bool:
        """True when the path keeps the clearance it tapers to everywhere it was checked."""
        return self.clearance >= 0.0

    def share(self, t: float) -> float:
        """Arc-length share reached at time t (minimum-jerk time law)."""
        span = max(self.end - self.start, 1e-6)
        return float(smooth5((t - self.start) / span))

    def point_at_share(self, share: float) -> np.ndarray:
        """Contact-face centre at an arc-length share in [0, 1]."""
        share = float(np.clip(share, 0.0, 1.0))
        return np.array([np.interp(share, self.arc, self.points[:, k]) for k in range(3)])

    def pose(self, t: float, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired point (3,), velocity (3,) and rotation (3, 3) at time t."""
        s0, s1 = self.share(t), self.share(t + dt)
        p0, p1 = self.point_at_share(s0), self.point_at_share(s1)
        rot = interpolate_rotation(
            self.rotation_start, self.rotation_end, s0 / max(self.aligned_at, 1e-6)
        )
        return p0, (p1 - p0) / dt, rot

    def acceleration(self, t: float, dt: float = 2e-3) -> np.ndarray:
        """Desired acceleration (3,) at time t, m/s^2 (central differences of the path)."""
        points = [self.point_at_share(self.share(t + k * dt)) for k in (-1, 0, 1)]
        return (points[0] - 2.0 * points[1] + points[2]) / dt**2


class LimbPlanner:
    """Plans :class:`LimbPath` swings against the static bodies of a simulation.

    Args:
        sim: the :class:`~dcm_gym.sim.client.Simulation` holding the world.
        humanoid: the robot (end-box sizes, segment radii, proximal joints).
        clearance: clearance asked for between the end box (and the limb segment) and every
            world body in the middle of a swing, m.
        approach: distance above the target along its normal where the straight descent
            starts, m (hands).
        foot_approach: the same for feet, m: a foot that lags behind its path on the way
            down from an obstacle cuts the corner towards it, and a longer straight descent
            keeps its heel off the obstacle's far side (toro_hemisphere's rest plan clipped
            the hemisphere with 6 cm).
        foot_step_down: the longest straight descent of a foot stepping down, m: a foot
            whose target lies more than ``foot_approach + STEP_DOWN_SPARE`` below it comes
            down straight over all but the top :data:`STEP_DOWN_SPARE` of the drop, up to
            this (on stairs_down-1001001 a foot skipping a step ran 4-5 cm behind its path
            in the fast part of the swing and its heel landed on the skipped step's edge).
        lift: distance along the normal of the contact left over which a swing lifts off, m.
        foot_arch: a foot rises to this height above the higher of its lift-off and approach
            points, crosses, then descends to the approach point (a rounded trapezoid), m.
        knots: number of path knots checked and pushed out.
        iterations: most push-out iterations.
        com_reference: planned CoM as a function of time (to predict where the proximal
            joint will be during the swing); ``None`` keeps it where it is at the start.
    """

    def __init__(
        self,
        sim,
        humanoid,
        *,
        clearance: float = 0.05,
        approach: float = 0.06,
        foot_approach: float = 0.09,
        foot_step_down: float = 0.2,
        lift: float = 0.04,
        foot_arch: float = 0.03,
        knots: int = 14,
        iterations: int = 40,
        com_reference: Callable[[float], np.ndarray] | None = None,
    ) -> None:
        self.sim = sim
        self.humanoid = humanoid
        self.physics = sim.physics
        self.clearance = float(clearance)
        self.approach = float(approach)
        self.foot_approach = float(foot_approach)
        self.foot_step_down = float(foot_step_down)
        self.lift = float(lift)
        self.foot_arch = float(foot_arch)
        self.knots = int(knots)
        self.iterations = int(iterations)
        self.com_reference = com_reference
        self.world = [body for name, body in sim.bodies.items() if body != humanoid.body]
        self._box_shape: dict[str, int] = {}
        self._sphere_shape: dict[float, int] = {}
        self._capsule_shape: dict[tuple[float, float], int] = {}

    # ------------------------------------------------------------------ geometry queries
    def _box(self, limb: str) -> int:
        if limb not in self._box_shape:
            half = list(self.humanoid.limbs[limb].end_half_extents)
            self._box_shape[limb] = self.physics.createCollisionShape(
                pybullet.GEOM_BOX, halfExtents=half
            )
        return self._box_shape[limb]

    def _sphere(self, radius: float) -> int:
        key = round(float(radius), 4)
        if key not in self._sphere_shape:
            self._sphere_shape[key] = self.physics.createCollisionShape(
                pybullet.GEOM_SPHERE, radius=key
            )
        return self._sphere_shape[key]

    def _closest(self, shape: int, position, quaternion, reach: float):
        """Smallest signed distance (m) of a shape to the world and the normal pushing it out."""
        best, normal = np.inf, np.zeros(3)
        for body in self.world:
            for point in self.physics.getClosestPoints(
                bodyA=-1,
                bodyB=body,
                distance=reach,
                collisionShapeA=shape,
                collisionShapePositionA=list(position),
                collisionShapeOrientationA=quaternion,
            ):
                if point[8] < best:
                    best, normal = float(point[8]), np.asarray(point[7], dtype=float)
        return best, normal

    def _capsule(self, radius: float, length: float) -> int:
        """A capsule probe along z (cylinder ``length`` rounded down to 1 cm, m)."""
        key = (round(float(radius), 4), np.floor(100.0 * float(length)) / 100.0)
        if key not in self._capsule_shape:
            self._capsule_shape[key] = self.physics.createCollisionShape(
                pybullet.GEOM_CAPSULE, radius=key[0], height=key[1]
            )
        return self._capsule_shape[key]

    def _segment_probe(self, radius: float, start, stop) -> tuple[int, np.ndarray, list]:
        """A capsule (or, under 1 cm, a sphere) probe from start to stop."""
        start, stop = np.asarray(start, dtype=float), np.asarray(stop, dtype=float)
        offset = stop - start
        length = float(np.linalg.norm(offset))
        centre = 0.5 * (start + stop)
        if length < 0.01:
            return self._sphere(radius), centre, [0.0, 0.0, 0.0, 1.0]
        return self._capsule(radius, length), centre, _quaternion_z_to(offset / length)

    def probes(self, limb: str, point, rotation, proximal) -> list[tuple[int, np.ndarray, list]]:
        """Collision probes of a limb whose end box is at (point, rotation).

        The end box itself, then capsules of the segments' collision radii (the same as the
        simulated body's, :attr:`~dcm_gym.sim.spec.LimbSpec.segment_radii`) along the line
        from the distal joint to the proximal joint: the lower segment up to where the upper
        one begins, the upper one from there to a quarter of its length short of the proximal
        joint (which moves with the torso, whose clearance the duration planner keeps).
        """
        spec = self.humanoid.limbs[limb]
        rotation = np.asarray(rotation)
        hz = spec.end_half_extents[2]
        quat = matrix_to_quaternion(rotation)
        out = [(self._box(limb), np.asarray(point) + hz * rotation[:, 2], quat)]
        distal = np.asarray(point) + spec.end_height * rotation[:, 2]
        offset = np.asarray(proximal, dtype=float) - distal
        length = float(np.linalg.norm(offset))
        if length < 1e-9:
            return out
        axis = offset / length
        upper_radius, lower_radius = spec.segment_radii
        split = distal + max(length - spec.upper_length, 0.0) * axis
        top = distal + max(length - 0.25 * spec.upper_length, 0.0) * axis
        out.append(self._segment_probe(lower_radius, distal, split))
        out.append(self._segment_probe(upper_radius, split, top))
        return out

    def clearance_at(self, limb: str, point, rotation, proximal) -> tuple[float, np.ndarray]:
        """Smallest clearance (m) of the limb's probes to the world, and its push-out normal."""
        reach = self.clearance + 0.05
        best, normal = np.inf, np.zeros(3)
        for shape, position, quat in self.probes(limb, point, rotation, proximal):
            distance, direction = self._closest(shape, position, quat, reach)
            if distance < best:
                best, normal = distance, direction
        return best, normal

    # ------------------------------------------------------------------ planning
    def _proximal(self, limb: str, state, t0: float, t1: float):
        """Proximal joint position at the start and predicted at the end of the swing."""
        joint = int(self.humanoid.limb_joints[limb][0])
        start = np.asarray(state.frame_position[joint], dtype=float)
        if self.com_reference is None:
            return start, start
        shift = np.asarray(self.com_reference(t1)) - np.asarray(self.com_reference(t0))
        return start, start + shift

    def _within_reach(self, limb: str, knots: np.ndarray, j: int, rotation, proximal) -> bool:
        """Move knot j into the limb's reach (telescope limits, 3 cm margin); True if moved.

        The distal joint of this robot is ``end_height`` above the contact face along the end
        box's z axis, and its distance to the proximal joint is the telescope's length.
        """
        spec = self.humanoid.limbs[limb]
        shortest = spec.nominal_length + spec.extension_range[0] + 0.03
        longest = spec.nominal_length + spec.extension_range[1] - 0.03
        distal = knots[j] + spec.end_height * np.asarray(rotation)[:, 2]
        offset = distal - np.asarray(proximal)
        length = float(np.linalg.norm(offset))
        if length < 1e-9 or shortest <= length <= longest:
            return False
        goal = shortest if length < shortest else longest
        knots[j] = knots[j] + (goal - length) * offset / length
        return True

    def plan(
        self,
        limb: str,
        state,
        t0: float,
        t1: float,
        target,
        origin=None,
        press_depth: float = 0.004,
    ) -> LimbPath:
        """Plan a swing of ``limb`` from its measured pose to a target contact.

        Args:
            limb: limb name.
            state: the measured :class:`~dcm_gym.sim.humanoid.HumanoidState`.
            t0: start time, s.
            t1: touch-down time, s (> t0).
            target: the :class:`~dcm_gym.contacts.Contact` to reach.
            origin: the contact the limb leaves (lift-off along its normal), or ``None``.
            press_depth: the path ends this far inside the target surface, m.

        Returns:
            The :class:`LimbPath`.
        """
        start, r0 = self.humanoid.end_pose(state, limb)
        normal = np.asarray(target.normal, dtype=float)
        r1 = np.asarray(target.rotation, dtype=float)
        goal = np.asarray(target.position, dtype=float) - press_depth * normal
        offset = start - np.asarray(target.position, dtype=float)
        height = float(offset @ normal)
        descent = self.approach
        if self.humanoid.limbs[limb].kind == "foot":
            # a foot stepping down far comes down straight over all but the top
            # STEP_DOWN_SPARE of the drop, up to foot_step_down: the fast part of its swing,
            # where it lags behind the path, stays above the step edges it passes
            descent = max(self.foot_approach, min(height - STEP_DOWN_SPARE, self.foot_step_down))
        approach = np.asarray(target.position, dtype=float) + descent * normal
        lateral = float(np.linalg.norm(offset - height * normal))
        prox0, prox1 = self._proximal(limb, state, t0, t1)
        if 0.0 < height <= descent + 0.03 and lateral < 0.03:  # hovering over the target
            points = np.array([start, goal])
            return self._path(limb, t0, t1, points, r0, r1, 0.0, self.clearance, 1.0)
        lift = start.copy()
        if origin is not None:
            lift = start + self.lift * np.asarray(origin.normal, dtype=float)
        u = np.linspace(0.0, 1.0, self.knots)
        if self.humanoid.limbs[limb].kind == "foot":
            # feet rise first, cross at the higher end's height plus the arch, then descend:
            # robust to a lagging foot near step risers
            top = max(lift[2], approach[2]) + self.foot_arch
            corners = np.array(
                [lift, [lift[0], lift[1], top], [approach[0], approach[1], top], approach]
            )
            knots = _resample(corners, self.knots)
        else:
            knots = lift + u[:, None] * (approach - lift)
        rotations = [interpolate_rotation(r0, r1, s) for s in u]
        proximal = prox0 + u[:, None] * (prox1 - prox0)
        # full clearance from a quarter of the way to the last tenth (a lagging foot coming
        # down from an obstacle cuts the corner)
        taper = np.clip(np.minimum(u / 0.25, (1.0 - u) / 0.1), 0.35, 1.0)
        taper[0] = taper[-1] = 0.0  # the lift and approach points themselves are fixed
        worst = np.full(self.knots, np.inf)
        for _ in range(self.iterations):
            moved = False
            for j in range(1, self.knots - 1):
                distance, direction = self.clearance_at(limb, knots[j], rotations[j], proximal[j])
                worst[j] = distance - self.clearance * taper[j]
                if worst[j] < 0.0:
                    knots[j] = knots[j] + (0.01 - worst[j]) * direction
                    moved = True
                moved |= self._within_reach(limb, knots, j, rotations[j], proximal[j])
            if not moved:
                break
            knots[1:-1] = 0.7 * knots[1:-1] + 0.15 * (knots[:-2] + knots[2:])
        else:  # out of iterations: measure what is left
            for j in range(1, self.knots - 1):
                distance, _ = self.clearance_at(limb, knots[j], rotations[j], proximal[j])
                worst[j] = distance - self.clearance * taper[j]
        margin = float(np.min(worst[1:-1])) if self.knots > 2 else 0.0
        polyline = np.vstack([start[None], _chaikin(knots, 2), approach[None], goal[None]])
        polyline = _dedupe(polyline)
        lengths = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
        total = float(lengths.sum())
        aligned = 1.0 - (descent + press_depth) / total if total > 1e-9 else 1.0
        return self._path(limb, t0, t1, polyline, r0, r1, margin, self.clearance, aligned)

    def retreat(self, limb: str, state, t0: float, t1: float, normal, distance: float) -> LimbPath:
        """A straight path moving a released limb ``distance`` (m) off its surface.

        Args:
            limb: limb name.
            state: the measured state.
            t0: start time (the release), s.
            t1: end time, s.
            normal: the released contact's normal (3,), pointing out of the surface.
            distance: how far to move along it, m.
        """
        start, rot = self.humanoid.end_pose(state, limb)
        goal = start + float(distance) * np.asarray(normal, dtype=float)
        return self._path(limb, t0, t1, np.array([start, goal]), rot, rot, 0.0, 0.0, 1.0)

    def _path(self, limb, t0, t1, points, r0, r1, margin, required, aligned) -> LimbPath:
        lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
        total = float(lengths.sum())
        if total < 1e-9:
            arc = np.linspace(0.0, 1.0, len(points))
        else:
            arc = np.concatenate([[0.0], np.cumsum(lengths) / total])
        return LimbPath(
            limb=limb,
            start=float(t0),
            end=float(t1),
            points=points,
            arc=arc,
            rotation_start=np.asarray(r0, dtype=float).copy(),
            rotation_end=r1.copy(),
            aligned_at=float(np.clip(aligned, 0.05, 1.0)),
            clearance=float(margin),
            required=float(required),
        )


#: Part of a foot's drop (m) above its straight descent (:class:`LimbPlanner` ``foot_step_down``).
STEP_DOWN_SPARE = 0.1


def _resample(corners: np.ndarray, count: int) -> np.ndarray:
    """``count`` points evenly spaced in arc length along a polyline (ends included)."""
    lengths = np.linalg.norm(np.diff(corners, axis=0), axis=1)
    total = float(lengths.sum())
    if total < 1e-12:
        return np.repeat(corners[:1], count, axis=0)
    arc = np.concatenate([[0.0], np.cumsum(lengths)]) / total
    share = np.linspace(0.0, 1.0, count)
    return np.column_stack([np.interp(share, arc, corners[:, k]) for k in range(3)])


def _chaikin(points: np.ndarray, passes: int) -> np.ndarray:
    """Corner cutting of a polyline, end points kept."""
    out = np.asarray(points, dtype=float)
    for _ in range(passes):
        if len(out) < 3:
            break
        q = 0.75 * out[:-1] + 0.25 * out[1:]
        r = 0.25 * out[:-1] + 0.75 * out[1:]
        middle = np.empty((2 * len(q), 3))
        middle[0::2], middle[1::2] = q, r
        out = np.vstack([out[:1], middle[1:-1], out[-1:]])
    return out


def _dedupe(points: np.ndarray, tolerance: float = 1e-6) -> np.ndarray:
    """Drop consecutive points closer than ``tolerance`` (m)."""
    keep = [0]
    for k in range(1, len(points)):
        if np.linalg.norm(points[k] - points[keep[-1]]) > tolerance:
            keep.append(k)
    if keep[-1] != len(points) - 1:
        keep[-1] = len(points) - 1
    return points[keep]
