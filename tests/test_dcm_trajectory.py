"""Trajectory sampling: identities, boundary conditions, continuity, bad input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dcm_gym.dcm import Smoothstep, Trajectory, time_constant, waypoint_matrices
from dcm_gym.errors import NonFiniteError, OutOfRangeError, ShapeError


def make(seed=0, n=7, order=5):
    rng = np.random.default_rng(seed)
    V = rng.uniform(-1, 1, (n, 3))
    xi_f, x_s = rng.uniform(-1, 1, (2, 3))
    durations = rng.uniform(0.2, 1.5, n - 1)
    return Trajectory(V, xi_f, x_s, durations, time_constant(0.9), Smoothstep(order))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), order=st.sampled_from([3, 5, 7]))
def test_identities_by_finite_differences(seed, order):
    """v = xi - b xi_dot (3) and xi = x + b x_dot (1), derivatives by central differences."""
    tr = make(seed, order=order)
    h = 1e-6
    t = np.random.default_rng(seed).uniform(h, tr.duration - h, 25)
    s, up, down = tr.sample(t), tr.sample(t + h), tr.sample(t - h)
    xi_dot = (up.dcm - down.dcm) / (2 * h)
    x_dot = (up.com - down.com) / (2 * h)
    x_ddot = (up.com_velocity - down.com_velocity) / (2 * h)
    np.testing.assert_allclose(s.vrp, s.dcm - tr.b * xi_dot, atol=1e-6)
    np.testing.assert_allclose(s.dcm, s.com + tr.b * x_dot, atol=1e-6)
    np.testing.assert_allclose(s.com_velocity, x_dot, atol=1e-6)
    np.testing.assert_allclose(s.com_acceleration, x_ddot, atol=1e-4)
    np.testing.assert_allclose(s.vrp, s.com - tr.b**2 * s.com_acceleration, atol=1e-12)


def test_boundary_conditions_and_waypoints():
    tr = make(3)
    np.testing.assert_allclose(tr.dcm_waypoints[-1], tr.xi_f, atol=1e-14)
    np.testing.assert_allclose(tr.com_waypoints[0], tr.x_s, atol=1e-14)
    s = tr.sample(tr.phase_start_times)
    np.testing.assert_allclose(s.vrp, tr.V, atol=1e-14)
    np.testing.assert_allclose(s.dcm, tr.dcm_waypoints, atol=1e-12)
    np.testing.assert_allclose(s.com, tr.com_waypoints, atol=1e-12)
    np.testing.assert_allclose(tr.phase_start_times[-1], tr.duration)
    assert tr.phase_start_times.shape == (7,)


def test_continuity_at_phase_boundaries():
    tr = make(5, order=3)
    eps = 1e-9
    inner = tr.phase_start_times[1:-1]
    before, after = tr.sample(inner - eps), tr.sample(inner + eps)
    assert np.all(before.phase + 1 == after.phase)
    for field in ("vrp", "dcm", "com", "com_velocity"):
        np.testing.assert_allclose(getattr(before, field), getattr(after, field), atol=1e-7)


def test_matrices_match_trajectory():
    tr = make(9)
    XiC, XC = waypoint_matrices(tr.durations, tr.b, tr.interpolation)
    np.testing.assert_allclose(XC @ np.vstack([tr.V, tr.xi_f, tr.x_s]), tr.com_waypoints)


@pytest.mark.parametrize(
    "kwargs, error, name",
    [
        (dict(V=np.zeros((6, 3))), ShapeError, "V"),
        (dict(V=np.zeros((7, 2))), ShapeError, "V"),
        (dict(xi_f=[0, 0]), ShapeError, "xi_f"),
        (dict(x_s=[0, np.nan, 0]), NonFiniteError, "x_s"),
        (dict(durations=[0.5] * 5 + [0.0]), OutOfRangeError, "durations"),
        (dict(durations=[0.5] * 5 + [np.inf]), NonFiniteError, "durations"),
        (dict(b=-0.3), OutOfRangeError, "b"),
        (dict(V=np.full((7, 3), np.nan)), NonFiniteError, "V"),
    ],
)
def test_bad_input_names_the_argument(kwargs, error, name):
    args = dict(V=np.zeros((7, 3)), xi_f=np.zeros(3), x_s=np.zeros(3), durations=[0.5] * 6, b=0.3)
    args.update(kwargs)
    with pytest.raises(error, match=name):
        Trajectory(args["V"], args["xi_f"], args["x_s"], args["durations"], args["b"], 5)


def test_times_outside_plan_raise():
    tr = make()
    with pytest.raises(OutOfRangeError, match="times"):
        tr.sample([tr.duration + 0.1])
    with pytest.raises(OutOfRangeError, match="times"):
        tr.sample([-0.01])
    with pytest.raises(NonFiniteError, match="times"):
        tr.sample([np.nan])


def test_bad_interpolation_and_matrix_args():
    with pytest.raises(ValueError, match="interp"):
        waypoint_matrices([0.5], 0.3, "cubic")
    with pytest.raises(ShapeError, match="durations"):
        waypoint_matrices([], 0.3, 5)
    with pytest.raises(OutOfRangeError, match="delta_z"):
        time_constant(0.0)
