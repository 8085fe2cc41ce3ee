"""Torso clearance: keep the planned CoM where the robot's torso does not meet the world.

g(V) of eq. (38) and the duration planner judge contact wrenches and reach at CoM points; they
do not see the body. A plan may therefore lean the CoM towards a hand support so far that the
chest or pelvis presses on the rail or wall under the hand. :class:`TorsoClearance` checks, for
CoM points, whether the humanoid's torso boxes (upright,
:meth:`~dcm_gym.sim.spec.HumanoidSpec.torso_boxes`: the torso's full inertial box, the box
PyBullet collides) and its head sphere keep ``margin`` from every solid of the simulated world
(:func:`~dcm_gym.sim.world.world_solids`, the same bodies PyBullet gets), with the
separating-axis test for boxes, the box-point distance for spheres and the point-box distance
for the head. The torso's offset from the CoM is that of the stance held
(:meth:`TorsoClearance.torso_positions`: limbs on their contacts, the others hanging): an arm
on a wall carries 3.5 % of the mass away from the torso and moves the torso up to 1.3 cm
towards the other side, which the standing offset does not see.

:class:`BodyAwareFeasibility` is a :class:`~dcm_gym.contacts.WrenchFeasibility` whose batch
check (the duration planner's) adds that clearance: passed to
:func:`~dcm_gym.planning.durations.plan_durations`, it makes the planner choose durations whose
CoM path keeps the torso clear, or report that none exists, so that such a failure is the
plan's, not the controller's.
"""

from __future__ import annotations

import numpy as np

from dcm_gym._validation import as_float_array, finite_scalar
from dcm_gym.contacts import WrenchFeasibility
from dcm_gym.errors import OutOfRangeError
from dcm_gym.sim.spec import HumanoidSpec
from dcm_gym.sim.world import box_distance, world_solids

__all__ = ["TorsoClearance", "BodyAwareFeasibility", "torso_clearance"]


class TorsoClearance:
    """Does the upright torso (box and head) keep a margin from the world's solids at CoM points?

    Args:
        spec: the humanoid (its torso boxes and the standing CoM-to-torso offset).
        solids: the world's :class:`~dcm_gym.sim.world.Solid` list.
        margin: clearance asked for, m (>= 0).
    """

    def __init__(self, spec: HumanoidSpec, solids, margin: float = 0.01) -> None:
        self.margin = finite_scalar("margin", margin)
        if self.margin < 0.0:
            raise OutOfRangeError(f"margin: must be >= 0 m, got {margin}")
        self.spec = spec
        self._limbs = [_LimbMasses(limb) for limb in spec.limbs]
        #: torso CoM above the whole-body CoM in the standing pose, (3,) m
        self.lift = np.array([0.0, 0.0, spec.hip_height + spec.torso_offset - spec.com_height])
        lift = float(self.lift[2])
        self.boxes = [
            (np.asarray(centre, dtype=float) + [0.0, 0.0, lift], np.asarray(half, dtype=float))
            for centre, half in spec.torso_boxes()
        ]
        head_centre, head_radius = spec.head_sphere()
        #: the head sphere's centre relative to the CoM (3,) and its radius, m
        self.head = (np.asarray(head_centre, dtype=float) + [0.0, 0.0, lift], float(head_radius))
        self.solids = list(solids)
        # per (torso box, box solid): the 15 separating axes and the boxes' summed projected
        # half widths on them (fixed, as the torso box stays upright and the solids static)
        self._axes = [
            [
                _separating_axes(half, solid) if solid.kind != "sphere" else None
                for solid in self.solids
            ]
            for _offset, half in self.boxes
        ]
        # per solid: its half widths along the world axes (of its world-aligned bounding box)
        self._world_halves = [
            np.full(3, float(solid.radius))
            if solid.kind == "sphere"
            else np.abs(np.asarray(solid.rotation, dtype=float))
            @ np.asarray(solid.half_extents, dtype=float)
            for solid in self.solids
        ]

    def torso_positions(self, com, stance=None) -> np.ndarray:
        """Torso CoM positions (k, 3) of the upright robot whose whole-body CoM is at ``com``, m.

        Without a stance: the standing pose (:attr:`lift` above the CoM). With a stance: its
        contact limbs reach their contacts (a straight segment from the proximal joint to the
        distal joint above the contact, :class:`_LimbMasses`) and the other limbs hang, so
        that an arm reaching out to a wall or a rail moves the torso away from it by the share
        of the body's mass it carries there. The torso position solves
        ``M x = M_t p + sum_links m_i x_i(p)``: exactly for the hanging limbs (their links move
        with the torso), by fixed-point iteration for the contact limbs (each step shrinks the
        error by their links' mass share that moves with the torso, about 0.1).

        Args:
            com: whole-body CoM points (k, 3), m.
            stance: the :class:`~dcm_gym.contacts.Stance` held, or ``None`` (standing).
        """
        points = np.asarray(com, dtype=float).reshape(-1, 3)
        base = points + self.lift
        if stance is None:
            return base
        spec = self.spec
        held = _limb_ends(spec, stance, points)
        free_mass = spec.torso_mass
        free_moment = np.zeros(3)
        for limb in self._limbs:
            if limb.name not in held:  # hangs at every point: moves with the torso
                free_mass += limb.mass
                free_moment = free_moment + limb.hanging
        target = spec.mass * points - free_moment
        holders = [limb for limb in self._limbs if limb.name in held]
        if not holders:
            return target / free_mass
        # the holding limbs stacked (L, ...): one array expression per iteration
        attach = np.array([limb.attach for limb in holders])[:, None, :]
        distal = np.array([held[limb.name][0] for limb in holders])[:, None, :]
        proximal_mass = np.array([limb.proximal_mass for limb in holders])[:, None, None]
        distal_moment = np.array([limb.distal_mass for limb in holders])[:, None, None] * distal
        axial = np.array([limb.axial for limb in holders])[:, None, None]
        # rows where a limb hangs because its side's contact is the other limb's
        hangs = [
            (j, ~held[limb.name][1], limb.mass, limb.hanging)
            for j, limb in enumerate(holders)
            if held[limb.name][1] is not None
        ]
        for _ in range(_TORSO_ITERATIONS):
            proximal = base[None] + attach
            offset = distal - proximal
            span = np.sqrt(np.einsum("lij,lij->li", offset, offset))[:, :, None]
            reached = proximal_mass * proximal + distal_moment
            reached += axial * (offset / np.maximum(span, 1e-9))
            for j, rows, mass, hanging in hangs:
                reached[j, rows] = mass * base[rows] + hanging
            base = (target - reached.sum(axis=0)) / free_mass
        return base

    def signed_clearance(self, com, stance=None) -> np.ndarray:
        """The torso's clearance from the world at CoM points, m (k,): ``clear`` is ``>= margin``.

        Per point, the least over the torso boxes and the solids of the separating-axis gap
        (the largest ``|delta . a| - reach`` over the axes: the boxes' distance or less when
        they are apart, minus the shallowest penetration when they overlap) and over the
        spheres (a solid sphere to a torso box, the head to a solid) of the distance less the
        radius. Continuous and piecewise smooth in the points, for an optimizer of the
        placement (:mod:`dcm_gym.sim.body_placement`).

        Args:
            com: CoM points (k, 3) or (3,), m.
            stance: the stance held at the points (:meth:`torso_positions`), or ``None``.
        """
        torso = self._standing_com(com, stance)
        gap = np.full(torso.shape[0], np.inf)
        for here in self._pair_gaps(torso):
            gap = np.minimum(gap, here)
        return gap

    def clear(self, com, stance=None) -> np.ndarray:
        """True where the torso keeps the margin from every solid, bool (k,).

        ``signed_clearance(com, stance) >= margin``, skipping the (torso part, solid) pairs
        that the world axes alone separate by the margin at every point: the box that bounds
        all the part's centres, grown by the part's half widths, and the solid's world-aligned
        bounding box are apart by ``margin`` along some world axis. Each pair's gap is at
        least that separation (a world axis is one of the separating axes; a point's distance
        to a box is at least its distance to the box's bounding box), so the answer is the same.

        Args:
            com: CoM points (k, 3) or (3,), m.
            stance: the stance held at the points (its limbs' reach moves the torso relative
                to the CoM, :meth:`torso_positions`), or ``None`` for the standing pose.
        """
        torso = self._standing_com(com, stance)
        ok = np.ones(torso.shape[0], dtype=bool)
        for here in self._pair_gaps(torso, skip_apart=torso.shape[0] > 0):
            ok &= here >= self.margin
        return ok

    def _standing_com(self, com, stance) -> np.ndarray:
        """The standing-pose CoM (k, 3) whose torso is where it is with ``stance`` held at com."""
        raw = as_float_array("com", com)
        points = as_float_array("com", raw.reshape(1, 3) if raw.shape == (3,) else raw, (None, 3))
        return self.torso_positions(points, stance) - self.lift

    def _pair_gaps(self, torso: np.ndarray, skip_apart: bool = False):
        """The gap (k,) of each (torso part, solid) pair, m: the torso boxes, then the head.

        With ``skip_apart`` (at least one point), pairs that a world axis separates by the
        margin at every point are left out (:func:`_world_apart`; their gaps are ``>= margin``).
        """
        for (offset, half), box_axes in zip(self.boxes, self._axes, strict=True):
            centres = torso + offset
            if skip_apart:
                low, high = centres.min(axis=0), centres.max(axis=0)
            for solid, axes, extent in zip(self.solids, box_axes, self._world_halves, strict=True):
                if skip_apart and _world_apart(low, high, solid.center, half + extent, self.margin):
                    continue
                if solid.kind == "sphere":  # the sphere's centre to the torso box
                    yield box_distance(solid.center, centres, half) - solid.radius
                else:
                    yield _separation(centres, solid, axes)
        head, radius = self.head
        centres = torso + head
        if skip_apart:
            low, high = centres.min(axis=0), centres.max(axis=0)
        for solid, extent in zip(self.solids, self._world_halves, strict=True):
            if skip_apart and _world_apart(low, high, solid.center, extent + radius, self.margin):
                continue
            yield _sphere_distance(centres, solid) - radius


def _world_apart(low, high, centre, extent, margin: float) -> bool:
    """Whether some world axis puts all of ``[low, high]`` beyond ``extent + margin`` of centre.

    The pair's gap is then ``>= margin`` at every point of the box.
    """
    centre = np.asarray(centre, dtype=float)
    outside = np.maximum(np.maximum(low - centre, centre - high), 0.0)
    return bool(np.max(outside - extent) >= margin)


#: Fixed-point iterations of :meth:`TorsoClearance.torso_positions` (error factor about 0.1 each).
_TORSO_ITERATIONS = 4


def _limb_ends(spec: HumanoidSpec, stance, points: np.ndarray) -> dict:
    """Limb name -> (distal joint positions (3,) or (k, 3), rows held or ``None`` for all).

    For the limbs holding a stance's contacts, the distal joint is ``end_height`` above the
    contact along its normal. Contacts go to limbs by kind as the rollout's schedule does in a
    first stance: of two contacts of a kind, the one with the lower y to the right limb; a
    single one to the limb on its side of the CoM (per point); a limb absent here hangs.
    """
    out: dict = {}
    for kind in ("foot", "hand"):
        right, left = (limb for limb in spec.limbs if limb.kind == kind)
        held = [c for c in stance if c.kind == kind]
        if not held:
            continue
        distal = [
            np.asarray(c.position, dtype=float)
            + right.end_height * np.asarray(c.normal, dtype=float)
            for c in held
        ]
        if len(held) >= 2:
            order = np.argsort([float(c.position[1]) for c in held[:2]])
            out[right.name] = (distal[order[0]], None)
            out[left.name] = (distal[order[1]], None)
            continue
        on_right = float(held[0].position[1]) < points[:, 1]
        out[right.name] = (distal[0], on_right)
        out[left.name] = (distal[0], ~on_right)
    return out


class _LimbMasses:
    """One limb's mass-weighted link positions ``sum m_i x_i`` (kg m), as in the URDF.

    Hanging (the standing pose: straight down at zero extension) they move with the torso:
    ``mass * p + hanging``. Reaching a distal joint position ``d`` from the proximal joint
    ``q = p + attach`` along the unit axis ``a = (d - q) / |d - q|``: the joint links at
    ``q``, the upper link's CoM half its length from ``q``, the lower link's half its length
    above ``d``, the distal link at ``d`` and the end box on the contact,
    ``(m_0 + m_1 + m_2) q + (m_3 + m_4 + m_5) d + (m_2 u / 2 - m_3 l / 2 + m_5 e) a``
    (evaluated for all holding limbs at once in :meth:`TorsoClearance.torso_positions`).
    """

    def __init__(self, limb) -> None:
        m = np.asarray(limb.masses, dtype=float)
        self.name = limb.name
        self.mass = float(m.sum())
        self.attach = np.asarray(limb.attach, dtype=float)
        box = limb.end_height - limb.end_half_extents[2]  # distal joint to the box's centre
        self.proximal_mass = float(m[0] + m[1] + m[2])
        self.distal_mass = float(m[3] + m[4] + m[5])
        self.axial = float(0.5 * m[2] * limb.upper_length - 0.5 * m[3] * limb.lower_length)
        self.axial += float(m[5] * box)
        down = np.array([0.0, 0.0, -1.0])
        hanging_distal = self.attach + limb.nominal_length * down
        self.hanging = (
            self.proximal_mass * self.attach + self.distal_mass * hanging_distal + self.axial * down
        )


def _sphere_distance(centres: np.ndarray, solid) -> np.ndarray:
    """Distance (m) of points (k, 3) to a solid: a sphere's surface or an oriented box (0 inside).

    Negative inside a sphere solid; 0 inside a box solid (a point inside is colliding either way).
    """
    if solid.kind == "sphere":
        delta = centres - np.asarray(solid.center, dtype=float)
        return np.linalg.norm(delta, axis=1) - solid.radius
    return box_distance(centres, solid.center, solid.half_extents, solid.rotation)


def _separating_axes(half: np.ndarray, solid) -> tuple[np.ndarray, np.ndarray]:
    """Candidate separating axes of an axis-aligned box (half extents ``half``) and a solid box.

    Returns the unit axes (m, 3) (the 3 world axes, the solid's 3 axes and their non-degenerate
    cross products, m <= 15) and, per axis, the sum of both boxes' projected half widths (m,).
    """
    rot = np.asarray(solid.rotation, dtype=float)
    other = np.asarray(solid.half_extents, dtype=float)
    axes = [np.eye(3)[i] for i in range(3)] + [rot[:, j] for j in range(3)]
    for i in range(3):
        for j in range(3):
            cross = np.cross(np.eye(3)[i], rot[:, j])
            if np.linalg.norm(cross) > 1e-9:
                axes.append(cross / np.linalg.norm(cross))
    A = np.array(axes)
    reach = np.abs(A) @ np.asarray(half, dtype=float) + np.abs(A @ rot) @ other
    return A, reach


def _separation(centres: np.ndarray, solid, axes) -> np.ndarray:
    """Separating-axis gap of axis-aligned boxes (centres (k, 3)) and an oriented box, m (k,).

    The largest ``|delta . a| - reach`` over ``axes`` (from :func:`_separating_axes`: the 3
    world axes, the 3 box axes, their 9 cross products): ``>= margin`` exactly where some axis
    separates the two boxes by at least ``margin``.
    """
    A, reach = axes
    delta = centres - np.asarray(solid.center, dtype=float)
    return np.max(np.abs(delta @ A.T) - reach, axis=1)


def torso_clearance(scenario, margin: float = 0.01) -> TorsoClearance:
    """The :class:`TorsoClearance` of the humanoid the rollouts build for a scenario."""
    spec = HumanoidSpec.for_scenario(scenario)
    return TorsoClearance(spec, world_solids(scenario), margin)


class BodyAwareFeasibility(WrenchFeasibility):
    """Wrench and reach feasibility (Section V) plus torso clearance, for the duration planner.

    Args:
        robot: the scenario's :class:`~dcm_gym.contacts.RobotModel`.
        clearance: the :class:`TorsoClearance` to add to every batch check.
        **kwargs: forwarded to :class:`~dcm_gym.contacts.WrenchFeasibility`.
    """

    def __init__(self, robot, clearance: TorsoClearance, **kwargs) -> None:
        super().__init__(robot, **kwargs)
        self.clearance = clearance

    def feasible_batch(self, X, stance, W, backend: str | None = None) -> np.ndarray:
        """FEASIBLE (kinematic and dynamic) and the torso clear of the world, bool (k,)."""
        ok = super().feasible_batch(X, stance, W, backend=backend)
        if np.any(ok):
            idx = np.flatnonzero(ok)
            ok[idx] = self.clearance.clear(np.asarray(X, dtype=float)[idx], stance)
        return ok
