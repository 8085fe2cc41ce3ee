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

from typing import NamedTuple

import numpy as np

from dcm_gym._linalg import cross

__all__ = ["margins_and_gradient", "fold_coefficients"]


def fold_coefficients(coefficients: np.ndarray, n: int) -> np.ndarray:
    """Coefficients on ``P = [V; v_n; v_1]`` (n + 2,) as coefficients on V (n,)."""
    folded = coefficients[:n].copy()
    folded[n - 1] += coefficients[n]
    folded[0] += coefficients[n + 1]
    return folded


def _greedy_vertices(C: np.ndarray, lower: np.ndarray, capacity: np.ndarray, slack) -> np.ndarray:
    """Per row r, a maximizer of ``C[r] @ lambda`` over the bounded simplex, (rows, n + 2).

    The simplex is ``{lower_r <= lambda <= lower_r + capacity_r, sum = 1}``; the vertex is
    the greedy fill of :func:`~dcm_gym.planning.certificate.bounded_simplex_support` (the
    leftover mass ``slack_r`` to the largest coefficients first).
    """
    order = np.argsort(-C, axis=1, kind="stable")
    caps = np.take_along_axis(capacity, order, axis=1)
    fill = np.clip(slack[:, None] - (np.cumsum(caps, axis=1) - caps), 0.0, caps)
    lam = lower.copy()
    np.put_along_axis(lam, order, np.take_along_axis(lower, order, axis=1) + fill, axis=1)
    return lam


def _first_argmax(values: np.ndarray, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per run ``values[starts[j]:starts[j + 1]]``: its maximum and the first index attaining it."""
    best = np.maximum.reduceat(values, starts)
    run = np.repeat(np.arange(starts.size), np.diff(np.r_[starts, values.size]))
    index = np.arange(values.size)
    return best, np.minimum.reduceat(np.where(values == best[run], index, values.size), starts)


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


class _Layout(NamedTuple):
    """The wrench rows of every stance with a polytope, in the certificate's row order."""

    groups: tuple  # the certificate's stance groups that have wrench rows
    rows: np.ndarray  # (R, 7) every row's coefficients on [f; tau; -1]
    owner: np.ndarray  # (R,) each row's waypoint


def _layout(certificate) -> _Layout:
    """The certificate's :class:`_Layout`, built on first use."""
    cached = certificate.__dict__.get("_gradient_layout")
    if cached is not None:
        return cached
    groups, rows, owner = [], [], []
    for index, (group, wrench_rows) in enumerate(certificate._groups):
        table = None if wrench_rows is None else group.fused.row_table()
        if table is not None:
            groups.append(index)
            rows.append(np.tile(table.T, (group.waypoints.size, 1)))
            owner.append(np.repeat(group.waypoints, table.shape[1]))
    layout = _Layout(
        groups=tuple(groups),
        rows=np.vstack(rows) if rows else np.zeros((0, 7)),
        owner=np.concatenate(owner) if owner else np.zeros(0, dtype=np.intp),
    )
    certificate.__dict__["_gradient_layout"] = layout
    return layout


def _reach(certificate, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reach margins (n,), their hull points' coefficients on P (n, n + 2), d/dq (n, 3).

    Per waypoint, the worst hull point and contact, either limit: the nearest and farthest
    point per contact are the certificate's own reach terms, and only the winning contact's
    row is searched for the point itself.
    """
    n = certificate.n
    reach = np.full(n, -np.inf)
    coef, dq = np.zeros((n, n + 2)), np.zeros((n, 3))
    PTs = np.ascontiguousarray(P.T)[None]
    for group, _ in certificate._groups:
        vertices_T, starts = certificate._group_vertices(group)
        d, dist_sq, below, above = (a[0] for a in certificate._reach_terms(group, PTs))
        worst = np.maximum(below, above)  # (c, waypoints)
        contact = worst.argmax(axis=0)
        ends = np.r_[starts[1:], dist_sq.shape[1]]
        for j, i in enumerate(group.waypoints):
            cj = contact[j]
            segment = dist_sq[cj, starts[j] : ends[j]]
            low_side = below[cj, j] >= above[cj, j]
            m = starts[j] + int(np.argmin(segment) if low_side else np.argmax(segment))
            reach[i] = worst[cj, j]
            coef[i] = vertices_T[:, m]
            dq[i] = (-1.0 if low_side else 1.0) * d[cj, :, m] / max(np.sqrt(dist_sq[cj, m]), 1e-12)
    return reach, coef, dq


def margins_and_gradient(certificate, V) -> tuple[np.ndarray, np.ndarray]:
    """Margins (n,) and their Jacobian (n, n, 3): ``J[i, j]`` is ``d m_i / d v_j``.

    The margins are those of
    :meth:`~dcm_gym.planning.certificate.FeasibilityCertificate.waypoint_margins` (the same
    quantities, formed for every waypoint at once, equal up to rounding); each margin's
    maximizer (the worst hull point and contact, or the active wrench row and its
    greedy-fill vertex) gives its gradient. A waypoint whose stance has no wrench polytope
    (tested point by point) contributes a constant wrench term (1 or none), with zero
    gradient.

    Raises:
        ShapeError, NonFiniteError: bad V.
    """
    model = certificate.model
    V = model.validate(V)
    n = model.n
    P = np.vstack([V, V[-1:], V[:1]])  # (n + 2, 3): P = [V; xi_f; x_s]
    robot = model.robot
    k = robot.mass / robot.b**2 / robot.weight
    c = robot.mass * robot.gravity / robot.weight
    layout = _layout(certificate)
    reach, coef, dq = _reach(certificate, P)
    dv = np.zeros((n, 3))
    value = reach
    if layout.owner.size:
        # wrench: row value lambda @ C + h over Lambda_i, the wrench (37) affine in q
        basis = certificate._basis(n)
        w = model.origin_wrenches(basis, basis - np.repeat(V, 4, axis=0)).reshape(n, 4, 7)
        at = np.einsum("rdk,rk->rd", w[layout.owner], layout.rows)  # at q = 0, e_x, e_y, e_z
        C = (at[:, 1:] - at[:, :1]) @ P.T  # (R, n + 2)
        rows = certificate._row_table(layout.groups)
        best, r_star = _first_argmax(
            certificate._row_values(C[None], at[None, :, 0], rows)[0], rows.starts
        )
        lam = _greedy_vertices(
            C[r_star], rows.lower[r_star], rows.capacity[r_star], rows.slack[r_star, 0]
        )
        a_f, a_tau = layout.rows[r_star, :3], layout.rows[r_star, 3:6]
        v, q = V[rows.waypoints], lam @ P
        wrench = np.full(n, -np.inf)
        wrench[rows.waypoints] = best - certificate.limit
        active = wrench[rows.waypoints] > reach[rows.waypoints]  # the row sets the margin
        i = rows.waypoints[active]
        value = np.maximum(reach, wrench)
        coef[i] = lam[active]
        e_z = np.array([0.0, 0.0, 1.0])
        dq[i] = (k * a_f + k * cross(a_tau, v) + c * cross(e_z, a_tau))[active]
        dv[i] = (-k * a_f + k * cross(q, a_tau))[active]
    wrench_only = _pointwise_wrench(model, model.stance_groups, P)  # stances without rows
    constant = wrench_only > value  # a failed point of a stance without a polytope
    value = np.where(constant, wrench_only, value)
    folded = coef[:, :n].copy()
    folded[:, n - 1] += coef[:, n]
    folded[:, 0] += coef[:, n + 1]
    jacobian = folded[:, :, None] * dq[:, None, :]
    jacobian[np.arange(n), np.arange(n)] += dv
    jacobian[constant] = 0.0
    return value + certificate.safety, jacobian
