"""The screened containment test of wrench polytopes against the plain product of every row.

``WrenchPolytope.contains`` decides most wrenches of a sampled trajectory from an anchor's exact
value and a Lipschitz bound (``polytope._screened_contains``). The truth here is the full
product ``max_j (A_j w - b_j) <= tol`` written out with numpy, on smooth runs of wrenches (a
sampled trajectory), runs with jumps, rows of norms far from 1 and values on both sides of the
tolerance.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dcm_gym.contacts import Contact, RobotModel, Stance, WrenchFeasibility, com_wrench, polytope


def _runs(rng, k: int, step: float, jumps: int) -> np.ndarray:
    """A random walk of k wrenches in R^6 with ``jumps`` far jumps."""
    moves = rng.normal(0.0, step, (k, 6))
    at = rng.integers(0, k, jumps)
    moves[at] += rng.normal(0.0, 1.0, (jumps, 6))
    return np.cumsum(moves, axis=0)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    k=st.integers(1, 400),
    rows=st.integers(1, 60),
    step=st.sampled_from([1e-4, 1e-3, 1e-2, 0.1]),
    jumps=st.integers(0, 5),
    tol=st.sampled_from([0.0, 1e-6, 1e-3]),
)
def test_screened_containment_is_the_full_row_check(seed, k, rows, step, jumps, tol):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(rows, 6))
    A *= rng.uniform(0.1, 5.0, (rows, 1)) / np.linalg.norm(A, axis=1, keepdims=True)
    w = _runs(rng, k, step, jumps)
    # offsets that put the boundary among the wrenches: about half of them inside
    b = (w @ A.T).max(axis=0) - rng.uniform(0.0, 1.0, rows) * np.ptp(w @ A.T, axis=0)
    lipschitz = float(np.linalg.norm(A, axis=1).max())
    truth = (w @ A.T - b).max(axis=1) <= tol
    got = polytope._screened_contains(w, A, b, tol, lipschitz)
    margin = np.abs((w @ A.T - b).max(axis=1) - tol)
    decided = margin > 1e-9  # rounding may decide wrenches on the boundary either way
    np.testing.assert_array_equal(got[decided], truth[decided])


def test_a_sampled_trajectorys_wrenches_against_the_polytopes_own_violation():
    """contains() with screening against violation() on a two-foot stance, CoM on a line."""
    robot = RobotModel(mass=60.0, delta_z=0.9)
    eye = np.eye(3)
    stance = Stance(
        [
            Contact([0.0, -0.1, 0.0], eye, (0.11, 0.05), friction=0.7, name="r"),
            Contact([0.3, 0.1, 0.1], eye, (0.11, 0.05), friction=0.7, name="l"),
        ]
    )
    feasibility = WrenchFeasibility(robot)
    poly = feasibility.polytope(stance)
    t = np.linspace(0.0, 1.0, 600)[:, None]
    com = np.array([-0.3, -0.3, 0.9]) + t * np.array([0.9, 0.6, 0.1])
    vrp = com + np.array([0.02, 0.0, 0.0]) * np.sin(6.0 * t)
    wrench = com_wrench(com, vrp, robot)
    atol = feasibility.absolute_tolerance
    truth = poly.violation(com, wrench) <= atol
    assert 50 < truth.sum() < 550  # both sides of the boundary are visited
    np.testing.assert_array_equal(poly.contains(com, wrench, atol), truth)
