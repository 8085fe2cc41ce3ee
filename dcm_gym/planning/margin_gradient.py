"""Exact (sub)gradients of the certificate margins with respect to the VRP waypoints V.

Each margin of :meth:`FeasibilityCertificate.waypoint_margins` is a maximum of finitely many
smooth functions of V (:mod:`dcm_gym.planning.certificate`):

- wrench rows: ``R_r(q, v_i)`` over the vertices ``lambda`` of the bounded simplex
  ``Lambda_i`` (Algorithm 1), with the CoM ``q = lambda @ P`` and ``P = [V; xi_f; x_s] = S V``
  linear in V (``xi_f = v_n``, ``x_s = v_1``, the waypoint matrices of eqs. (24)-(28) fixed by
  the coefficient bounds). The wrench of (37), ``f = k (q - v_i) + c e_z`` and
  ``tau = q x f = k v_i x q + c q x e_z`` (``k = m / (b^2 m g)``, ``c = 1`` in units of the
  weight), makes a row ``R = a_f . f + a_tau . tau - a_0`` with

      ``dR/dq = k a_f + k (a_tau x v_i) + c (e_z x a_tau)``,
      ``dR/dv_i = -k a_f + k (q x a_tau)``;

- reach limits: ``low - |q_m - p_c|`` and ``|q_m - p_c| - high`` over the hull points q_m
  and contacts c, with ``d|q - p|/dq = (q - p) / |q - p|``.

By Danskin's theorem the gradient of the function that attains the maximum (the active row
and the greedy-fill vertex that attains its support, or the active point and contact) is the
margin's gradient wherever that maximizer is unique, and a subgradient (a member of the
Clarke generalized gradient: the directional derivative in every direction is at least its
dot product) where several tie.
"""

from __future__ import annotations

import numpy as np

__all__ = ["margins_and_gradient", "fold_coefficients"]


def fold_coefficients(coefficients: np.ndarray, n: int) -> np.ndarray:
    """Coefficients on ``P = [V; v_n; v_1]`` (n + 2,) as coefficients on V (n,)."""
    folded = coefficients[:n].copy()
    folded[n - 1] += coefficients[n]
    folded[0] += coefficients[n + 1]
    return folded


def _greedy_vertex(c: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The vertex of ``{lower <= lambda <= upper, sum = 1}`` that maximizes ``c @ lambda``."""
    lam = lower.copy()
    slack = 1.0 - lower.sum()
    for k in np.argsort(-c, kind="stable"):
        if slack <= 0.0:
            break
        add = min(max(upper[k] - lower[k], 0.0), slack)
        lam[k] += add
        slack -= add
    return lam


def _pointwise_wrench(model, groups, P: np.ndarray) -> np.ndarray:
    """Wrench terms of waypoints whose stance has no polytope: 1 if a point fails, else -inf."""
    out = np.full(model.n, -np.inf)
    for group in groups:
        if group.fused is not None:
            continue
        stance = model.scenario.stances[group.stance]
        q, relative, owner = model.group_points(group, P)
        ok = model.check(q, relative, stance, "qp")
        failed = np.bincount(owner, weights=1.0 - ok, minlength=model.n)
        waypoints = group.waypoints
        out[waypoints] = np.where(failed[waypoints] > 0, 1.0, -np.inf)
    return out


def margins_and_gradient(certificate, V) -> tuple[np.ndarray, np.ndarray]:
    """Margins (n,) and their Jacobian (n, n, 3): ``J[i, j]`` is ``d m_i / d v_j``.

    The margins equal :meth:`~dcm_gym.planning.certificate.FeasibilityCertificate.waypoint_margins`.
    A waypoint whose stance has no wrench polytope (tested point by point) contributes a
    constant wrench term (1 or none), with zero gradient.

    Raises:
        ShapeError, NonFiniteError: bad V.
    """
    model = certificate.model
    V = model.validate(V)
    n = model.n
    P = np.vstack([V, V[-1:], V[:1]])
    robot = model.robot
    k = robot.mass / robot.b**2 / robot.weight
    c = robot.mass * robot.gravity / robot.weight
    e_z = np.array([0.0, 0.0, 1.0])
    margins = np.full(n, -np.inf)
    jacobian = np.zeros((n, n, 3))
    groups = model.stance_groups  # the model's StanceGroup layout
    wrench_only = _pointwise_wrench(model, groups, P)  # stances without a polytope
    for group in groups:
        reach = group.reach
        positions = reach.positions_T.T  # (c, 3)
        table = None if group.fused is None else group.fused.row_table()
        for i in group.waypoints:
            OT = model.coefficient_vertices_T(i)  # (n + 2, M_i)
            Q = (P.T @ OT).T  # (M_i, 3)
            # reach: the worst point and contact, either limit
            d = Q[:, None, :] - positions[None, :, :]  # (M, c, 3)
            dist = np.sqrt(np.maximum(np.einsum("mcd,mcd->mc", d, d), 0.0))
            low = reach.low[None, :] - dist
            high = dist - reach.high[None, :]
            use_low = low >= high
            worst = np.where(use_low, low, high)
            m_star, c_star = np.unravel_index(int(np.argmax(worst)), worst.shape)
            value = float(worst[m_star, c_star])
            sign = -1.0 if use_low[m_star, c_star] else 1.0
            distance = max(dist[m_star, c_star], 1e-12)
            dq = sign * d[m_star, c_star] / distance
            gradient = np.outer(fold_coefficients(OT[:, m_star], n), dq)
            if table is not None:
                v = P[i]
                # row value at q: h + q @ G, with w(q) = [f; q x f; -1] affine in q
                basis = np.vstack([np.zeros(3), np.eye(3)])
                w = model.origin_wrenches(basis, basis - v)  # (4, 7)
                values = w @ table  # (4, r)
                h, G = values[0], values[1:] - values[:1]
                C = P @ G  # (n + 2, r)
                lower, upper = model.lower[i], model.upper[i]
                capacity = np.maximum(upper - lower, 0.0)
                slack = max(1.0 - lower.sum(), 0.0)
                order = np.argsort(-C, axis=0)
                ranked = np.take_along_axis(C, order, axis=0)
                caps = capacity[order]
                fill = np.clip(slack - (np.cumsum(caps, axis=0) - caps), 0.0, caps)
                support = lower @ C + np.einsum("kr,kr->r", ranked, fill) + h
                r = int(np.argmax(support))
                wrench = float(support[r]) - certificate.limit
                if wrench > value:
                    value = wrench
                    lam = _greedy_vertex(C[:, r], lower, upper)
                    q = lam @ P
                    a_f, a_tau = table[:3, r], table[3:6, r]
                    dR_dq = k * a_f + k * np.cross(a_tau, v) + c * np.cross(e_z, a_tau)
                    dR_dv = -k * a_f + k * np.cross(q, a_tau)
                    gradient = np.outer(fold_coefficients(lam, n), dR_dq)
                    gradient[i] += dR_dv
            if wrench_only[i] > value:
                value, gradient = float(wrench_only[i]), np.zeros((n, 3))
            margins[i] = value + certificate.safety
            jacobian[i] = gradient
    return margins, jacobian
