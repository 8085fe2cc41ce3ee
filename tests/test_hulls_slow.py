"""Longer hull checks (``pytest -m slow``): larger n and N, more random instances."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dcm_gym.dcm import Smoothstep, time_constant, waypoint_matrices_batch
from dcm_gym.hulls import (
    bounded_hull_points,
    bounded_hull_vertices,
    com_coefficient_bounds,
    hull_volume,
    points_in_hull,
)

pytestmark = pytest.mark.slow
B0 = time_constant(0.9)


@pytest.mark.parametrize(("n", "order"), [(12, 3), (20, 5), (20, 7)])
def test_bounds_sound_for_many_waypoints(n, order):
    rng = np.random.default_rng(n + order)
    lower, upper = com_coefficient_bounds(n, B0, Smoothstep(order))
    T = np.exp(rng.uniform(np.log(0.1), np.log(10.0), size=(20_000, n - 1)))
    T[:2] = [[0.1] * (n - 1), [10.0] * (n - 1)]
    XC = waypoint_matrices_batch(T, B0, Smoothstep(order))[1]
    assert np.all(XC >= lower - 1e-12) and np.all(XC <= upper + 1e-12)


@settings(max_examples=150, deadline=None)
@given(
    st.integers(min_value=8, max_value=15),
    st.sampled_from(["full", "flat", "duplicates", "grid"]),
    st.integers(min_value=0, max_value=2**31 - 1),
)
def test_fast_vertices_match_algorithm1_larger(n, kind, seed):
    rng = np.random.default_rng(seed)
    while True:
        lo = rng.uniform(0.0, 1.0 / n, n) * rng.uniform(0.2, 1.0)
        hi = lo + rng.uniform(0.0, 2.5 / n, n)
        if lo.sum() <= 1.0 <= hi.sum():
            break
    P = rng.normal(size=(n, 3))
    if kind == "flat":
        P[:, 2] = 0.9
    elif kind == "duplicates":
        P[-1], P[-2] = P[0], P[-3]
    elif kind == "grid":
        P = rng.integers(0, 3, size=(n, 3)).astype(float)
    reference = bounded_hull_points(P, lo, hi)
    for method in ("facets", "expansion"):
        fast = bounded_hull_vertices(P, lo, hi, method=method)
        assert np.all(points_in_hull(reference, fast, tol=1e-8))
        assert np.all(points_in_hull(fast, reference, tol=1e-8))
        assert hull_volume(fast) == pytest.approx(hull_volume(reference), rel=1e-7, abs=1e-12)
