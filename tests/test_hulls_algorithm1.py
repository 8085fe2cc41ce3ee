"""Algorithm 1 (bounded_simplex_vertices / bounded_hull_points) against plain brute force."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from dcm_gym.errors import InvalidArgumentError, NonFiniteError, OutOfRangeError, ShapeError
from dcm_gym.hulls import (
    EmptyBoundedHullError,
    bounded_hull_points,
    bounded_simplex_vertices,
    coefficient_vertices,
)

from ._hull_cases import brute_force_vertices, random_bounds


def as_set(rows):
    return {tuple(round(float(x), 10) for x in row) for row in rows}


@pytest.mark.parametrize("seed", range(40))
def test_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 8))
    lo, hi = random_bounds(rng, n, degenerate=0.3 if seed % 3 == 0 else 0.0)
    vertices = bounded_simplex_vertices(lo, hi)
    assert as_set(vertices) == brute_force_vertices(lo, hi)
    # exactly once each, inside the box, on the plane
    assert len(as_set(vertices)) == len(vertices)
    assert np.all(vertices >= lo - 1e-15) and np.all(vertices <= hi + 1e-15)
    np.testing.assert_allclose(vertices.sum(axis=1), 1.0, atol=1e-12)


def test_paper_fig6_triangle_has_five_vertices():
    # Fig. 6: three points, a bounded hull with five vertices.
    lo = np.array([0.1, 0.1, 0.1])
    hi = np.array([0.8, 0.6, 0.6])
    vertices = bounded_simplex_vertices(lo, hi)
    assert as_set(vertices) == brute_force_vertices(lo, hi)
    assert len(vertices) == 5


def test_vertex_at_every_bound_is_reported_once():
    # sum of bounds hits 1 exactly: corner vertices found from every free index
    lo = np.array([0.25, 0.25, 0.0, 0.0])
    hi = np.array([0.5, 0.5, 0.25, 0.25])
    vertices = bounded_simplex_vertices(lo, hi)
    assert as_set(vertices) == brute_force_vertices(lo, hi)
    assert len(vertices) == len(as_set(vertices))


def test_degenerate_bounds():
    # first CoM waypoint: x_s only
    lo = np.array([0.0, 0.0, 0.0, 1.0])
    vertices = bounded_simplex_vertices(lo, lo)
    np.testing.assert_array_equal(vertices, [[0.0, 0.0, 0.0, 1.0]])
    # some coordinates fixed, the rest free
    lo = np.array([0.2, 0.0, 0.1, 0.0])
    hi = np.array([0.2, 0.6, 0.1, 0.6])
    assert as_set(bounded_simplex_vertices(lo, hi)) == brute_force_vertices(lo, hi)
    # plane touches the box at its lower corner only
    lo = np.array([0.5, 0.5])
    hi = np.array([0.9, 0.9])
    np.testing.assert_allclose(bounded_simplex_vertices(lo, hi), [[0.5, 0.5]])


def test_single_coefficient():
    np.testing.assert_allclose(bounded_simplex_vertices([0.2], [1.5]), [[1.0]])


@settings(max_examples=40, deadline=None)
@given(
    st.integers(min_value=2, max_value=7),
    st.integers(min_value=0, max_value=2**31 - 1),
)
def test_hull_points_support_matches_linear_program(n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = random_bounds(rng, n)
    P = rng.normal(size=(n, 3))
    Q = bounded_hull_points(P, lo, hi)
    for c in rng.normal(size=(4, 3)):
        res = linprog(
            -(P @ c),
            A_eq=np.ones((1, n)),
            b_eq=[1.0],
            bounds=list(zip(lo, hi, strict=True)),
            method="highs",
        )
        assert res.status == 0
        assert np.max(Q @ c) == pytest.approx(-res.fun, abs=1e-9)


def test_bounded_hull_points_is_projection():
    rng = np.random.default_rng(3)
    lo, hi = np.full(5, 0.05), np.full(5, 0.4)
    P = rng.normal(size=(5, 3))
    np.testing.assert_allclose(
        bounded_hull_points(P, lo, hi), coefficient_vertices(lo, hi) @ P, atol=1e-15
    )


def test_bad_input():
    with pytest.raises(ShapeError, match="upper"):
        bounded_simplex_vertices([0.1, 0.2], [0.5])
    with pytest.raises(ShapeError, match="lower"):
        bounded_simplex_vertices([], [])
    with pytest.raises(ShapeError, match="lower"):
        bounded_simplex_vertices([[0.1, 0.2]], [[0.5, 0.5]])
    with pytest.raises(OutOfRangeError, match="lower"):
        bounded_simplex_vertices([0.6, 0.2], [0.5, 0.9])
    with pytest.raises(OutOfRangeError, match=">= 0"):
        bounded_simplex_vertices([-0.1, 0.2], [0.5, 0.9])
    with pytest.raises(NonFiniteError, match="upper"):
        bounded_simplex_vertices([0.1, 0.2], [np.nan, 0.9])
    with pytest.raises(EmptyBoundedHullError, match="sum"):
        bounded_simplex_vertices([0.6, 0.6], [0.9, 0.9])
    with pytest.raises(EmptyBoundedHullError, match="sum"):
        bounded_simplex_vertices([0.0, 0.0], [0.3, 0.3])
    with pytest.raises(ShapeError, match="P"):
        bounded_hull_points(np.zeros((3, 3)), [0.1, 0.2], [0.9, 0.9])
    with pytest.raises(InvalidArgumentError, match="lower"):
        bounded_simplex_vertices(np.zeros(40), np.ones(40))
    assert issubclass(EmptyBoundedHullError, ValueError)


def test_output_size_limit(monkeypatch):
    from dcm_gym.hulls import algorithm1

    monkeypatch.setattr(algorithm1, "MAX_VERTEX_ENTRIES", 10)
    with pytest.raises(InvalidArgumentError, match="bounded_hull_vertices"):
        bounded_simplex_vertices(np.full(6, 0.05), np.full(6, 0.5))
