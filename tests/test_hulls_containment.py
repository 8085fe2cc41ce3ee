"""The paper's claim (Section IV): X_i ⊂ H_{x_i} ⊂ H_x, on random plans and durations."""

from __future__ import annotations

import numpy as np
import pytest

from dcm_gym.dcm import Smoothstep, time_constant, waypoint_matrices
from dcm_gym.hulls import (
    bounded_hull_points,
    bounded_hull_vertices,
    com_coefficient_bounds,
    com_waypoint_hull_points,
    hull_volume,
    points_in_hull,
    trajectory_hull_points,
)

B0 = time_constant(0.9)


def random_plan(rng, n, flat):
    V = np.cumsum(rng.normal(scale=0.15, size=(n, 3)), axis=0)
    V[:, 2] = 0.9 if flat else 0.9 + 0.05 * rng.normal(size=n)
    xi_f = V[-1] + (0.0 if flat else 0.02) * rng.normal(size=3)
    x_s = V[0] + (0.0 if flat else 0.02) * rng.normal(size=3)
    if flat:
        xi_f[2] = x_s[2] = 0.9
    return V, xi_f, x_s


@pytest.mark.parametrize(
    ("n", "order", "flat"), [(3, 5, False), (5, 3, True), (7, 5, False), (7, 7, True)]
)
def test_waypoints_inside_their_bounded_hulls(n, order, flat):
    rng = np.random.default_rng(n + order)
    lower, upper = com_coefficient_bounds(n, B0, Smoothstep(order))
    for _ in range(5):
        V, xi_f, x_s = random_plan(rng, n, flat)
        hulls = com_waypoint_hull_points(V, xi_f, x_s, lower, upper)
        H_x = trajectory_hull_points(V, xi_f, x_s)
        stacked = np.vstack([V, xi_f, x_s])
        T = np.exp(rng.uniform(np.log(0.1), np.log(10.0), size=(20, n - 1)))
        T[0], T[1] = 0.1, 10.0
        X = np.array([waypoint_matrices(t, B0, Smoothstep(order))[1] @ stacked for t in T])
        for i in range(n):
            assert np.all(points_in_hull(X[:, i], hulls[i], tol=1e-9)), (i, X[:, i])
            assert np.all(points_in_hull(hulls[i], H_x, tol=1e-9))
        np.testing.assert_allclose(hulls[0], [x_s])
        if not flat:
            assert 0.0 < hull_volume(hulls[1]) < hull_volume(H_x)
        else:
            assert hull_volume(hulls[1]) == 0.0


def test_fast_vertices_match_algorithm1_on_com_hulls():
    rng = np.random.default_rng(3)
    n = 12  # N = 14 coefficients: 14 * 2^13 candidates for Algorithm 1
    lower, upper = com_coefficient_bounds(n, B0, Smoothstep(5))
    for flat in (False, True):
        V, xi_f, x_s = random_plan(rng, n, flat)
        P = np.vstack([V, xi_f, x_s])
        for i in (1, 6, n - 1):
            reference = bounded_hull_points(P, lower[i], upper[i])
            fast = bounded_hull_vertices(P, lower[i], upper[i])
            assert np.all(points_in_hull(reference, fast, tol=1e-9))
            assert np.all(points_in_hull(fast, reference, tol=1e-9))
            assert hull_volume(fast) == pytest.approx(hull_volume(reference), rel=1e-9, abs=1e-15)
            assert len(fast) < len(reference)
