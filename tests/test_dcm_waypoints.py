"""Waypoint matrices (20)-(28) against the recursion and against ODE integration."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from dcm_gym.dcm import (
    Smoothstep,
    Trajectory,
    phase_coefficients,
    waypoint_matrices,
    waypoint_matrices_batch,
)

from ._reference import reference_waypoints


def recursion(V, xi_f, x_s, durations, b, interp):
    """Backward DCM / forward CoM recursion of NOTES.md, written plainly."""
    n = len(V)
    xi = np.zeros((n, 3))
    x = np.zeros((n, 3))
    xi[-1] = xi_f
    x[0] = x_s
    for i in range(n - 2, -1, -1):
        a, be, g = phase_coefficients(0.0, durations[i], b, interp).dcm
        xi[i] = a * V[i] + be * V[i + 1] + g * xi[i + 1]
    for i in range(n - 1):
        a, be, g, d = phase_coefficients(durations[i], durations[i], b, interp).com
        x[i + 1] = a * V[i] + be * V[i + 1] + g * xi[i + 1] + d * x[i]
    return xi, x


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(2, 9),
    order=st.sampled_from([1, 3, 5, 7]),
    b=st.floats(0.2, 0.4),
    seed=st.integers(0, 2**31),
)
def test_matrix_form_equals_recursion(n, order, b, seed):
    rng = np.random.default_rng(seed)
    durations = np.exp(rng.uniform(np.log(0.05), np.log(10.0), n - 1))
    V = rng.uniform(-2, 2, (n, 3))
    xi_f, x_s = rng.uniform(-2, 2, (2, 3))
    interp = Smoothstep(order)
    XiC, XC = waypoint_matrices(durations, b, interp)
    assert XiC.shape == (n, n + 1) and XC.shape == (n, n + 2)
    xi_ref, x_ref = recursion(V, xi_f, x_s, durations, b, interp)
    np.testing.assert_allclose(XiC @ np.vstack([V, xi_f]), xi_ref, atol=1e-12)
    np.testing.assert_allclose(XC @ np.vstack([V, xi_f, x_s]), x_ref, atol=1e-12)
    for matrix in (XiC, XC):
        assert np.all(matrix >= -1e-14)
        np.testing.assert_allclose(matrix.sum(axis=1), 1.0, atol=1e-12)


@pytest.mark.parametrize("order", [1, 7])
@pytest.mark.parametrize("durations", [[0.05, 0.1, 0.05, 0.1], [0.75] * 4, [20.0, 0.1, 5.0, 0.3]])
def test_waypoints_within_1e9_of_high_precision_reference(order, durations):
    rng = np.random.default_rng(len(durations) + order)
    n = len(durations) + 1
    V = rng.uniform(-1.1, 1.1, (n, 3))
    xi_f, x_s = rng.uniform(-1.1, 1.1, (2, 3))
    b = 0.3
    interp = Smoothstep(order)
    tr = Trajectory(V, xi_f, x_s, durations, b, interp)
    xi_ref, x_ref = reference_waypoints(V, xi_f, x_s, durations, b, interp.coefficients)
    np.testing.assert_allclose(tr.dcm_waypoints, np.array(xi_ref, dtype=float), atol=1e-9)
    np.testing.assert_allclose(tr.com_waypoints, np.array(x_ref, dtype=float), atol=1e-9)


def test_waypoints_against_whole_motion_ode_integration():
    """Integrate (3) backward from xi_f and (1) forward from x_s over the whole VRP path."""
    rng = np.random.default_rng(7)
    n = 6
    durations = np.array([0.4, 0.9, 0.3, 1.2, 0.6])
    V = rng.uniform(-1, 1, (n, 3))
    xi_f, x_s = rng.uniform(-1, 1, (2, 3))
    b = 0.31
    tr = Trajectory(V, xi_f, x_s, durations, b, Smoothstep(5))
    starts = tr.phase_start_times
    s = Smoothstep(5)

    def vrp(t):
        i = min(np.searchsorted(starts[1:-1], t, side="right"), n - 2)
        f = s(np.clip((t - starts[i]) / durations[i], 0, 1))
        return (1 - f) * V[i] + f * V[i + 1]

    kw = dict(rtol=1e-12, atol=1e-13, dense_output=True, max_step=0.05)
    back = solve_ivp(lambda t, y: (y - vrp(t)) / b, (tr.duration, 0), xi_f, **kw)
    fwd = solve_ivp(lambda t, y: (back.sol(t) - y) / b, (0, tr.duration), x_s, **kw)
    np.testing.assert_allclose(tr.dcm_waypoints, back.sol(starts).T, atol=1e-7)
    np.testing.assert_allclose(tr.com_waypoints, fwd.sol(starts).T, atol=1e-7)
    interior = np.linspace(0.01, tr.duration - 0.01, 37)
    sample = tr.sample(interior)
    np.testing.assert_allclose(sample.dcm, back.sol(interior).T, atol=1e-7)
    np.testing.assert_allclose(sample.com, fwd.sol(interior).T, atol=1e-7)


def test_batch_matrices_equal_recursion():
    rng = np.random.default_rng(11)
    durations = np.exp(rng.uniform(np.log(0.05), np.log(10.0), (5, 4)))
    V = rng.uniform(-2, 2, (5, 3))
    xi_f, x_s = rng.uniform(-2, 2, (2, 3))
    interp = Smoothstep(7)
    XiC, XC = waypoint_matrices_batch(durations, 0.27, interp)
    assert XiC.shape == (5, 5, 6) and XC.shape == (5, 5, 7)
    for k in range(5):
        xi_ref, x_ref = recursion(V, xi_f, x_s, durations[k], 0.27, interp)
        np.testing.assert_allclose(XiC[k] @ np.vstack([V, xi_f]), xi_ref, atol=1e-12)
        np.testing.assert_allclose(XC[k] @ np.vstack([V, xi_f, x_s]), x_ref, atol=1e-12)
