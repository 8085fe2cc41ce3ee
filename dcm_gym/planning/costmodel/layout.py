"""The stance-group layout of a cost model: per stance, its waypoints, rows, polytope and reach.

The waypoints of one stance share the check FEASIBLE(q, sigma_s, w) of the CoM wrench
``w = [m (q - v_i) / b^2 - m g; 0]`` (37): the same contacts, reach limits and wrench polytope.
:class:`~dcm_gym.planning.costmodel.CostModel` therefore stacks the Algorithm-1 points of g(V)
(38) stance by stance (within a stance, one waypoint after another) and describes each group
by a :class:`StanceGroup`: the stance index, its waypoints, its rows of the stacked points, its
:class:`FusedStance` (the polytope rows of the fused test, moved to the world origin) and its
:class:`StanceReach` (contact positions and CoM-to-contact distance limits). The certificate
(:mod:`dcm_gym.planning.certificate`) and the margin gradients read this layout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["FusedStance", "StanceGroup", "StanceReach", "fused_stance", "stance_reach"]


@dataclass(frozen=True, eq=False)
class StanceReach:
    """A stance's contact positions and reach limits, as the CoM distance tests use them.

    Attributes:
        positions: contact positions (c, 3), m, C-contiguous.
        positions_T: the same, transposed (3, c), C-contiguous.
        positions_sq: squared norms of the positions (c,).
        low, high: CoM-to-contact distance limits of each contact's kind (c,), m.
        low_sq, high_sq: their squares (c,).
    """

    positions: np.ndarray
    positions_T: np.ndarray
    positions_sq: np.ndarray
    low: np.ndarray
    high: np.ndarray
    low_sq: np.ndarray
    high_sq: np.ndarray

    def __getitem__(self, key: str) -> np.ndarray:
        """The field ``key``, as the former dict of :func:`stance_reach` gave it."""
        if key not in self.__dataclass_fields__:
            raise KeyError(key)
        return getattr(self, key)


def stance_reach(stance, reach) -> StanceReach:
    """A stance's contact positions and reach limits.

    Args:
        stance: the stance (its ``contacts``, each with ``position`` and ``kind``).
        reach: the robot's ``{kind: (low, high)}`` CoM-to-contact distance limits, m.

    Returns:
        The :class:`StanceReach`.
    """
    contacts = list(stance.contacts)
    positions = np.array([c.position for c in contacts], dtype=np.float64).reshape(-1, 3)
    positions_T = np.ascontiguousarray(positions.T)
    low = np.array([reach[c.kind][0] for c in contacts], dtype=np.float64)
    high = np.array([reach[c.kind][1] for c in contacts], dtype=np.float64)
    return StanceReach(
        positions=np.ascontiguousarray(positions_T.T),
        positions_T=positions_T,
        positions_sq=np.sum(positions**2, axis=1),
        low=low,
        high=high,
        low_sq=low**2,
        high_sq=high**2,
    )


@dataclass(frozen=True, eq=False)
class FusedStance:
    """Per-stance constants of the fused batch test: polytope rows about the world origin.

    The rows test the normalized wrench about the polytope's reference ``p_ref``,
    ``w_ref = T w0``, where ``w0 = [f; q x f] / (m g)`` is the wrench about the world origin
    (``tau_ref = q x f - p_ref x f``, torques over the polytope's torque scale); the move
    ``T`` is folded into the rows.

    Attributes:
        Ab: augmented inequality rows (7, r): ``[w0, -1] @ Ab = A w_ref - b``.
        b: inequality offsets (r,) (no inequality rows when empty).
        E: equality rows on w0 (6, e): ``w0 @ E = E w_ref``.
        e: equality offsets (e,) (no equality rows when empty).
        force_rows, torque_rows: every row (inequalities, then each equality as the two
            inequalities ``+-(E w - e) <= tolerance``) as a function of ``[f; q x f]``
            (normalized): value ``f @ force_rows.T + tau @ torque_rows.T - offsets``, (R, 3).
        offsets: the offsets of those rows (R,).
        reach: the stance's :class:`StanceReach`.
    """

    Ab: np.ndarray
    b: np.ndarray
    E: np.ndarray
    e: np.ndarray
    force_rows: np.ndarray
    torque_rows: np.ndarray
    offsets: np.ndarray
    reach: StanceReach

    def row_table(self) -> np.ndarray | None:
        """Every row as one (7, r) matrix on the origin wrench ``[f; tau; -1]`` (normalized).

        The inequality rows ``Ab``, then the equality rows ``E w = e`` as the two inequalities
        ``+-(E w - e)``; None when the stance has no row at all (its cone is the whole space).
        """
        parts = [self.Ab] if self.b.size else []
        if self.e.size:
            equality = np.vstack([self.E, self.e[None, :]])
            parts += [equality, -equality]
        return np.hstack(parts) if parts else None

    def __getitem__(self, key: str) -> np.ndarray:
        """The field ``key`` (or the reach field), as the former per-stance dict gave it."""
        if key in self.__dataclass_fields__ and key != "reach":
            return getattr(self, key)
        return self.reach[key]


def fused_stance(stance, feasibility, reach: StanceReach) -> FusedStance | None:
    """The :class:`FusedStance` of a stance, or ``None`` without a usable polytope.

    ``None`` when the stance's polytope cannot be built (too many bounded-force contacts) or
    was built for another weight; that stance then falls back to one piqp QP per point.

    Args:
        stance: the stance.
        feasibility: the scenario's ``WrenchFeasibility`` (its polytopes and robot).
        reach: the stance's :class:`StanceReach`.
    """
    from dcm_gym.errors import SolverError

    try:
        polytope = feasibility.polytope(stance)
    except SolverError:
        return None
    if polytope is None:
        return None
    if not np.isclose(float(polytope.weight), feasibility.robot.weight, rtol=1e-12, atol=0.0):
        return None
    ref = np.asarray(polytope.reference, dtype=np.float64)
    scale = float(polytope.torque_scale)
    T = np.eye(6)
    T[3:, :3] = -np.array([[0, -ref[2], ref[1]], [ref[2], 0, -ref[0]], [-ref[1], ref[0], 0]])
    T[3:, :] /= scale
    A, b = np.asarray(polytope.A, dtype=np.float64), np.asarray(polytope.b, dtype=np.float64)
    E, e = np.asarray(polytope.E, dtype=np.float64), np.asarray(polytope.e, dtype=np.float64)
    Ab = np.ascontiguousarray(np.vstack([(A @ T).T, b[None, :]]))
    Et = np.ascontiguousarray((E @ T).T)
    rows = np.hstack([Ab[:6], Et, -Et]).T if e.size else Ab[:6].T
    offsets = np.concatenate([b, e, -e]) if e.size else b.copy()
    return FusedStance(
        Ab=Ab,
        b=b,
        E=Et,
        e=e,
        force_rows=np.ascontiguousarray(rows[:, :3]),
        torque_rows=np.ascontiguousarray(rows[:, 3:]),
        offsets=offsets,
        reach=reach,
    )


@dataclass(frozen=True, eq=False)
class StanceGroup:
    """One stance with waypoints, as :attr:`CostModel.stance_groups` lists it.

    Attributes:
        stance: index of the stance in ``scenario.stances``.
        waypoints: its waypoints, ascending int64 (w,).
        rows: its rows of the stacked Algorithm-1 points (``CostModel.group_points``), or
            ``None`` for a model without them (``points="vertices"``).
        fused: its :class:`FusedStance`, or ``None`` when the model's backend is not
            ``"batch"`` or the stance has no usable polytope (checked point by point by piqp).
        reach: its :class:`StanceReach`.
    """

    stance: int
    waypoints: np.ndarray
    rows: slice | None
    fused: FusedStance | None
    reach: StanceReach
