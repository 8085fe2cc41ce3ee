"""Why ``BOUND_MARGIN`` (hulls/bounds.py) is there: soundness with no tolerance at all.

The coefficient bounds are extremes of double-precision evaluations of the per-phase closed
forms, and any consumer evaluates XC(tau) in double precision too; both differ from the exact
coefficients by a few ulps (a row multiplies up to n - 1 per-phase factors). Without the margin,
sampled XC(tau) leave the bounds by up to ~5e-16 and exact (mpmath) coefficients at the box
corners, where many extremes are attained, fall outside by rounding. The soundness tests of
test_hulls_bounds allow 1e-12 and cannot see that; these allow nothing.
"""

from __future__ import annotations

import itertools

import mpmath as mp
import numpy as np
import pytest

from dcm_gym.dcm import Smoothstep, time_constant
from dcm_gym.hulls import com_coefficient_bounds
from tests._reference import reference_xc
from tests.test_hulls_bounds import CASES, sample_durations, xc_by_recursion

B0 = time_constant(0.9)


@pytest.mark.parametrize(("n", "order", "b", "t_min", "t_max"), CASES)
def test_double_precision_xc_within_the_bounds_exactly(n, order, b, t_min, t_max):
    rng = np.random.default_rng(n * 31 + order)
    lower, upper = com_coefficient_bounds(n, b, Smoothstep(order), t_min, t_max)
    XC = xc_by_recursion(sample_durations(rng, n, 20_000, t_min, t_max), b, Smoothstep(order))
    assert np.all(XC >= lower), np.max(lower - XC)
    assert np.all(XC <= upper), np.max(XC - upper)


@pytest.mark.parametrize(
    ("n", "order", "b", "t_min", "t_max"), [(3, 5, B0, 0.1, 10.0), (4, 3, 0.25, 0.1, 10.0)]
)
def test_exact_coefficients_at_the_box_corners_within_the_bounds(n, order, b, t_min, t_max):
    lower, upper = com_coefficient_bounds(n, b, Smoothstep(order), t_min, t_max)
    coefficients = Smoothstep(order).coefficients
    for corner in itertools.product([t_min, t_max], repeat=n - 1):
        xc = reference_xc(list(corner), b, coefficients)
        for i, j in itertools.product(range(n), range(n + 2)):
            assert mp.mpf(float(lower[i, j])) <= xc[i][j] <= mp.mpf(float(upper[i, j])), (
                corner, i, j, float(xc[i][j] - mp.mpf(float(upper[i, j]))),
                float(mp.mpf(float(lower[i, j])) - xc[i][j]),
            )  # fmt: skip
