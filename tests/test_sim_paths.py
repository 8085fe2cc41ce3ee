"""Swing paths of the whole-body controller: end points, smooth ends, apex height."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dcm_gym.sim.controller import swing_point

coordinate = st.floats(-1.0, 1.0, allow_nan=False)
point = st.tuples(coordinate, coordinate, st.floats(0.0, 0.5, allow_nan=False))


@settings(max_examples=30, deadline=None)
@given(point, point, st.floats(0.0, 0.3), st.sampled_from([0.15, 0.3]))
def test_swing_path_ends_smoothly_and_clears_its_apex(p0, p1, height, rise):
    p0, p1 = np.array(p0), np.array(p1)
    np.testing.assert_allclose(swing_point(p0, p1, height, 0.0, rise), p0, atol=1e-12)
    np.testing.assert_allclose(swing_point(p0, p1, height, 1.0, rise), p1, atol=1e-12)
    # zero velocity at both ends (one-sided differences of the closed form)
    h = 1e-4
    for tau, sign in ((0.0, 1.0), (1.0, -1.0)):
        step = swing_point(p0, p1, height, tau + sign * h, rise) - swing_point(
            p0, p1, height, tau, rise
        )
        assert np.all(np.abs(step) / h < 1e-3 * (1.0 + np.abs(p1 - p0).max() + height))
    # between 5 % and 95 % of the horizontal way the end is at the apex height
    taus = np.linspace(0.0, 1.0, 201)
    path = np.array([swing_point(p0, p1, height, t, rise) for t in taus])
    top = max(p0[2], p1[2]) + height
    span = p1[:2] - p0[:2]
    if span @ span > 1e-12:
        share = (path[:, :2] - p0[:2]) @ span / (span @ span)
        middle = (share > 0.05) & (share < 0.95)
        assert np.all(path[middle, 2] >= top - 1e-9)
        # horizontal progress is monotone from p0 to p1
        assert np.all(np.diff(share) >= -1e-12)
    assert np.all(path[:, 2] <= top + 1e-12)
