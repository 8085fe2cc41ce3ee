"""Torso clearance: keep the planned CoM where the robot's torso does not meet the world.

g(V) of eq. (38) and the duration planner judge contact wrenches and reach at CoM points; they
do not see the body. A plan may therefore lean the CoM towards a hand support so far that the
chest or pelvis presses on the rail or wall under the hand. :class:`TorsoClearance` checks, for
CoM points, whether the humanoid's torso boxes (upright, at their standing offset from the
CoM, :meth:`~dcm_gym.sim.spec.HumanoidSpec.torso_boxes`) keep ``margin`` from every solid
of the simulated world (:func:`~dcm_gym.sim.world.world_solids`, the same bodies PyBullet gets),
with the separating-axis test for boxes and the box-point distance for spheres.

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
from dcm_gym.sim.world import world_solids

__all__ = ["TorsoClearance", "BodyAwareFeasibility", "torso_clearance"]


class TorsoClearance:
    """Does the upright torso keep a margin from the world's solids at given CoM points?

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
        #: torso CoM above the whole-body CoM in the standing pose, (3,) m
        self.lift = np.array([0.0, 0.0, spec.hip_height + spec.torso_offset - spec.com_height])
        lift = float(self.lift[2])
        self.boxes = [
            (np.asarray(centre, dtype=float) + [0.0, 0.0, lift], np.asarray(half, dtype=float))
            for centre, half in spec.torso_boxes()
        ]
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

    def clear(self, com) -> np.ndarray:
        """True where the torso keeps the margin from every solid, bool (k,).

        Args:
            com: CoM points (k, 3) or (3,), m.
        """
        raw = as_float_array("com", com)
        points = as_float_array("com", raw.reshape(1, 3) if raw.shape == (3,) else raw, (None, 3))
        ok = np.ones(points.shape[0], dtype=bool)
        for (offset, half), box_axes in zip(self.boxes, self._axes, strict=True):
            centres = points + offset
            for solid, axes in zip(self.solids, box_axes, strict=True):
                if solid.kind == "sphere":
                    outside = np.maximum(np.abs(solid.center - centres) - half, 0.0)
                    ok &= np.linalg.norm(outside, axis=1) >= solid.radius + self.margin
                else:
                    ok &= _separated(centres, solid, axes, self.margin)
        return ok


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


def _separated(centres: np.ndarray, solid, axes, margin: float) -> np.ndarray:
    """Separating-axis test of axis-aligned boxes (centres (k, 3)) and an oriented box.

    True where some axis of ``axes`` (from :func:`_separating_axes`: the 3 world axes, the 3
    box axes, their 9 cross products) separates the two boxes by at least ``margin``.
    """
    A, reach = axes
    delta = centres - np.asarray(solid.center, dtype=float)
    return np.any(np.abs(delta @ A.T) >= reach + margin, axis=1)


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
            ok[idx] = self.clearance.clear(np.asarray(X, dtype=float)[idx])
        return ok
