"""com_coefficient_bounds: sound (sampled durations never leave them) and tight (dense sampling
reaches them). The truth is XC built by the plain waypoint recursions of NOTES.md from the
per-phase coefficients, cross-checked against the matrix form waypoint_matrices."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from dcm_gym.dcm import Smoothstep, coefficient_arrays, time_constant, waypoint_matrices
from dcm_gym.errors import InvalidArgumentError, NonFiniteError, OutOfRangeError
from dcm_gym.hulls import com_coefficient_bounds

B0 = time_constant(0.9)


def xc_by_recursion(durations, b, interp):
    """XC (K, n, n+2) for duration vectors (K, n-1), by the forward/backward recursions."""
    durations = np.atleast_2d(durations)
    K, n_phases = durations.shape
    n = n_phases + 1
    lam = (durations / b).ravel()
    dcm0, _ = coefficient_arrays(np.zeros_like(lam), lam, interp)  # DCM at t = 0
    _, com1 = coefficient_arrays(np.ones_like(lam), lam, interp)  # CoM at t = T
    alpha, beta, gamma = (c.reshape(K, n_phases) for c in dcm0)
    A, Bc, G, D = (c.reshape(K, n_phases) for c in com1)
    eye = np.eye(n + 2)
    xi = np.zeros((K, n, n + 2))
    xi[:, n - 1] = eye[n]  # xi_n = xi_f
    for k in range(n - 2, -1, -1):
        xi[:, k] = (
            alpha[:, k, None] * eye[k]
            + beta[:, k, None] * eye[k + 1]
            + gamma[:, k, None] * xi[:, k + 1]
        )
    x = np.zeros((K, n, n + 2))
    x[:, 0] = eye[n + 1]  # x_1 = x_s
    for k in range(n - 1):
        x[:, k + 1] = (
            A[:, k, None] * eye[k]
            + Bc[:, k, None] * eye[k + 1]
            + G[:, k, None] * xi[:, k + 1]
            + D[:, k, None] * x[:, k]
        )
    return x


def sample_durations(rng, n, count, t_min, t_max):
    logs = rng.uniform(np.log(t_min), np.log(t_max), size=(count, n - 1))
    samples = [np.exp(logs)]
    if n - 1 <= 10:
        samples.append(np.array(list(itertools.product([t_min, t_max], repeat=n - 1))))
    return np.vstack(samples)


def test_recursion_matches_matrix_form():
    rng = np.random.default_rng(0)
    for n in (2, 4, 7):
        for order in (1, 5, 7):
            T = np.exp(rng.uniform(np.log(0.1), np.log(10.0), size=(3, n - 1)))
            got = xc_by_recursion(T, B0, Smoothstep(order))
            for t, xc in zip(T, got, strict=True):
                np.testing.assert_allclose(
                    xc, waypoint_matrices(t, B0, Smoothstep(order))[1], atol=1e-12
                )


CASES = [
    (2, 5, B0, 0.1, 10.0),
    (3, 3, B0, 0.1, 10.0),
    (4, 1, 0.25, 0.1, 10.0),
    (5, 5, B0, 0.1, 10.0),
    (5, 7, 0.35, 0.3, 2.0),
    (7, 7, B0, 0.1, 10.0),
    (9, 5, 0.2, 0.1, 10.0),
]


@pytest.mark.parametrize(("n", "order", "b", "t_min", "t_max"), CASES)
def test_bounds_are_sound(n, order, b, t_min, t_max):
    rng = np.random.default_rng(n * 100 + order)
    lower, upper = com_coefficient_bounds(n, b, Smoothstep(order), t_min, t_max)
    assert lower.shape == upper.shape == (n, n + 2)
    T = sample_durations(rng, n, 10_000, t_min, t_max)
    assert len(T) >= 10_000
    XC = xc_by_recursion(T, b, Smoothstep(order))
    assert np.all(XC >= lower - 1e-12), np.max(lower - XC)
    assert np.all(XC <= upper + 1e-12), np.max(XC - upper)
    # every row's box meets the plane sum = 1
    assert np.all(lower.sum(axis=1) <= 1.0 + 1e-12)
    assert np.all(upper.sum(axis=1) >= 1.0 - 1e-12)
    np.testing.assert_array_equal(lower[0], upper[0])
    np.testing.assert_array_equal(lower[0], np.eye(n + 2)[n + 1])


def dense_durations(rng, n, t_min, t_max, grid=25):
    """Corners, log-uniform samples, and every pair of durations on a grid (others at corners)."""
    samples = [sample_durations(rng, n, 10_000, t_min, t_max)]
    g = np.geomspace(t_min, t_max, grid)
    m = n - 1
    pairs = list(itertools.combinations(range(m), 2)) if m >= 2 else [(0,)]
    for pair in pairs:
        rest = [i for i in range(m) if i not in pair]
        for corner in itertools.product([t_min, t_max], repeat=len(rest)):
            block = np.empty((grid ** len(pair), m))
            block[:, list(pair)] = np.array(list(itertools.product(g, repeat=len(pair))))
            block[:, rest] = corner
            samples.append(block)
    return np.vstack(samples)


@pytest.mark.parametrize(("n", "order", "b", "t_min", "t_max"), [c for c in CASES if c[0] <= 5])
def test_bounds_are_tight(n, order, b, t_min, t_max):
    rng = np.random.default_rng(7)
    lower, upper = com_coefficient_bounds(n, b, Smoothstep(order), t_min, t_max)
    XC = xc_by_recursion(dense_durations(rng, n, t_min, t_max), b, Smoothstep(order))
    lo_seen, hi_seen = XC.min(axis=0), XC.max(axis=0)
    span = hi_seen - lo_seen
    assert np.all(lo_seen - lower <= 0.01 * span + 1e-9), np.max(lo_seen - lower - 0.01 * span)
    assert np.all(upper - hi_seen <= 0.01 * span + 1e-9), np.max(upper - hi_seen - 0.01 * span)


def test_single_waypoint_and_equal_duration_limits():
    lower, upper = com_coefficient_bounds(1, B0, 5)
    np.testing.assert_array_equal(lower, [[0.0, 0.0, 1.0]])
    np.testing.assert_array_equal(upper, [[0.0, 0.0, 1.0]])
    # t_min = t_max: the bounds bracket the single XC tightly
    lower, upper = com_coefficient_bounds(4, B0, 5, 0.75, 0.75)
    XC = waypoint_matrices(np.full(3, 0.75), B0, 5)[1]
    assert np.all(lower <= XC + 1e-12) and np.all(XC <= upper + 1e-12)
    np.testing.assert_allclose(lower, XC, atol=1e-9)
    np.testing.assert_allclose(upper, XC, atol=1e-9)


def test_cached_and_copied():
    first = com_coefficient_bounds(4, B0, Smoothstep(5))
    first[0][:] = -1.0
    second = com_coefficient_bounds(4, B0, 5)
    assert np.all(second[0] >= 0.0)


def test_bad_input():
    with pytest.raises(OutOfRangeError, match="n"):
        com_coefficient_bounds(0, B0, 5)
    with pytest.raises(InvalidArgumentError, match="n"):
        com_coefficient_bounds(2.5, B0, 5)
    with pytest.raises(OutOfRangeError, match="b"):
        com_coefficient_bounds(3, -1.0, 5)
    with pytest.raises(NonFiniteError, match="b"):
        com_coefficient_bounds(3, np.nan, 5)
    with pytest.raises(OutOfRangeError, match="t_max"):
        com_coefficient_bounds(3, B0, 5, t_min=2.0, t_max=1.0)
    with pytest.raises(OutOfRangeError, match="t_min"):
        com_coefficient_bounds(3, B0, 5, t_min=0.0)
    with pytest.raises(InvalidArgumentError, match="order"):
        com_coefficient_bounds(3, B0, 4)
