"""Interpolation polynomials (12): values, derivatives, validation."""

import numpy as np
import pytest

from dcm_gym.dcm import PolynomialInterpolation, Smoothstep
from dcm_gym.errors import InvalidArgumentError, OutOfRangeError


@pytest.mark.parametrize("order", [1, 3, 5, 7])
def test_smoothstep_boundary_values_and_flat_ends(order):
    s = Smoothstep(order)
    T = 0.8
    d = s.derivatives(np.array([0.0, T]), T)
    assert d.shape == (order + 1, 2)
    np.testing.assert_allclose(d[0], [0.0, 1.0], atol=1e-14)
    # derivatives 1..(order-1)/2 vanish at both ends
    for k in range(1, (order - 1) // 2 + 1):
        np.testing.assert_allclose(d[k], 0.0, atol=1e-12)


@pytest.mark.parametrize("order", [3, 5, 7])
def test_derivatives_against_finite_differences(order):
    s = Smoothstep(order)
    T, h = 1.3, 1e-5
    t = np.linspace(0.1, 1.2, 7)
    d = s.derivatives(t, T)
    for k in range(order):
        up = s.derivatives(t + h, T)[k]
        down = s.derivatives(t - h, T)[k]
        np.testing.assert_allclose((up - down) / (2 * h), d[k + 1], rtol=1e-5, atol=1e-6)


def test_user_polynomial_matches_smoothstep():
    user = PolynomialInterpolation([0, 0, 3, -2])
    t = np.linspace(0, 2, 5)
    np.testing.assert_allclose(user.derivatives(t, 2.0), Smoothstep(3).derivatives(t, 2.0))


@pytest.mark.parametrize(
    "coefficients, fragment",
    [
        ([0.1, 0.9], "s(0)"),
        ([0, 0.5], "s(1)"),
        ([0, 3.0, -2.0], "[0, 1]"),  # 3t - 2t^2 peaks at 1.125
        ([0, -1.0, 2.0], "[0, 1]"),  # dips below 0
        ([0], "degree"),
        ([0, float("nan")], "NaN"),
    ],
)
def test_invalid_polynomials_raise(coefficients, fragment):
    with pytest.raises(InvalidArgumentError, match="coefficients") as info:
        PolynomialInterpolation(coefficients)
    assert fragment in str(info.value)


@pytest.mark.parametrize("order", [0, 2, 9, True, 5.0])
def test_invalid_smoothstep_order(order):
    with pytest.raises(InvalidArgumentError, match="order"):
        Smoothstep(order)


def test_derivatives_reject_bad_times():
    with pytest.raises(OutOfRangeError, match="t"):
        Smoothstep(5).derivatives([1.5], 1.0)
    with pytest.raises(OutOfRangeError, match="T"):
        Smoothstep(5).derivatives([0.5], 0.0)
