"""Phase coefficients (14), (17) against quadrature and ODE integration."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from dcm_gym.dcm import Smoothstep, phase_coefficients, time_constant

from ._reference import reference_coefficients

ORDERS = (1, 3, 5, 7)


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("T", [0.05, 0.1, 0.7, 3.0, 20.0])
@pytest.mark.parametrize("b", [0.2, 0.3, 0.4])
def test_coefficients_match_high_precision_quadrature(order, T, b):
    interp = Smoothstep(order)
    times = np.array([0.0, 0.13 * T, 0.5 * T, 0.91 * T, T])
    pc = phase_coefficients(times, T, b, interp)
    for j, t in enumerate(times):
        dcm_ref, com_ref = reference_coefficients(t, T, b, interp.coefficients)
        np.testing.assert_allclose(pc.dcm[:, j], [float(c) for c in dcm_ref], rtol=0, atol=1e-10)
        np.testing.assert_allclose(pc.com[:, j], [float(c) for c in com_ref], rtol=0, atol=1e-10)


@pytest.mark.parametrize("order", ORDERS)
def test_single_phase_against_ode_integration(order):
    """Integrate xi_dot = (xi - v)/b backward and x_dot = (xi - x)/b forward with solve_ivp."""
    rng = np.random.default_rng(order)
    b, T = time_constant(0.85), 0.9
    interp = Smoothstep(order)
    v0, vT, xiT, x0 = rng.normal(size=(4, 3))

    def vrp(t):
        f = interp(np.clip(t / T, 0, 1))
        return (1 - f) * v0 + f * vT

    back = solve_ivp(
        lambda t, y: (y - vrp(t)) / b, (T, 0.0), xiT, rtol=1e-12, atol=1e-13, dense_output=True
    )

    def forward_rhs(t, y):
        return (back.sol(t) - y) / b

    fwd = solve_ivp(forward_rhs, (0.0, T), x0, rtol=1e-12, atol=1e-13, dense_output=True)
    times = np.linspace(0, T, 9)
    pc = phase_coefficients(times, T, b, interp)
    xi_closed = pc.dcm.T @ np.stack([v0, vT, xiT])
    x_closed = pc.com.T @ np.stack([v0, vT, xiT, x0])
    np.testing.assert_allclose(xi_closed, back.sol(times).T, atol=1e-8)
    np.testing.assert_allclose(x_closed, fwd.sol(times).T, atol=1e-8)


@settings(max_examples=200, deadline=None)
@given(
    order=st.sampled_from(ORDERS),
    T=st.floats(0.01, 50.0),
    b=st.floats(0.05, 1.0),
    u=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=8),
)
def test_coefficients_are_convex(order, T, b, u):
    """The paper's convexity claim: nonnegative and summing to 1 for every t in [0, T]."""
    pc = phase_coefficients(np.array(u) * T, T, b, Smoothstep(order))
    for coeffs in (pc.dcm, pc.com):
        assert np.all(np.isfinite(coeffs))
        assert np.all(coeffs >= -1e-12)
        np.testing.assert_allclose(coeffs.sum(axis=0), 1.0, atol=1e-12)


def test_long_phase_does_not_overflow():
    pc = phase_coefficients(np.array([0.0, 500.0, 1000.0]), 1000.0, 0.2, Smoothstep(7))
    assert np.all(np.isfinite(pc.dcm)) and np.all(np.isfinite(pc.com))
    # Deep inside a very long phase the DCM leads the slow VRP: xi ~ v + b v_dot.
    s = Smoothstep(7)
    f_mid, df_mid = s.derivatives([500.0], 1000.0)[:2, 0]
    lead = f_mid + 0.2 * df_mid
    np.testing.assert_allclose(pc.dcm[:, 1], [1 - lead, lead, 0.0], atol=1e-7)


def test_scalar_time_returns_vectors():
    pc = phase_coefficients(0.2, 0.5, 0.3, Smoothstep(5))
    assert pc.dcm.shape == (3,) and pc.com.shape == (4,)
