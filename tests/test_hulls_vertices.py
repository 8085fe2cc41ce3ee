"""bounded_hull_vertices (support-function facet expansion) against Algorithm 1 and LPs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from dcm_gym.errors import InvalidArgumentError, OutOfRangeError, ShapeError
from dcm_gym.hulls import (
    EmptyBoundedHullError,
    bounded_hull_points,
    bounded_hull_vertices,
    hull_volume,
    points_in_hull,
    support_points,
)

from ._hull_cases import brute_force_extreme_points, random_bounds


def lp_support(P, lo, hi, c):
    res = linprog(
        -(P @ c),
        A_eq=np.ones((1, len(lo))),
        b_eq=[1.0],
        bounds=list(zip(lo, hi, strict=True)),
        method="highs",
    )
    assert res.status == 0
    return -res.fun


def assert_same_hull(A, B, tol=1e-7):
    assert np.all(points_in_hull(A, B, tol=tol))
    assert np.all(points_in_hull(B, A, tol=tol))
    assert hull_volume(A) == pytest.approx(hull_volume(B), rel=1e-7, abs=1e-12)


def random_points(rng, n, kind):
    P = rng.normal(size=(n, 3))
    if kind == "flat":  # walking on flat ground
        P[:, 2] = 0.9
    elif kind == "tilted-flat":
        normal = rng.normal(size=3)
        P -= np.outer(P @ normal / (normal @ normal), normal)
    elif kind == "line":
        P = np.outer(rng.normal(size=n), rng.normal(size=3)) + rng.normal(size=3)
    elif kind == "point":
        P = np.tile(rng.normal(size=3), (n, 1))
    elif kind == "duplicates":  # [V; xi_f = v_n; x_s = v_1] as in the CoM waypoint hulls
        P[-1] = P[0]
        P[-2] = P[-3] if n >= 3 else P[0]
    elif kind == "grid":  # many coplanar quadruples and collinear triples
        P = rng.integers(0, 3, size=(n, 3)).astype(float)
    elif kind == "flat-grid":  # flat hull with collinear triples
        P = rng.integers(0, 3, size=(n, 3)).astype(float)
        P[:, 2] = 0.0
    return P


KINDS = ["full", "flat", "tilted-flat", "line", "point", "duplicates", "grid", "flat-grid"]


@pytest.mark.parametrize("method", ["facets", "expansion"])
@settings(max_examples=60, deadline=None)
@given(
    st.integers(min_value=2, max_value=9),
    st.sampled_from(KINDS),
    st.booleans(),
    st.integers(min_value=0, max_value=2**31 - 1),
)
@example(n=9, kind="full", degenerate=True, seed=34)  # facets: a vertex returned twice
@example(n=6, kind="grid", degenerate=True, seed=48)  # expansion: a vertex returned twice
def test_same_hull_as_algorithm1(method, n, kind, degenerate, seed):
    rng = np.random.default_rng(seed)
    lo, hi = random_bounds(rng, n, degenerate=0.3 if degenerate else 0.0)
    P = random_points(rng, n, kind)
    fast = bounded_hull_vertices(P, lo, hi, method=method)
    reference = bounded_hull_points(P, lo, hi)
    assert_same_hull(fast, reference)
    # no point twice (a copy that differs by rounding lies on the hull of the others)
    if len(fast) > 1:
        gaps = np.linalg.norm(fast[:, None, :] - fast[None, :, :], axis=2)
        assert np.min(gaps + np.eye(len(fast))) > 1e-12 * np.ptp(fast, axis=0).max()
    # every returned point is an extreme point: not inside the hull of the others
    if len(fast) > 1 and kind == "full" and hull_volume(fast) > 1e-9:
        assert len(ConvexHull(fast).vertices) == len(fast)


# Cases where a vertex found from several facets (or support queries) came back twice, as
# copies a few 1e-17 apart that rounding to a 1e-12 grid put into different cells.
DUPLICATE_VERTEX_CASES = [
    (9, "full", True, 34),
    (7, "full", True, 82),
    (9, "grid", False, 19),
    (9, "duplicates", False, 50),
    (9, "flat", True, 89),
    (6, "grid", True, 48),
]


@pytest.mark.parametrize(("n", "kind", "degenerate", "seed"), DUPLICATE_VERTEX_CASES)
def test_vertices_are_the_brute_force_extreme_points(n, kind, degenerate, seed):
    rng = np.random.default_rng(seed)
    lo, hi = random_bounds(rng, n, degenerate=0.3 if degenerate else 0.0)
    P = random_points(rng, n, kind)
    extreme, margin = brute_force_extreme_points(P, lo, hi)
    assert margin > 1e-5  # each extreme point is strictly separated from the others
    for method in ("facets", "expansion"):
        fast = bounded_hull_vertices(P, lo, hi, method=method)
        distance = np.linalg.norm(fast[:, None, :] - extreme[None, :, :], axis=2)
        assert len(fast) == len(extreme), method
        assert np.all(distance.min(axis=1) < 1e-8), method  # every point returned is extreme
        assert np.all(distance.min(axis=0) < 1e-8), method  # every extreme point is returned


@settings(max_examples=30, deadline=None)
@given(st.integers(min_value=2, max_value=14), st.integers(min_value=0, max_value=2**31 - 1))
def test_support_function_matches_linear_program(n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = random_bounds(rng, n)
    P = rng.normal(size=(n, 3))
    fast = bounded_hull_vertices(P, lo, hi)
    directions = rng.normal(size=(5, 3))
    greedy = support_points(P, lo, hi, directions)
    for c, q in zip(directions, greedy, strict=True):
        expected = lp_support(P, lo, hi, c)
        assert np.max(fast @ c) == pytest.approx(expected, abs=1e-9)
        assert q @ c == pytest.approx(expected, abs=1e-9)


def test_two_dimensional_triangle():
    P = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.9]])
    lo = np.array([0.1, 0.1, 0.1])
    hi = np.array([0.8, 0.6, 0.6])
    fast = bounded_hull_vertices(P, lo, hi)
    assert len(fast) == 5
    assert_same_hull(fast, bounded_hull_points(P, lo, hi))


def test_point_hulls():
    P = np.arange(12.0).reshape(4, 3)
    # x_s only (first CoM waypoint)
    lo = hi = np.array([0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(bounded_hull_vertices(P, lo, hi), P[[3]])
    # plane touches the box at a corner
    lo = np.array([0.25, 0.25, 0.25, 0.25])
    hi = np.array([0.5, 0.5, 0.5, 0.5])
    np.testing.assert_allclose(bounded_hull_vertices(P, lo, hi), [lo @ P])
    # coincident points
    Q = np.tile([1.0, 2.0, 3.0], (4, 1))
    np.testing.assert_allclose(bounded_hull_vertices(Q, np.zeros(4), np.ones(4)), [[1, 2, 3]])


def test_segment_hull():
    P = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]])
    fast = bounded_hull_vertices(P, [0.0, 0.0, 0.0], [0.5, 1.0, 0.5])
    assert len(fast) == 2
    assert sorted(fast[:, 0]) == pytest.approx([0.5, 1.5])


def test_thin_but_full_dimensional_hull():
    rng = np.random.default_rng(7)
    P = rng.normal(size=(6, 3))
    P[:, 2] = 1e-4 * rng.normal(size=6)
    lo, hi = np.full(6, 0.05), np.full(6, 0.5)
    fast = bounded_hull_vertices(P, lo, hi)
    assert_same_hull(fast, bounded_hull_points(P, lo, hi))
    assert hull_volume(fast) > 0.0


def test_bad_input():
    P = np.zeros((3, 3))
    with pytest.raises(ShapeError, match="P"):
        bounded_hull_vertices(np.zeros((4, 3)), [0.1] * 3, [0.9] * 3)
    with pytest.raises(OutOfRangeError, match="lower"):
        bounded_hull_vertices(P, [0.5, 0.1, 0.1], [0.4, 0.9, 0.9])
    with pytest.raises(EmptyBoundedHullError):
        bounded_hull_vertices(P, [0.5, 0.5, 0.5], [0.9, 0.9, 0.9])
    with pytest.raises(InvalidArgumentError, match="tol"):
        bounded_hull_vertices(P, [0.1] * 3, [0.9] * 3, tol=-1.0)
    with pytest.raises(InvalidArgumentError, match="method"):
        bounded_hull_vertices(P, [0.1] * 3, [0.9] * 3, method="qhull")
    with pytest.raises(ValueError, match="P"):
        bounded_hull_vertices(np.full((3, 3), np.nan), [0.1] * 3, [0.9] * 3)
