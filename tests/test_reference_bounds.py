"""The searched coefficient bounds of the LP reference (tests/_reference_bounds.py).

Truths: the mpmath convolution integrals of ``tests/_reference.py`` (the per-phase
coefficients and XC at given durations, 40 digits), and random duration vectors (every
entry of XC at a real duration vector lies inside the searched range, and the searched
extremes are attained). The library's ``com_coefficient_bounds`` must then agree with the
search up to its documented 1e-10 margin: a bound that is too wide (or too narrow) fails here
and in every LP cross-check built on ``tests/_references_lp.hull_points``.
"""

from __future__ import annotations

import numpy as np
import pytest

from dcm_gym.dcm import as_interpolation
from dcm_gym.hulls import com_coefficient_bounds
from tests._reference import reference_coefficients, reference_xc
from tests._reference_bounds import phase_coefficients, searched_bounds, searched_extremes, xc
from tests._references_lp import reference_bounds

B = 0.3028912664076913  # sqrt(0.9 / 9.81), the TORO-like robot
ORDERS = {3: [0.0, 0.0, 3.0, -2.0], 5: [0.0, 0.0, 0.0, 10.0, -15.0, 6.0]}


@pytest.mark.parametrize("order", sorted(ORDERS))
def test_quadrature_coefficients_match_mpmath(order):
    coefficients = ORDERS[order]
    durations = np.array([0.1, 0.37, 1.0, 4.2, 10.0])
    ours = phase_coefficients(durations, B, coefficients)
    for k, T in enumerate(durations):
        dcm = reference_coefficients(0, T, B, coefficients)[0]
        com = reference_coefficients(T, T, B, coefficients)[1]
        reference = np.array([float(v) for v in (*dcm, *com)])
        np.testing.assert_allclose(ours[:, k], reference, rtol=0, atol=1e-13)


def test_xc_matches_the_mpmath_recursion():
    rng = np.random.default_rng(3)
    coefficients = ORDERS[5]
    for _ in range(3):
        durations = np.exp(rng.uniform(np.log(0.1), np.log(10.0), 5))
        reference = np.array(
            [[float(v) for v in row] for row in reference_xc(durations, B, coefficients)]
        )
        np.testing.assert_allclose(xc(durations, B, coefficients)[0], reference, atol=1e-13)


@pytest.mark.parametrize("n", [2, 4, 7])
def test_searched_bounds_hold_every_sampled_duration_and_are_attained(n):
    coefficients = ORDERS[5]
    lower, upper, at_lower, at_upper = searched_extremes(n, B, coefficients, 0.1, 10.0)
    seed = 20 + n
    rng = np.random.default_rng(seed)
    durations = np.exp(rng.uniform(np.log(0.1), np.log(10.0), (5000, n - 1)))
    corners = np.array(np.meshgrid(*[[0.1, 10.0]] * (n - 1))).reshape(n - 1, -1).T
    values = xc(np.vstack([durations, corners]), B, coefficients)
    assert np.all(values >= lower - 1e-15) and np.all(values <= upper + 1e-15), f"seed {seed}"
    # each bound is the value of its entry at a duration vector inside the box
    for bound, at in ((lower, at_lower), (upper, at_upper)):
        assert np.all(at >= 0.1 * (1 - 1e-12)) and np.all(at <= 10.0 * (1 + 1e-12))
        for i in range(n):
            for j in range(n + 2):
                assert xc(at[i, j], B, coefficients)[0, i, j] == pytest.approx(
                    bound[i, j], abs=1e-15
                )
    np.testing.assert_array_equal(lower[0], upper[0])  # x_1 = x_s
    assert lower[0, n + 1] == 1.0 and np.all(lower[0, : n + 1] == 0.0)


@pytest.mark.parametrize("n", [3, 7, 9])
@pytest.mark.parametrize("order", sorted(ORDERS))
def test_the_library_bounds_equal_the_searched_ones_up_to_their_margin(n, order):
    coefficients = ORDERS[order]
    lower, upper = com_coefficient_bounds(n, B, as_interpolation(order), 0.1, 10.0)
    found_lower, found_upper = searched_bounds(n, B, coefficients, 0.1, 10.0)
    # sound: the library's box contains every value found; tight: by no more than the margin
    assert np.all(lower <= found_lower) and np.all(upper >= found_upper)
    np.testing.assert_allclose(lower, found_lower, rtol=0, atol=1.01e-10)
    np.testing.assert_allclose(upper, found_upper, rtol=0, atol=1.01e-10)


def test_the_lp_reference_uses_the_searched_bounds():
    from dcm_gym import scenarios

    toro = scenarios.load("toro_hemisphere")
    lower, upper = reference_bounds(toro, 7)
    order = as_interpolation(toro.interpolation).order
    found_lower, found_upper = searched_bounds(7, B, ORDERS[order], 0.1, 10.0)
    np.testing.assert_array_equal(lower[0], found_lower[0])
    np.testing.assert_array_equal(lower[1:], np.clip(found_lower[1:] - 1e-10, 0.0, 1.0))
    np.testing.assert_array_equal(upper[1:], np.clip(found_upper[1:] + 1e-10, 0.0, 1.0))
