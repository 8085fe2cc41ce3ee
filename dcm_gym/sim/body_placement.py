"""Body-aware placement: move the VRP waypoints until the torso clears the world at g = 0.

g(V) of eq. (38) and its certificate see contact wrenches and reach, not the body. On a scene
with a hand rail beside the path (the generator's rails lie 0.25-0.35 m from the path's centre
line, inside the reach of a torso 0.34 m wide), a placement with g = 0 may lean the CoM towards
the rail so far that at every duration the chest meets it; the duration planner then has no
durations to offer ("no durations keep the torso clear").

:class:`TorsoAwareMargins` adds the torso to the certificate's margins (Section V's test of
every CoM waypoint hull ``Q_i`` of Algorithm 1): per waypoint,

    ``t_i(V) = max_{q in O_i(V)} (margin - c(q))``

over the hull's points ``q`` (its vertices ``O_i`` of Algorithm 1, linear in V through the
waypoint matrices of eqs. (24)-(28)), with ``c`` the torso's signed clearance
(:meth:`~dcm_gym.sim.clearance.TorsoClearance.signed_clearance`) in the stance of waypoint i.
Its margin is ``max(m_i(V), t_i(V))``: ``<= 0`` proves g(V) = 0 and a torso clear by
``margin`` at every hull point. The gradient of ``t_i`` is that of the worst point (Danskin),
``-dc/dq`` (central differences in the 3 coordinates of q, the only numerical derivative here)
times ``dq/dV`` (exact: the point's Algorithm-1 coefficients).

:func:`torso_aware_waypoints` minimizes those margins with the bundle method of
:func:`~dcm_gym.planning.descent.margin_descent`, from the placed V inside ``V_ini +- region``,
and returns the new waypoints only when they prove both.
"""

from __future__ import annotations

import numpy as np

from dcm_gym.errors import InvalidArgumentError
from dcm_gym.planning.margin_gradient import fold_coefficients

__all__ = ["TorsoAwareMargins", "torso_aware_waypoints", "TORSO_HULL_MARGIN"]

#: Clearance asked of the torso at the CoM hull points, m: the path between the waypoints
#: and the stance switches are not hull points, so the planner's path check needs room.
TORSO_HULL_MARGIN = 0.03

#: Step of the central differences of the signed clearance, m.
_STEP = 1e-5


class TorsoAwareMargins:
    """Certificate margins with the torso's clearance at the CoM hull points (module doc).

    Args:
        certificate: the scenario's :class:`~dcm_gym.planning.certificate.FeasibilityCertificate`.
        clearance: the scenario's :class:`~dcm_gym.sim.clearance.TorsoClearance`.
        margin: clearance asked of the torso at every hull point, m (>= 0).
    """

    def __init__(self, certificate, clearance, margin: float = TORSO_HULL_MARGIN) -> None:
        if not np.isfinite(margin) or margin < 0.0:
            raise InvalidArgumentError(f"margin: must be finite and >= 0 m, got {margin}")
        self.certificate = certificate
        self.clearance = clearance
        self.margin = float(margin)
        model = certificate.model
        self.n = model.n
        stances = model.scenario.stances
        #: per waypoint: its stance and its hull's coefficient vertices O_i^T (n + 2, M_i)
        self._hulls = [None] * model.n
        for group in model.stance_groups:
            for i in group.waypoints:
                self._hulls[int(i)] = (stances[group.stance], model.coefficient_vertices_T(i))

    def torso_margins(self, V) -> tuple[np.ndarray, list]:
        """``t_i(V)`` (n,) and, per waypoint, ``(point index, point)`` of its worst hull point."""
        V = self.certificate.model.validate(V)
        P = np.vstack([V, V[-1:], V[:1]])
        out = np.full(self.n, -np.inf)
        worst = [None] * self.n
        for i, hull in enumerate(self._hulls):
            if hull is None:
                continue
            stance, OT = hull
            Q = (P.T @ OT).T
            gap = self.margin - self.clearance.signed_clearance(Q, stance)
            m = int(np.argmax(gap))
            out[i] = float(gap[m])
            worst[i] = (m, Q[m])
        return out, worst

    def waypoint_margins(self, V) -> np.ndarray:
        """``max(m_i(V), t_i(V))`` per waypoint (n,): all ``<= 0`` proves g = 0, torso clear."""
        torso, _ = self.torso_margins(V)
        return np.maximum(self.certificate.waypoint_margins(V), torso)

    def margins_and_gradient(self, V) -> tuple[np.ndarray, np.ndarray]:
        """The margins (n,) and their (sub)gradient (n, n, 3), as the certificate's."""
        margins, jacobian = self.certificate.margins_and_gradient(V)
        torso, worst = self.torso_margins(V)
        n = self.n
        for i in np.flatnonzero(torso > margins):
            m, q = worst[i]
            stance, OT = self._hulls[i]
            probes = q + _STEP * np.vstack([np.eye(3), -np.eye(3)])
            c = self.clearance.signed_clearance(probes, stance)
            dc_dq = (c[:3] - c[3:]) / (2.0 * _STEP)
            margins[i] = torso[i]
            jacobian[i] = -np.outer(fold_coefficients(OT[:, m], n), dc_dq)
        return margins, jacobian


def torso_aware_waypoints(
    scenario,
    V,
    *,
    margin: float = TORSO_HULL_MARGIN,
    region: float = 0.3,
    max_iterations: int = 40,
):
    """Waypoints near V with g = 0 and the torso clear by ``margin`` at every hull point.

    The bundle method of :func:`~dcm_gym.planning.descent.margin_descent` on the margins of
    :class:`TorsoAwareMargins`, from V, inside ``V_ini +- region`` (the placements' box).

    Args:
        scenario: the scenario.
        V: the placed waypoints (n, 3), m.
        margin: clearance asked of the torso at the hull points, m (>= 0).
        region: half extent of the box around V_ini, m (> 0).
        max_iterations: the bundle method's steps, >= 1.

    Returns:
        ``(V', margins)`` when the margins at V' prove both (all ``<= 0``), else ``None``.
    """
    from dcm_gym.planning import margin_descent
    from dcm_gym.planning.certificate import certificate_for
    from dcm_gym.planning.costmodel import cost_model
    from dcm_gym.sim.clearance import torso_clearance

    model = cost_model(scenario)
    V = model.validate(V)
    margins = TorsoAwareMargins(certificate_for(model), torso_clearance(scenario, 0.0), margin)
    found = margin_descent(
        scenario,
        start=V,
        region=region,
        max_iterations=max_iterations,
        smooth_iterations=0,
        certificate=margins,
        cost_model=model,
    )
    final = margins.waypoint_margins(found.V)
    if not np.all(final <= 0.0):
        return None
    return found.V, final
