"""A smoothed g(V) of eq. (38) with its exact gradient: per-point violations through sigmoids.

g(V) counts, per waypoint i, the share of the hull points ``q_m = lambda_m @ P`` of ``Q_i``
(Algorithm 1, ``P = [V; xi_f; x_s]``) that fail FEASIBLE of (37). A point's *violation* is the
largest of its polytope rows ``R_r(q_m, u_m)`` minus the tolerance, with ``u_m = q_m - v_i``,
and of its reach-limit excesses (``low - |q_m - p_c|``, ``|q_m - p_c| - high``); the point
fails exactly when it is positive (the batch cost model's decision). In terms of ``q`` and
``u`` the wrench of (37) is ``f = k u + c e_z``, ``tau = q x f = k q x u + c q x e_z``, so a
row ``R = a_f . f + a_tau . tau - a_0`` has

    ``dR/du = k a_f + k (a_tau x q)`` and ``dR/dq = k (u x a_tau) + c (e_z x a_tau)``,

and both q and u are linear in V. Replacing each point's 0/1 verdict by
``sigmoid(violation / temperature)`` and adding ``hinge * max(violation, 0)`` (so that a hull
deep in the infeasible set still has a slope) gives

    ``G(V) = sum_i mean_m [sigmoid(r_m / T) + hinge * max(r_m, 0)]``

whose gradient is the sum of the active rows' gradients weighted by the sigmoid's slope. As
T -> 0 the sigmoid term tends to g(V). Stances without a wrench polytope (tested point by
point with QPs) enter with their reach terms only.
"""

from __future__ import annotations

import numpy as np

from dcm_gym._linalg import cross

__all__ = ["SmoothedCost", "smoothed_cost"]


def _reach(reach, Q: np.ndarray):
    """Per point: the worst reach excess (m) and its gradient in q, (K,), (K, 3).

    ``reach`` is the stance's :class:`~dcm_gym.planning.costmodel.layout.StanceReach`.
    """
    d = Q[:, None, :] - reach.positions[None, :, :]
    dist = np.sqrt(np.maximum(np.einsum("kcd,kcd->kc", d, d), 1e-24))
    low = reach.low[None, :] - dist
    high = dist - reach.high[None, :]
    use_low = low >= high
    worst = np.where(use_low, low, high)
    c = np.argmax(worst, axis=1)
    k = np.arange(Q.shape[0])
    sign = np.where(use_low[k, c], -1.0, 1.0)
    return worst[k, c], sign[:, None] * d[k, c] / dist[k, c][:, None]


class SmoothedCost:
    """G(V) and its gradient on a fixed subset of each waypoint's hull points.

    Args:
        model: a :class:`dcm_gym.planning.CostModel` (``points="algorithm1"``, batch backend).
        max_points: hull points kept per waypoint (evenly spaced in Algorithm 1's order; all
            of them when a hull has fewer), so that one evaluation costs at most
            ``n * max_points`` points whatever the scene; None keeps every point (then
            ``g_hat`` is g(V) of (38) exactly).
    """

    def __init__(self, model, max_points: int | None = 400) -> None:
        from dcm_gym.errors import InvalidArgumentError

        if max_points is not None and (isinstance(max_points, bool) or int(max_points) < 1):
            raise InvalidArgumentError(f"max_points: must be >= 1 or None, got {max_points}")
        self.model = model
        self.groups = []
        self.complete = True
        for group in model.stance_groups:
            A, R = [], []
            for i in group.waypoints:
                vertices = model.coefficient_vertices_T(int(i)).T  # (M_i, n + 2)
                if max_points is not None and vertices.shape[0] > max_points:
                    keep = np.linspace(0, vertices.shape[0] - 1, int(max_points)).astype(int)
                    vertices = vertices[keep]
                    self.complete = False
                relative = np.array(vertices, dtype=np.float64)
                relative[:, int(i)] -= 1.0  # q - v_i = (O - e_i) @ P
                A.append(vertices)
                R.append((relative, 1.0 / vertices.shape[0]))
            self.groups.append(
                {
                    "stance": group.stance,
                    "A": np.vstack(A),
                    "R": np.vstack([r for r, _ in R]),
                    "share": np.concatenate([np.full(r.shape[0], w) for r, w in R]),
                    "table": None if group.fused is None else group.fused.row_table(),
                    "reach": group.reach,
                }
            )

    def __call__(self, V, temperature: float = 0.005, hinge: float = 1.0):
        """``(G(V), dG/dV (n, 3), g_hat)``; see :func:`smoothed_cost`."""
        return _evaluate(self, V, temperature, hinge)


def smoothed_cost(model, V, temperature: float = 0.005, hinge: float = 1.0):
    """``(G(V), dG/dV (n, 3), g_hat)`` over every hull point of a cost model.

    ``g_hat`` is the count of points with a positive violation, per waypoint share, summed:
    g(V) of (38) wherever every stance has a polytope.

    Args:
        model: a :class:`dcm_gym.planning.CostModel` (``points="algorithm1"``, batch).
        V: (n, 3) waypoints, m.
        temperature: T of the sigmoids, in the violations' units (weight, m), > 0.
        hinge: weight of the hinge term, >= 0.
    """
    return _evaluate(SmoothedCost(model, max_points=None), V, temperature, hinge)


def _evaluate(smoothed: SmoothedCost, V, temperature: float, hinge: float):
    model = smoothed.model
    V = model.validate(V)
    n = model.n
    P = np.vstack([V, V[-1:], V[:1]])
    robot = model.robot
    k = robot.mass / robot.b**2 / robot.weight
    c = robot.mass * robot.gravity / robot.weight
    e_z = np.array([0.0, 0.0, 1.0])
    limit = model.feasibility.absolute_tolerance / robot.weight
    value, g_hat = 0.0, 0.0
    grad_P = np.zeros_like(P)
    for group in smoothed.groups:
        A_rows, R_rows, share = group["A"], group["R"], group["share"]
        Q, U = A_rows @ P, R_rows @ P
        violation, dq = _reach(group["reach"], Q)
        du = np.zeros_like(dq)
        table = group["table"]
        if table is not None:  # stances without a polytope enter with their reach only
            values = model.origin_wrenches(Q, U) @ table
            r = np.argmax(values, axis=1)
            wrench = values[np.arange(Q.shape[0]), r] - limit
            use = wrench > violation
            if np.any(use):
                a = table[:, r[use]].T  # (K', 7)
                a_f, a_tau = a[:, :3], a[:, 3:6]
                du[use] = k * a_f + k * cross(a_tau, Q[use])
                dq[use] = k * cross(U[use], a_tau) + c * cross(e_z, a_tau)
                violation = np.where(use, wrench, violation)
        z = np.clip(violation / temperature, -60.0, 60.0)
        sig = 1.0 / (1.0 + np.exp(-z))
        value += float(np.sum(share * (sig + hinge * np.maximum(violation, 0.0))))
        g_hat += float(np.sum(share * (violation > 0.0)))
        slope = share * (sig * (1.0 - sig) / temperature + hinge * (violation > 0.0))
        grad_P += A_rows.T @ (slope[:, None] * dq) + R_rows.T @ (slope[:, None] * du)
    grad = grad_P[:n].copy()
    grad[n - 1] += grad_P[n]
    grad[0] += grad_P[n + 1]
    return value, grad, g_hat
