"""hull_volume and points_in_hull against closed forms and a linear-program membership test."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from dcm_gym.errors import InvalidArgumentError, NonFiniteError, ShapeError
from dcm_gym.hulls import WaypointHulls, com_waypoint_hull_points, hull_volume, points_in_hull


def lp_member(x, hull_points):
    """x is a convex combination of hull_points (LP feasibility, with a small slack)."""
    m = len(hull_points)
    A_eq = np.vstack([hull_points.T, np.ones((1, m))])
    res = linprog(np.zeros(m), A_eq=A_eq, b_eq=np.append(x, 1.0), bounds=[(0, None)] * m)
    return res.status == 0


def test_volumes_closed_form():
    cube = np.array(list(itertools.product([0.0, 2.0], repeat=3)))
    assert hull_volume(cube) == pytest.approx(8.0)
    tetra = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    assert hull_volume(tetra) == pytest.approx(1.0 / 6.0)
    assert hull_volume(np.array([[0, 0.0], [1, 0], [0, 1]])) == pytest.approx(0.5)


def test_degenerate_volumes_are_zero():
    rng = np.random.default_rng(0)
    flat = rng.normal(size=(20, 3))
    flat[:, 2] = 0.9
    assert hull_volume(flat) == 0.0
    line = np.outer(rng.normal(size=10), [1.0, 2.0, 3.0])
    assert hull_volume(line) == 0.0
    assert hull_volume(np.ones((5, 3))) == 0.0
    assert hull_volume(rng.normal(size=(3, 3))) == 0.0
    assert hull_volume(np.ones((1, 3))) == 0.0


@settings(max_examples=25, deadline=None)
@given(
    st.sampled_from(["full", "flat", "line", "point"]),
    st.integers(min_value=0, max_value=2**31 - 1),
)
def test_points_in_hull_matches_linear_program(kind, seed):
    rng = np.random.default_rng(seed)
    hull = rng.normal(size=(8, 3))
    if kind == "flat":
        hull[:, 2] = 0.5
    elif kind == "line":
        hull = np.outer(rng.normal(size=8), [0.3, -1.0, 2.0])
    elif kind == "point":
        hull = np.tile(rng.normal(size=3), (8, 1))
    # query points: convex combinations (inside), pushed outward copies, random points
    weights = rng.dirichlet(np.ones(len(hull)), size=10)
    inside = weights @ hull
    centre = hull.mean(axis=0)
    outside = centre + 3.0 * (hull[:5] - centre) + 0.1 * rng.normal(size=(5, 3))
    queries = np.vstack([inside, outside, rng.normal(size=(5, 3)), hull])
    result = points_in_hull(queries, hull, tol=1e-9)
    assert np.all(result[:10])
    assert np.all(result[-len(hull) :])
    middle = slice(10, len(queries) - len(hull))
    for q, got in zip(queries[middle], result[middle], strict=True):
        assert got == lp_member(q, hull)


def test_points_in_hull_tolerance():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]])
    q = np.array([[0.5, 0.5, 1e-12], [0.5, 0.5, 1e-3], [1.0 + 1e-12, 0.5, 0.0]])
    np.testing.assert_array_equal(points_in_hull(q, square, tol=1e-9), [True, False, True])


def test_waypoint_hulls_are_one_matrix_product():
    rng = np.random.default_rng(1)
    n = 4
    lower = np.zeros((n, n + 2))
    upper = np.full((n, n + 2), 0.6)
    lower[0], upper[0] = 0.0, 0.0
    lower[0, -1] = upper[0, -1] = 1.0
    V, xi_f, x_s = rng.normal(size=(n, 3)), rng.normal(size=3), rng.normal(size=3)
    hulls = WaypointHulls(lower, upper)
    points = com_waypoint_hull_points(V, xi_f, x_s, lower, upper)
    assert len(points) == n
    np.testing.assert_allclose(points[0], [x_s])
    stacked = np.vstack([V, xi_f, x_s])
    for vertices, Q in zip(hulls.coefficient_vertices, points, strict=True):
        np.testing.assert_allclose(Q, vertices @ stacked)


def test_bad_input():
    with pytest.raises(ShapeError, match="points"):
        points_in_hull(np.zeros((2, 2)), np.zeros((3, 3)))
    with pytest.raises(ShapeError, match="hull_points"):
        points_in_hull(np.zeros((2, 3)), np.zeros((0, 3)))
    with pytest.raises(NonFiniteError, match="points"):
        hull_volume(np.array([[np.nan, 0, 0]]))
    with pytest.raises(InvalidArgumentError, match="tol"):
        points_in_hull(np.zeros((1, 3)), np.ones((2, 3)), tol=np.nan)
    n = 3
    with pytest.raises(ShapeError, match="lower"):
        com_waypoint_hull_points(
            np.zeros((n, 3)), np.zeros(3), np.zeros(3), np.zeros((n, n)), np.ones((n, n))
        )
    with pytest.raises(ShapeError, match="V"):
        com_waypoint_hull_points(
            np.zeros((n + 1, 3)),
            np.zeros(3),
            np.zeros(3),
            np.zeros((n, n + 2)),
            np.ones((n, n + 2)),
        )
    with pytest.raises(ShapeError, match="xi_f"):
        com_waypoint_hull_points(
            np.zeros((n, 3)), np.zeros(2), np.zeros(3), np.zeros((n, n + 2)), np.ones((n, n + 2))
        )


def test_waypoint_hulls_cache_rows():
    n = 3
    lower = np.zeros((n, n + 2))
    upper = np.full((n, n + 2), 0.7)
    lower[0], upper[0] = 0.0, 0.0
    lower[0, -1] = upper[0, -1] = 1.0
    first = WaypointHulls(lower, upper).coefficient_vertices
    second = WaypointHulls(lower.copy(), upper.copy()).coefficient_vertices
    for a, b in zip(first, second, strict=True):
        assert a is b
        assert not a.flags.writeable
